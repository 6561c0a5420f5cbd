#!/usr/bin/env bash
# tools/view.sh BAKED.glb [LIGHT.json] [--port N]: serves the three.js viewer (tools/viewer) of a baked glTF
# (prtbake bake ... --gltf BAKED.glb) on 127.0.0.1 and prints the URL to open; Ctrl-C stops it. Installs the
# viewer's npm packages (pinned by tools/viewer/package-lock.json) on first use.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
bash "$HERE/viewer/install.sh"
exec node "$HERE/viewer/serve.mjs" "$@"
