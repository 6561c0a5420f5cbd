#!/usr/bin/env bash
# tools/lightmap_uvs/run.sh IN.gltf|IN.glb OUT.glb [options]: adds lightmap UVs (TEXCOORD_1) with xatlas
# (add_lightmap_uvs.py, its options there), installing its Python environment first (install.sh).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="${PRTBAKE_LIGHTMAP_UVS_VENV:-$HERE/../../build/lightmap-uvs-venv}"
bash "$HERE/install.sh" "$VENV"
exec "$VENV/bin/python" "$HERE/add_lightmap_uvs.py" "$@"
