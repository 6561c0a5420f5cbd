#!/usr/bin/env bash
# tools/fuzz.sh [SECONDS] [libFuzzer options...]: builds the libFuzzer target for the glTF loader in
# build-fuzz/ (clang, -fsanitize=fuzzer,address,undefined; -DPRTBAKE_FUZZ=ON) and fuzzes it for SECONDS
# (default 25). The seed corpus is regenerated each run from assets/ and small generated files (plus a few
# self-contained models of ../shared/gltf-samples when present); new inputs accumulate in
# build-fuzz/corpus. Any crash, leak, UB report, timeout or out-of-memory stops the run with a non-zero
# exit and leaves the input in build-fuzz/artifacts/. tools/test.sh runs it as a smoke test.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
SECS="${1:-25}"
shift || true
DIR="$ROOT/build-fuzz"

echo "== libFuzzer build (build-fuzz)"
# -O1 -g1, as for the sanitizer build (tools/test.sh): line tables are all the reports need. PRTBAKE_FUZZ_OPT=-O0
# (tools/test.sh's smoke run) builds in 18 s instead of 40 s and runs fewer inputs a second, which a 15-second smoke
# run can spare.
OPT="${PRTBAKE_FUZZ_OPT:--O1}"
CXX=clang++ cmake -S "$ROOT" -B "$DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$OPT -g1" \
  -DPRTBAKE_FUZZ=ON -DPRTBAKE_TESTS=OFF \
  > "$DIR.configure.log" 2>&1 || { cat "$DIR.configure.log"; exit 1; }
cmake --build "$DIR" --parallel "$JOBS" --target prtbake-fuzz-loader

SEEDS="$DIR/seeds"
rm -rf "$SEEDS"
mkdir -p "$SEEDS" "$DIR/corpus" "$DIR/artifacts"
# The bundled assets that are small enough to mutate quickly.
for f in "$ROOT"/assets/*.glb "$ROOT"/assets/*.gltf; do
  if [ -f "$f" ] && [ "$(stat -c %s "$f")" -le 65536 ]; then cp "$f" "$SEEDS/"; fi
done
# A one-triangle .gltf with an embedded buffer: positions, normals, unsigned short indices.
tri_b64="$(printf '\0\0\0\0\0\0\0\0\0\0\0\0\0\0\200\77\0\0\0\0\0\0\0\0\0\0\0\0\0\0\200\77\0\0\0\0\0\0\0\0\0\0\0\0\0\0\200\77\0\0\0\0\0\0\0\0\0\0\200\77\0\0\0\0\0\0\0\0\0\0\200\77\0\0\1\0\2\0\0\0' | base64 -w0)"
cat > "$SEEDS/triangle.gltf" <<JSON
{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
 "nodes":[{"mesh":0,"children":[1],"translation":[1,2,3]},{"mesh":0,"matrix":[-1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2},{"attributes":{"POSITION":0},"mode":5}]}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
  {"bufferView":1,"componentType":5126,"count":3,"type":"VEC3"},
  {"bufferView":2,"componentType":5123,"count":3,"type":"SCALAR"},
  {"componentType":5122,"normalized":true,"count":3,"type":"VEC3",
   "sparse":{"count":1,"indices":{"bufferView":2,"componentType":5123},"values":{"bufferView":1}}}],
 "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":36,"byteStride":12},
  {"buffer":0,"byteOffset":72,"byteLength":6}],
 "buffers":[{"byteLength":80,"uri":"data:application/octet-stream;base64,$tri_b64"}]}
JSON
# Self-contained real models (Draco with its buffer embedded, meshopt, GPU instancing, sparse, skins, morphs).
S="$ROOT/../shared/gltf-samples"
if [ -d "$S" ]; then
  for f in Box/glTF-Binary/Box.glb SimpleInstancing/glTF-Binary/SimpleInstancing.glb \
           Duck/glTF-Meshopt/Duck-vp-3-vt-3-vn-3.glb Duck/glTF-Meshopt/Duck-vp-12-vt-12-vn-12.glb \
           SimpleSparseAccessor/glTF-Embedded/SimpleSparseAccessor.gltf SimpleSkin/glTF-Embedded/SimpleSkin.gltf \
           SimpleMorph/glTF-Embedded/SimpleMorph.gltf MultipleScenes/glTF-Embedded/MultipleScenes.gltf \
           MeshPrimitiveModes/glTF-Embedded/MeshPrimitiveModes.gltf BoxInterleaved/glTF-Binary/BoxInterleaved.glb; do
    if [ -f "$S/$f" ]; then cp "$S/$f" "$SEEDS/$(echo "$f" | tr '/' '_')"; fi
  done
  if [ -f "$S/Box/glTF-Draco/Box.gltf" ]; then
    sed "s#\"uri\": \"Box.bin\"#\"uri\": \"data:application/octet-stream;base64,$(base64 -w0 "$S/Box/glTF-Draco/Box.bin")\"#" \
      "$S/Box/glTF-Draco/Box.gltf" > "$SEEDS/Box-Draco-embedded.gltf"
  fi
fi

echo "== fuzzing the glTF loader for ${SECS}s ($(ls "$SEEDS" | wc -l) seeds, corpus $DIR/corpus)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "$DIR/prtbake-fuzz-loader" -max_total_time="$SECS" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -artifact_prefix="$DIR/artifacts/" -print_final_stats=1 "$@" "$DIR/corpus" "$SEEDS"
