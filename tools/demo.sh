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
