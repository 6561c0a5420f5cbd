#!/usr/bin/env bash
# Regenerates the golden bakes in tests/goldens/ (one per bundled asset in assets/) with build/prtbake, after
# showing how far each new bake is from the current golden (prtbake compare). Run it when the sampler, the
# tracer or the method changes on purpose, review the printed differences, and commit tests/goldens/.
#   tools/update_goldens.sh            # rebuild build/prtbake if needed, regenerate every golden
# The golden settings (small on purpose: the goldens stay well under 1 MB) are the ones below; the test
# (tests/test_outputs.cpp, Goldens.*) rereads them from each golden manifest.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
SETTINGS=(--bands 3 --samples 64 --projection optimal --frame mesh --seed 0)

build build -DCMAKE_BUILD_TYPE=Release >/dev/null
PRTBAKE="$ROOT/build/prtbake"
GOLDENS="$ROOT/tests/goldens"
TMP="$(mktemp -d)"
trap 'rm -rf "$TMP"' EXIT
mkdir -p "$GOLDENS"

# golden NAME ASSET FLAGS...: bakes ASSET with FLAGS, shows its difference from the current NAME golden,
# and makes it the golden.
golden() {
  local name="$1" asset="$2"
  shift 2
  "$PRTBAKE" bake "$asset" -o "$TMP/$name.json" "$@" --quiet
  if [ -f "$GOLDENS/$name.json" ]; then
    echo "== $name: new bake vs current golden"
    "$PRTBAKE" compare "$GOLDENS/$name.json" "$TMP/$name.json" --worst 3 | tail -n 6 || true
  else
    echo "== $name: new golden"
  fi
  mv "$TMP/$name.bin" "$GOLDENS/$name.bin"
  for exr in "$TMP/$name".lightmap*.exr; do
    [ -e "$exr" ] && mv "$exr" "$GOLDENS/"
  done
  mv "$TMP/$name.json" "$GOLDENS/$name.json"
}

for asset in "$ROOT"/assets/*.glb "$ROOT"/assets/*.gltf; do
  [ -e "$asset" ] || continue
  golden "$(basename "${asset%.*}")" "$asset" "${SETTINGS[@]}"
done
# Variants: the other settings (standard projection, world frame, random sampler, another seed and origin
# offset; coherent rays with the regularised optimal projection at 5 bands; bounces), each on one asset, as
# NAME.VARIANT.json. The test rereads their settings from the manifests as well.
golden box_room.standard-world-random "$ROOT/assets/box_room.glb" --bands 4 --samples 64 --projection standard --frame world \
  --sampler random --seed 5 --origin-offset 0.0002
golden instanced.coherent-regularised "$ROOT/assets/instanced.gltf" --bands 5 --samples 32 --coherent --regularization 0.01 --seed 11
# Interreflection: RGB transfer (the coloured walls), 2 bounces.
golden cornell_box.bounces "$ROOT/assets/cornell_box.glb" --bands 2 --samples 64 --bounces 2 --seed 3
# Lightmaps: 16 x 16 per instance, the least-squares fit (its seams and gutters), beside the vertex values.
golden lightmap_courtyard.lightmap "$ROOT/assets/lightmap_courtyard.glb" --samples 16 --lightmap 16 --lightmap-fit least-squares
du -ch "$GOLDENS"/* | tail -n 1
