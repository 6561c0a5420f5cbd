#!/usr/bin/env bash
# tools/viewer/test_viewer.sh PRTBAKE ASSETS: the viewer (headless Chromium, screenshot.mjs) against
# `prtbake render` of the same bake and camera (CTest viewer_matches_render, label node).
#
# For two bundled assets, one with coloured materials and RGB transfer (cornell_box.glb, 2 bounces) and one
# with several instances under rotated and scaled nodes (instanced.gltf, mesh frame), shaded and ao, at
# 160 x 120 with 2 x 2 supersampling: both 8-bit images are compared with oiiotool, and must agree within
#   mean |difference| <= 0.005 (of full scale), and the largest difference of 8 x 8 pixel block means <= 0.03
# (measured on 2026-12-22, Chromium 156 with SwiftShader: means 1.6e-5 to 1.4e-4, blocks 0.0015 to 0.0074).
# The test must be able to fail: the viewer with one SH coefficient's sign flipped, with three.js's phase
# convention (no Condon-Shortley phase) or ignoring the bake's frame must each break the bound.
# Probe-lit spheres (render --probes; the viewer through three.js's LightProbeGridWebGL): three spheres in the
# cornell box lit by a 5 x 5 x 5 grid with 2 bounces, from the probe bake (relit in the browser) and from the lit
# grid of `shade --probes`, within the same bounds (measured on 2026-12-24: means 3e-4, blocks 0.014, the scene's
# edges); the viewer with the matrix transposed, without the odd-m negation into three.js's basis or with the
# grid's frame turned (+Z up) must each break them (measured: blocks 0.078, 0.12, 0.29).
set -euo pipefail
B="${1:?usage: test_viewer.sh PRTBAKE ASSETS}"
ASSETS="${2:?usage: test_viewer.sh PRTBAKE ASSETS}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
MEAN_BOUND=0.005
BLOCK_BOUND=0.03
SIZE=(--width 160 --height 120)

"$B" sky -o "$T/sky.exr" --sun-elevation 40 --sun-azimuth 45 >/dev/null
"$B" light "$T/sky.exr" -o "$T/light.json" --bands 3 >/dev/null

# diff A B: prints "MEAN BLOCK", the mean absolute difference and the largest 8x8-block difference (oiiotool
# --diff exits non-zero when the images differ at all: its figures are what counts here).
diff_images() {
  local mean block
  # (The screenshot is RGBA, the render RGB: the colour channels are compared.)
  mean="$(oiiotool "$1" --ch R,G,B "$2" --ch R,G,B --diff 2>&1 | sed -n 's/.*Mean error = \([0-9.e+-]*\).*/\1/p' | head -1 || true)"
  block="$(oiiotool "$1" --ch R,G,B --resize:filter=box 20x15 "$2" --ch R,G,B --resize:filter=box 20x15 --diff 2>&1 |
    sed -n 's/.*Max error  *= \([0-9.e+-]*\).*/\1/p' | head -1 || true)"
  echo "${mean:-1} ${block:-1}"
}
within() { awk -v m="$1" -v b="$2" -v M="$MEAN_BOUND" -v BB="$BLOCK_BOUND" 'BEGIN { exit !(m <= M && b <= BB) }'; }

failures=0
RENDER_EXTRA=()
SHOT_EXTRA=()
# check NAME BAKE.json SCENE BAKED.glb SHOW [DEBUG]: renders now; the screenshot is queued for one browser
# (screenshot.mjs --batch) and compared in finish_checks.
JOBS="$T/jobs"
: >"$JOBS"
CHECKS=()
json_array() {
  local out="[" sep="" a
  for a in "$@"; do
    a="${a//\\/\\\\}"
    out+="$sep\"${a//\"/\\\"}\""
    sep=","
  done
  echo "$out]"
}
check() {
  local name="$1" json="$2" scene="$3" glb="$4" show="$5" debug="${6:-}" k="${#CHECKS[@]}"
  "$B" render "$json" --scene "$scene" --light "$T/light.json" --show "$show" "${SIZE[@]}" "${RENDER_EXTRA[@]}" -o "$T/r$k.png" 2>/dev/null
  json_array "$glb" "$T/light.json" --show "$show" "${SIZE[@]}" "${SHOT_EXTRA[@]}" -o "$T/s$k.png" ${debug:+--debug "$debug"} >>"$JOBS"
  CHECKS+=("$name|$show|$debug")
}
finish_checks() {
  node "$HERE/screenshot.mjs" --batch "$JOBS" >/dev/null
  local k name show debug result mean block
  for k in "${!CHECKS[@]}"; do
    IFS='|' read -r name show debug <<<"${CHECKS[$k]}"
    result="$(diff_images "$T/r$k.png" "$T/s$k.png")"
    mean="${result% *}"
    block="${result#* }"
    if [ -z "$debug" ]; then
      if within "$mean" "$block"; then
        echo "viewer vs render: $name $show: mean $mean, worst 8x8 block $block: within $MEAN_BOUND, $BLOCK_BOUND"
      else
        echo "viewer vs render: $name $show: mean $mean, worst 8x8 block $block: OUTSIDE $MEAN_BOUND, $BLOCK_BOUND" >&2
        cp "$T/r$k.png" "$T/../viewer-fail-render-$name-$show.png" 2>/dev/null || true
        cp "$T/s$k.png" "$T/../viewer-fail-shot-$name-$show.png" 2>/dev/null || true
        failures=$((failures + 1))
      fi
    elif within "$mean" "$block"; then
      echo "sensitivity: $name $show with --debug $debug still matches (mean $mean, block $block): the test cannot tell" >&2
      failures=$((failures + 1))
    else
      echo "sensitivity: $name $show with --debug $debug: mean $mean, worst block $block: caught"
    fi
  done
}

