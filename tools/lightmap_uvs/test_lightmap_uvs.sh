#!/usr/bin/env bash
# tools/lightmap_uvs/test_lightmap_uvs.sh PRTBAKE VALIDATOR_DIR SAMPLES: add_lightmap_uvs.py end to end (CTest
# lightmap_uvs, label shared): real models without lightmap UVs are refused by `bake --lightmap`; unwrapped by the
# tool they pass the Khronos glTF-Validator without errors and bake with
# 128 x 128 lightmaps (unique UVs: no overlap beyond the tolerance), rendered through them; DamagedHelmet's lightmaps
# drawn by the viewer match render. Bad input fails (exit 1).
set -euo pipefail
B="${1:?usage: test_lightmap_uvs.sh PRTBAKE VALIDATOR_DIR SAMPLES}"
VALIDATOR="${2:?}"
SAMPLES="${3:?}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
fail() { echo "test_lightmap_uvs: $*" >&2; exit 1; }

"$B" sky -o "$T/sky.exr" >/dev/null
"$B" light "$T/sky.exr" -o "$T/light.json" --bands 3 >/dev/null
for model in Duck/glTF/Duck.gltf BoxTextured/glTF-Binary/BoxTextured.glb DamagedHelmet/glTF-Binary/DamagedHelmet.glb; do
  name="$(basename "${model%.*}")"
  in="$SAMPLES/$model"
  if "$B" bake "$in" -o "$T/$name-no.json" --lightmap 128 --samples 4 -q 2>"$T/err.txt"; then fail "$name: baked without TEXCOORD_1"; fi
  grep -q "has no TEXCOORD_1" "$T/err.txt" || fail "$name: $(cat "$T/err.txt")"
  bash "$HERE/run.sh" "$in" "$T/$name.glb" --resolution 128 --padding 2 >"$T/$name.log" || fail "$name: $(cat "$T/$name.log")"
  node "$HERE/../validate_gltf.js" "$VALIDATOR" "$T/$name.glb" >"$T/$name.validator" || fail "$name: $(cat "$T/$name.validator")"
  "$B" bake "$T/$name.glb" -o "$T/$name.json" --lightmap 128 --samples 16 -q 2>"$T/err.txt" || fail "$name: $(cat "$T/err.txt")"
  "$B" render "$T/$name.json" --scene "$T/$name.glb" --light "$T/light.json" --width 64 --height 48 -o "$T/$name.png" >/dev/null ||
    fail "$name: render"
  echo "$name: $(tr '\n' ' ' <"$T/$name.log")"
done
# A real textured model's lightmaps in the viewer (PRTBAKE_lightmap, tools/viewer): DamagedHelmet, unwrapped above,
# baked with 256 x 256 lightmaps and its baked glTF, drawn by headless Chromium as `prtbake render` draws it, within
# the viewer test's bounds (tools/viewer/test_viewer.sh: mean 0.005, worst 8 x 8 block 0.03).
"$B" bake "$T/DamagedHelmet.glb" -o "$T/helmet.json" --lightmap 256 --samples 64 --gltf "$T/helmet-baked.glb" -q
# (Grey: the base colour texture, 2048 x 2048 on a 160 x 120 image, is mipmapped by the GPU and read bilinearly at
# full size by render (texture.h), which differ by 0.012 on average whatever the lighting: the lightmaps are what is
# compared.)
VIEW=(--width 160 --height 120 --look-at 0.3 0.4 3.2 0 0 0 --fov 35 --albedo 0.8)
"$B" render "$T/helmet.json" --scene "$T/DamagedHelmet.glb" --light "$T/light.json" "${VIEW[@]}" -o "$T/helmet-r.png" 2>/dev/null
node "$HERE/../viewer/screenshot.mjs" "$T/helmet-baked.glb" "$T/light.json" "${VIEW[@]}" -o "$T/helmet-s.png" >/dev/null
mean="$(oiiotool "$T/helmet-r.png" --ch R,G,B "$T/helmet-s.png" --ch R,G,B --diff 2>&1 | sed -n 's/.*Mean error = \([0-9.e+-]*\).*/\1/p' | head -1 || true)"
block="$(oiiotool "$T/helmet-r.png" --ch R,G,B --resize:filter=box 20x15 "$T/helmet-s.png" --ch R,G,B --resize:filter=box 20x15 --diff 2>&1 |
  sed -n 's/.*Max error  *= \([0-9.e+-]*\).*/\1/p' | head -1 || true)"
awk -v m="${mean:-1}" -v b="${block:-1}" 'BEGIN { exit !(m <= 0.005 && b <= 0.03) }' ||
  fail "DamagedHelmet lightmaps: the viewer is ${mean:-?} (mean) and ${block:-?} (worst block) from render"
echo "DamagedHelmet lightmaps: viewer vs render: mean $mean, worst 8x8 block $block: within 0.005, 0.03"
# Bad input: not a glTF; a TEXCOORD_1 already there (without --replace); a .gltf output name.
echo "not json" >"$T/bad.gltf"
if bash "$HERE/run.sh" "$T/bad.gltf" "$T/bad.glb" 2>/dev/null; then fail "a broken file was accepted"; fi
if bash "$HERE/run.sh" "$T/Duck.glb" "$T/again.glb" 2>"$T/err.txt"; then fail "an existing TEXCOORD_1 was replaced"; fi
grep -q "already has TEXCOORD_1" "$T/err.txt" || fail "$(cat "$T/err.txt")"
bash "$HERE/run.sh" "$T/Duck.glb" "$T/again.glb" --replace >/dev/null || fail "--replace"
[ ! -e "$T/bad.glb" ] || fail "an output was written for bad input"
echo "test_lightmap_uvs: passed"
