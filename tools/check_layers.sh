#!/usr/bin/env bash
# tools/check_layers.sh [SRC]: each layer of the core library (src/prt/<layer>/, CMakeLists.txt) includes only
# its own headers and those of the layers before it in the order math, scene, gltf, bake, files, shade, app;
# testing (fixtures for tests and tools) may include any layer, and no layer includes testing. Prints every
# include that breaks the order and exits 1; CTest runs it as check_layers.
set -euo pipefail
SRC="${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/src}"
ORDER=(math scene gltf bake files shade app testing)
rank() { local i; for i in "${!ORDER[@]}"; do [ "${ORDER[$i]}" = "$1" ] && { echo "$i"; return; }; done; echo -1; }
bad=0
files=0
for dir in "$SRC"/prt/*/; do
  layer="$(basename "$dir")"
  mine="$(rank "$layer")"
  if [ "$mine" -lt 0 ]; then
    echo "check_layers: src/prt/$layer is not a known layer (${ORDER[*]})" >&2
    bad=1
    continue
  fi
  for f in "$dir"*.h "$dir"*.cpp; do
    [ -e "$f" ] || continue
    files=$((files + 1))
    while IFS= read -r inc; do
      other="${inc%%/*}"
      theirs="$(rank "$other")"
      if [ "$theirs" -lt 0 ] || [ "$theirs" -gt "$mine" ]; then
        echo "check_layers: ${f#"$SRC"/} ($layer) includes prt/$inc ($other)" >&2
        bad=1
      fi
    done < <(sed -n 's/^#include "prt\/\([a-z_]*\/[a-z_]*\.h\)".*/\1/p' "$f")
  done
done
[ -z "$(ls "$SRC"/prt/*.h "$SRC"/prt/*.cpp 2>/dev/null)" ] || { echo "check_layers: files directly in src/prt (not in a layer)" >&2; bad=1; }
[ "$files" -gt 0 ] || { echo "check_layers: no sources under $SRC/prt" >&2; exit 1; }
[ "$bad" -eq 0 ] && echo "check_layers: $files files, every include follows ${ORDER[*]}"
exit "$bad"
