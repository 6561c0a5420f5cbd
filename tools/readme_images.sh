#!/usr/bin/env bash
# Regenerates the README's images in assets/readme/: preview renders of the bundled scenes (bounces too) and of real models from
# ../shared/gltf-samples, and the error-vs-bands plot. Needs a Release build in build/ and oiiotool
# (openimageio-tools) for the mosaics, node and chromium for the viewer's screenshot.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
B="$ROOT/build/prtbake"
DOCS="$ROOT/assets/readme"
SAMPLES="$ROOT/../shared/gltf-samples"
T="$(mktemp -d)"
trap 'rm -rf "$T"' EXIT
mkdir -p "$DOCS"

"$B" sky -o "$T/sky.exr" --sun-elevation 40 --sun-azimuth 45
"$B" light "$T/sky.exr" -o "$T/light.json" --bands 5
R="--width 320 --height 240"

# sphere_on_plane at 5 bands: standard, optimal, optimal with the naive dot product, ao, error.
S="$ROOT/assets/sphere_on_plane.glb"
"$B" bake "$S" -o "$T/std.json" --bands 5 --projection standard -q
"$B" bake "$S" -o "$T/opt.json" --bands 5 -q
"$B" render "$T/std.json" --scene "$S" --light "$T/light.json" --albedo 0.8 $R -o "$T/a.png"
"$B" render "$T/opt.json" --scene "$S" --light "$T/light.json" --albedo 0.8 $R -o "$T/b.png"
"$B" render "$T/opt.json" --scene "$S" --light "$T/light.json" --albedo 0.8 $R -o "$T/c.png" --naive-dot
"$B" render "$T/opt.json" --scene "$S" --show ao $R -o "$T/d.png"
"$B" render "$T/opt.json" --scene "$S" --show error $R -o "$T/e.png" --error-scale 0.5
"$B" render "$T/std.json" --scene "$S" --show error $R -o "$T/f.png" --error-scale 0.5
oiiotool "$T/a.png" "$T/b.png" "$T/c.png" "$T/d.png" "$T/e.png" "$T/f.png" --mosaic 3x2 -o "$DOCS/sphere_on_plane.png"

# The other bundled scenes and two real models, shaded and ao.
render_pair() {  # name scene [render options...]
  local name="$1" scene="$2"
  shift 2
  "$B" bake "$scene" -o "$T/$name.json" --bands 4 -q
  "$B" render "$T/$name.json" --scene "$scene" --light "$T/light.json" $R -o "$T/$name-s.png" "$@"
  "$B" render "$T/$name.json" --scene "$scene" --show ao $R -o "$T/$name-a.png" "$@"
}
render_pair box "$ROOT/assets/box_room.glb" --albedo 0.8
render_pair knot "$ROOT/assets/torus_knot.glb" --albedo 0.8
oiiotool "$T/box-s.png" "$T/box-a.png" "$T/knot-s.png" "$T/knot-a.png" --mosaic 4x1 -o "$DOCS/bundled.png"
render_pair helmet "$SAMPLES/DamagedHelmet/glTF-Binary/DamagedHelmet.glb" --albedo 0.8
render_pair spheres "$SAMPLES/MetalRoughSpheresNoTextures/glTF/MetalRoughSpheresNoTextures.gltf"
oiiotool "$T/helmet-s.png" "$T/helmet-a.png" "$T/spheres-s.png" "$T/spheres-a.png" --mosaic 4x1 -o "$DOCS/samples.png"

# Interreflection: cornell_box with 0 and 3 bounces under the same sky, looking in through the open side.
C="$ROOT/assets/cornell_box.glb"
CAM="--look-at 0 1 4.2 0 1 0 --fov 45"
"$B" bake "$C" -o "$T/cb0.json" --projection standard -q
"$B" bake "$C" -o "$T/cb3.json" --bounces 3 -q
"$B" render "$T/cb0.json" --scene "$C" --light "$T/light.json" $R $CAM -o "$T/cb0.png"
"$B" render "$T/cb3.json" --scene "$C" --light "$T/light.json" $R $CAM -o "$T/cb3.png"
oiiotool "$T/cb0.png" "$T/cb3.png" --mosaic 2x1 -o "$DOCS/bounces.png"

# Probes: the 3-bounce cornell_box alone, then with four probe-lit spheres from a 5 x 5 x 5 grid with 3 bounces and
# from the same grid without bounces (the light the 5-band sky sends in, 3 bands of radiance).
"$B" probes "$C" -o "$T/p3.json" --grid 5 5 5 --light-bands 5 --bounces 3 -q
"$B" probes "$C" -o "$T/p0.json" --grid 5 5 5 --light-bands 5 -q
SPHERES="--sphere-at -0.45 0.35 0.1 --sphere-at 0.5 1.4 0 --sphere-at 0.3 0.75 0.4 --sphere-at -0.35 1.45 -0.45 --sphere-radius 0.25"
for p in p3 p0; do
  "$B" render "$T/cb3.json" --scene "$C" --light "$T/light.json" $R $CAM --probes "$T/$p.json" $SPHERES -o "$T/cb-$p.png"
done
oiiotool "$T/cb3.png" "$T/cb-p3.png" "$T/cb-p0.png" --mosaic 3x1 -o "$DOCS/probes.png"

