#!/usr/bin/env bash
# Quick start, part 2: install what is missing, build, and run every test through CTest:
# the Release build, then the same suite built with AddressSanitizer + UndefinedBehaviorSanitizer.
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
START=$SECONDS
STAGE=$SECONDS
stage_done() { echo "== stage took $((SECONDS - STAGE)) s: $1"; STAGE=$SECONDS; }
install_packages
install_node
stage_done "packages"

echo "== Release build and tests"
build build -DCMAKE_BUILD_TYPE=Release
stage_done "Release build"
ctest --test-dir "$ROOT/build" --output-on-failure -j "$JOBS"
stage_done "Release tests"

echo "== ASan + UBSan build and tests"
# -O1 -g1, as the sanitizers' documentation suggests: line tables are all their reports need, and the build
# takes 2.5x less time than at -O2 -g (the test files' json/gtest/tinygltf templates dominate it).
# A unity build (each layer's sources compiled as one or two translation units; the test sources, with their own
# flags, stay apart): the json, tinygltf and Embree headers and their templates are compiled once a layer instead of
# once a file, 187 -> 145 s on the 2-core machine (tools/bench.md). The Release build stays one unit a file, so an
# include a file forgets is still caught there.
build build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DPRTBAKE_SANITIZE=ON -DCMAKE_UNITY_BUILD=ON
stage_done "ASan + UBSan build"
# intercept_tls_get_addr=0: LeakSanitizer (GCC 12) misreads some dynamic-TLS blocks of dlopen'd libraries as
# glibc 2.19's layout and crashes scanning a bogus range ("Tracer caught signal 11", google/sanitizers#1322;
# hit by a process that loads the OpenImageIO module after a bake, depending on the binary's layout). Off,
# dynamic TLS is not scanned for pointers, which can only add reports (of memory held there alone), never
# hide a leak.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:intercept_tls_get_addr=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir "$ROOT/build-asan" --output-on-failure -j "$JOBS"
stage_done "ASan + UBSan tests"

echo "== libFuzzer smoke run of the glTF loader (clang, ASan + UBSan)"
PRTBAKE_FUZZ_OPT=-O0 "$ROOT/tools/fuzz.sh" 15
stage_done "fuzz build and smoke run"
echo "== all stages: $((SECONDS - START)) s"

# Everything above stops the script at the first failure (set -e), so reaching here means all passed.
count() { ctest --test-dir "$1" -N | awk '/Total Tests:/ {print $3}'; }
echo "tests: $(( $(count "$ROOT/build") + $(count "$ROOT/build-asan") )) passed, 0 failed"
