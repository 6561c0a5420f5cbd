#!/usr/bin/env bash
# tools/lightmap_uvs/install.sh [VENV]: creates the Python virtual environment of add_lightmap_uvs.py (default
# build/lightmap-uvs-venv) with the PyPI packages pinned in requirements.txt (xatlas, pygltflib, numpy), unless it
# already holds them. Needs python3-venv (Debian).
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="${1:-$HERE/../../build/lightmap-uvs-venv}"
STAMP="$VENV/.prtbake-requirements"
if [ -f "$STAMP" ] && cmp -s "$STAMP" "$HERE/requirements.txt"; then exit 0; fi
# One installer at a time (parallel CTest runs).
mkdir -p "$(dirname "$VENV")"
for _ in $(seq 1 120); do mkdir "$VENV.install-lock" 2>/dev/null && break; sleep 1; done
trap 'rmdir "$VENV.install-lock" 2>/dev/null || true' EXIT
if [ -f "$STAMP" ] && cmp -s "$STAMP" "$HERE/requirements.txt"; then exit 0; fi
echo "== creating $VENV (tools/lightmap_uvs/requirements.txt)" >&2
python3 -m venv "$VENV" || { echo "tools/lightmap_uvs/install.sh: python3 -m venv failed (apt-get install python3-venv)" >&2; exit 1; }
"$VENV/bin/pip" install --quiet --disable-pip-version-check -r "$HERE/requirements.txt" >&2 ||
  { echo "tools/lightmap_uvs/install.sh: pip install failed (is PyPI reachable?)" >&2; exit 1; }
cp "$HERE/requirements.txt" "$STAMP"