# Lightmaps: lightmap_courtyard (5 low-polygon meshes, 90 vertices) through its vertex values and its 128 x 128
# lightmaps, shaded and ao.
L="$ROOT/assets/lightmap_courtyard.glb"
"$B" bake "$L" -o "$T/lm.json" --lightmap 128 -q
for show in shaded ao; do
  "$B" render "$T/lm.json" --scene "$L" --light "$T/light.json" --albedo 0.8 --show $show $R --vertex-values -o "$T/lm-v-$show.png"
  "$B" render "$T/lm.json" --scene "$L" --light "$T/light.json" --albedo 0.8 --show $show $R -o "$T/lm-t-$show.png"
done
oiiotool "$T/lm-v-shaded.png" "$T/lm-t-shaded.png" "$T/lm-v-ao.png" "$T/lm-t-ao.png" --mosaic 4x1 -o "$DOCS/lightmap.png"

# Normal maps: DamagedHelmet with lightmap UVs from tools/lightmap_uvs (xatlas), grey: its vertex values, its 512 x 512
# lightmaps without its normal map (--ignore-normal-maps) and with it (the default).
H="$T/helmet-uv.glb"
bash "$ROOT/tools/lightmap_uvs/run.sh" "$SAMPLES/DamagedHelmet/glTF-Binary/DamagedHelmet.glb" "$H" --resolution 512 --padding 2 >/dev/null
"$B" bake "$H" -o "$T/hn.json" --lightmap 512 -q
"$B" bake "$H" -o "$T/hf.json" --lightmap 512 --ignore-normal-maps -q
HV="--look-at 2.2 0.8 2.2 0 0 0 --fov 35 --albedo 0.8"
"$B" render "$T/hn.json" --scene "$H" --light "$T/light.json" $R $HV --vertex-values -o "$T/hn-v.png"
"$B" render "$T/hf.json" --scene "$H" --light "$T/light.json" $R $HV -o "$T/hf-t.png"
"$B" render "$T/hn.json" --scene "$H" --light "$T/light.json" $R $HV -o "$T/hn-t.png"
oiiotool "$T/hn-v.png" "$T/hf-t.png" "$T/hn-t.png" --mosaic 3x1 -o "$DOCS/normal_maps.png"

# The viewer (headless Chromium) beside prtbake render, the same bake and camera.
bash "$ROOT/tools/viewer/install.sh"
"$B" bake "$C" -o "$T/cbv.json" --bounces 3 --gltf "$T/cbv.glb" -q
"$B" render "$T/cbv.json" --scene "$C" --light "$T/light.json" $R $CAM -o "$T/cbv-r.png"
node "$ROOT/tools/viewer/screenshot.mjs" "$T/cbv.glb" "$T/light.json" $R $CAM -o "$T/cbv-s.png"
oiiotool "$T/cbv-s.png" --ch R,G,B "$T/cbv-r.png" --mosaic 2x1 -o "$DOCS/viewer.png"
# Engine lightmaps in the viewer: lightmap_courtyard with 2 bounces off its colours, 128 x 128: its vertex values,
# its transfer lightmaps relit in the shader (PRTBAKE_lightmap), its static light (shade --gltf,
# PRTBAKE_irradiance_lightmap, three.js's lightMap).
"$B" bake "$L" -o "$T/lmv.json" --lightmap 128 --bounces 2 --gltf "$T/lmv.glb" -q
"$B" shade "$T/lmv.json" --scene "$L" --light "$T/light.json" -o "$T/lmv-lit.json" --gltf "$T/lmv-lit.glb"
LV="$R --exposure -0.8 --look-at 3.2 2.6 4.2 -0.2 0.5 -0.8"
node "$ROOT/tools/viewer/screenshot.mjs" "$T/lmv.glb" "$T/light.json" $LV --vertex-values -o "$T/lmv-v.png"
node "$ROOT/tools/viewer/screenshot.mjs" "$T/lmv.glb" "$T/light.json" $LV -o "$T/lmv-t.png"
node "$ROOT/tools/viewer/screenshot.mjs" "$T/lmv-lit.glb" "$T/light.json" $LV -o "$T/lmv-s.png"
oiiotool "$T/lmv-v.png" --ch R,G,B "$T/lmv-t.png" --ch R,G,B "$T/lmv-s.png" --ch R,G,B --mosaic 3x1 -o "$DOCS/viewer_lightmaps.png"

# Full-band shading: the shading error (render --show error --light) of a standard and an optimal 3-band bake of
# sphere_on_plane under the 8-band sky, 0 (dark blue) to 0.1 (yellow).
"$B" light "$T/sky.exr" -o "$T/light8.json" --bands 8
"$B" bake "$S" -o "$T/es.json" --projection standard -q
"$B" bake "$S" -o "$T/eo.json" -q
"$B" render "$T/es.json" --scene "$S" --light "$T/light8.json" --show error --error-scale 0.1 $R -o "$T/es.png"
"$B" render "$T/eo.json" --scene "$S" --light "$T/light8.json" --show error --error-scale 0.1 $R -o "$T/eo.png"
oiiotool "$T/es.png" "$T/eo.png" --mosaic 2x1 -o "$DOCS/shading_error.png"

[ "${PLOT:-1}" = 1 ] && "$ROOT/build/prtbake-error-plot" -o "$DOCS/error_vs_bands.png" --samples 1024 "$ROOT/assets/sphere_on_plane.glb" \
  "$ROOT/assets/box_room.glb" "$ROOT/assets/torus_knot.glb" "$ROOT/assets/instanced.gltf"
ls -la "$DOCS"