"$B" bake "$ASSETS/cornell_box.glb" -o "$T/cb.json" --bounces 2 --samples 256 --gltf "$T/cb.glb" -q
"$B" bake "$ASSETS/instanced.gltf" -o "$T/in.json" --samples 256 --gltf "$T/in.glb" -q
for show in shaded ao; do
  check cornell_box "$T/cb.json" "$ASSETS/cornell_box.glb" "$T/cb.glb" "$show"
  check instanced "$T/in.json" "$ASSETS/instanced.gltf" "$T/in.glb" "$show"
done
check instanced "$T/in.json" "$ASSETS/instanced.gltf" "$T/in.glb" shaded flip:3
check instanced "$T/in.json" "$ASSETS/instanced.gltf" "$T/in.glb" shaded no-phase
check instanced "$T/in.json" "$ASSETS/instanced.gltf" "$T/in.glb" shaded world

# Lightmaps (PRTBAKE_lightmap: RGBA half-float EXR textures of engine coefficients, relit per fragment): the
# courtyard with 2 bounces off its coloured materials (3 channels), 128 x 128, shaded and ao, and its vertex values;
# a world-frame bake (64 x 64, 1 channel); a flipped coefficient and the layout's R and B swapped must break the
# bounds (measured on 2026-12-24: means 7e-5 to 1.2e-4, blocks 0.004 to 0.0063; caught at blocks 0.039, 0.056).
"$B" bake "$ASSETS/lightmap_courtyard.glb" -o "$T/lm.json" --lightmap 128 --bounces 2 --samples 256 --gltf "$T/lm.glb" -q
for show in shaded ao; do
  check courtyard-lightmaps "$T/lm.json" "$ASSETS/lightmap_courtyard.glb" "$T/lm.glb" "$show"
done
RENDER_EXTRA=(--vertex-values)
SHOT_EXTRA=(--vertex-values)
check courtyard-vertex-values "$T/lm.json" "$ASSETS/lightmap_courtyard.glb" "$T/lm.glb" shaded
RENDER_EXTRA=()
SHOT_EXTRA=()
"$B" bake "$ASSETS/lightmap_courtyard.glb" -o "$T/lmw.json" --lightmap 64 --frame world --samples 256 --gltf "$T/lmw.glb" -q
check courtyard-lightmaps-world "$T/lmw.json" "$ASSETS/lightmap_courtyard.glb" "$T/lmw.glb" shaded
for debug in flip:3 swap-channels; do
  check courtyard-lightmaps "$T/lm.json" "$ASSETS/lightmap_courtyard.glb" "$T/lm.glb" shaded "$debug"
done
# Static light through lightmaps (shade --gltf of the lightmap bake: PRTBAKE_irradiance_lightmap, drawn as three.js's
# lightMap) against the render of the bake under the same light; looked up without the row flip it must fail.
"$B" shade "$T/lm.json" --scene "$ASSETS/lightmap_courtyard.glb" --light "$T/light.json" -o "$T/lit.json" --gltf "$T/lit.glb" >/dev/null
check courtyard-static-lightmaps "$T/lm.json" "$ASSETS/lightmap_courtyard.glb" "$T/lit.glb" shaded
check courtyard-static-lightmaps "$T/lm.json" "$ASSETS/lightmap_courtyard.glb" "$T/lit.glb" shaded no-flip
# Static vertex lighting (shade --gltf of a vertex bake: COLOR_0 and an unlit material, drawn as any viewer draws it).
"$B" shade "$T/cb.json" --scene "$ASSETS/cornell_box.glb" --light "$T/light.json" -o "$T/vlit.json" --gltf "$T/vlit.glb" >/dev/null
check cornell_box-static-vertex-lighting "$T/cb.json" "$ASSETS/cornell_box.glb" "$T/vlit.glb" shaded

"$B" probes "$ASSETS/cornell_box.glb" -o "$T/probes.json" --grid 5 5 5 --bounces 2 --samples 1024 -q
"$B" shade --probes "$T/probes.json" --light "$T/light.json" -o "$T/lit.json" >/dev/null
SPHERES=(--sphere-at -0.45 0.35 0.1 --sphere-at 0.45 1.4 0 --sphere-at 0.3 0.75 0.4 --sphere-radius 0.3 --look-at 0 1 4.2 0 1 0 --fov 45)
RENDER_EXTRA=(--probes "$T/probes.json" "${SPHERES[@]}")
for grid in probes lit; do
  SHOT_EXTRA=(--probes "$T/$grid.json" "${SPHERES[@]}")
  check "cornell_box+$grid" "$T/cb.json" "$ASSETS/cornell_box.glb" "$T/cb.glb" shaded
done
SHOT_EXTRA=(--probes "$T/probes.json" "${SPHERES[@]}")
for debug in probe-transpose probe-phase probe-frame; do
  check cornell_box+probes "$T/cb.json" "$ASSETS/cornell_box.glb" "$T/cb.glb" shaded "$debug"
done
finish_checks
[ "$failures" -eq 0 ] || { echo "test_viewer.sh: $failures check(s) failed" >&2; exit 1; }
echo "test_viewer.sh: all checks passed"
