#!/usr/bin/env bash
# tools/view.sh BAKED.glb [LIGHT.json] [--probes PROBES.json] [--port N]: serves the three.js viewer (tools/viewer) of a baked glTF
# (prtbake bake ... --gltf BAKED.glb) on 127.0.0.1 and prints the URL to open; Ctrl-C stops it. Without
# LIGHT.json it lights the scene with prtbake's procedural sky (build/prtbake sky + light, 3 bands). Installs
# the viewer's npm packages (pinned by tools/viewer/package-lock.json) on first use.
set -euo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ $# -ge 1 ] || { echo "usage: tools/view.sh BAKED.glb [LIGHT.json] [--probes PROBES.json] [--port N]" >&2; exit 2; }
bash "$HERE/viewer/install.sh"
if [ $# -lt 2 ] || [ "${2:0:2}" = "--" ]; then
  PRTBAKE="${PRTBAKE:-$HERE/../build/prtbake}"
  [ -x "$PRTBAKE" ] || { echo "tools/view.sh: no LIGHT.json given and no $PRTBAKE to make the sky with (tools/demo.sh builds it)" >&2; exit 1; }
  SKY="$(mktemp -d)"
  trap 'rm -rf "$SKY"' EXIT
  "$PRTBAKE" sky -o "$SKY/sky.exr" >/dev/null 2>&1
  "$PRTBAKE" light "$SKY/sky.exr" -o "$SKY/light.json" --bands 3 >/dev/null 2>&1
  set -- "$1" "$SKY/light.json" "${@:2}"
fi
node "$HERE/viewer/serve.mjs" "$@"
