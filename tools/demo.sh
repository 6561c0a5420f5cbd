#!/usr/bin/env bash
# Quick start, part 1: install what is missing, build build/prtbake, bake the bundled sample scene.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_packages
build build -DCMAKE_BUILD_TYPE=Release

OUT="$ROOT/build/demo"
mkdir -p "$OUT"
echo "== baking assets/sphere_on_plane.glb (3 bands, 1024 rays per vertex, optimal projection)"
"$ROOT/build/prtbake" bake "$ROOT/assets/sphere_on_plane.glb" -o "$OUT/sphere_on_plane.json"
echo "== manifest: $OUT/sphere_on_plane.json, coefficients: $OUT/sphere_on_plane.bin"
"$ROOT/build/prtbake" info "$OUT/sphere_on_plane.json" 2>/dev/null || head -c 600 "$OUT/sphere_on_plane.json"

echo "== procedural sky -> SH lighting -> preview render"
"$ROOT/build/prtbake" sky -o "$OUT/sky.exr"
"$ROOT/build/prtbake" light "$OUT/sky.exr" -o "$OUT/sky_light.json" --bands 3
"$ROOT/build/prtbake" render "$OUT/sphere_on_plane.json" --scene "$ROOT/assets/sphere_on_plane.glb" \
  --light "$OUT/sky_light.json" --albedo 0.8 -o "$OUT/sphere_on_plane.png"
"$ROOT/build/prtbake" render "$OUT/sphere_on_plane.json" --scene "$ROOT/assets/sphere_on_plane.glb" \
  --show ao -o "$OUT/sphere_on_plane_ao.png"
echo "== projection error of the bake (standard vs optimal vs regularised)"
"$ROOT/build/prtbake" error "$OUT/sphere_on_plane.json" --scene "$ROOT/assets/sphere_on_plane.glb"
echo "== interreflection: assets/cornell_box.glb with 3 bounces (RGB transfer: colour bleeding off the red and green walls)"
"$ROOT/build/prtbake" bake "$ROOT/assets/cornell_box.glb" -o "$OUT/cornell_box.json" --bounces 3 --gltf "$OUT/cornell_box.glb"
"$ROOT/build/prtbake" render "$OUT/cornell_box.json" --scene "$ROOT/assets/cornell_box.glb" --light "$OUT/sky_light.json" \
  --look-at 0 1 4.2 0 1 0 --fov 45 -o "$OUT/cornell_box.png"
echo "== lightmaps: assets/lightmap_courtyard.glb (90 vertices) with 128 x 128 lightmaps of transfer, rendered through them"
"$ROOT/build/prtbake" bake "$ROOT/assets/lightmap_courtyard.glb" -o "$OUT/lightmap_courtyard.json" --lightmap 128
"$ROOT/build/prtbake" render "$OUT/lightmap_courtyard.json" --scene "$ROOT/assets/lightmap_courtyard.glb" --light "$OUT/sky_light.json" \
  --albedo 0.8 -o "$OUT/lightmap_courtyard.png"
echo "== preview: $OUT/sphere_on_plane.png, ambient occlusion: $OUT/sphere_on_plane_ao.png, bounces: $OUT/cornell_box.png, lightmaps: $OUT/lightmap_courtyard.png"
echo "== the baked glTF in the three.js viewer: tools/view.sh $OUT/cornell_box.glb $OUT/sky_light.json (prints the URL to open)"
