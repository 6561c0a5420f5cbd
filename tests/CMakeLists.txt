find_package(GTest REQUIRED)

# The sanitizer build (PRTBAKE_SANITIZE) instruments the library and the executables; the test sources
# themselves are compiled without instrumentation and without optimisation (-O0). Their gtest and nlohmann-json
# templates were most of that build's time (test_outputs.cpp: 83 s instrumented at -O1, 23 s plain, 11 s plain at
# -O0, on the 2-core machine; tools/bench.md), and everything they call (the prt_* libraries, prtbake) is still
# built at -O1 and checked by ASan and UBSan.
# prt_tests' 18 files there share one precompiled header of what most of them include (gtest, nlohmann-json and the
# standard headers under them): their objects' compiler time 142 -> 114 s, measured one after the other (tools/bench.md).
# The Release build compiles every test file on its own, so an include a file forgets is still caught there. No
# unity build for the tests: their anonymous namespaces share names.
function(prt_test_flags target)
  if(PRTBAKE_SANITIZE)
    target_compile_options(${target} PRIVATE -fno-sanitize=all -O0)
    target_compile_definitions(${target} PRIVATE PRTBAKE_SANITIZED)
    set_target_properties(${target} PROPERTIES UNITY_BUILD OFF)
  endif()
endfunction()

add_executable(prt_tests
  test_sh.cpp
  test_sum_tree.cpp
  test_hemisphere.cpp
  test_bake.cpp
  test_cli.cpp
  test_samples.cpp
  test_broken.cpp
  test_light.cpp
  test_render.cpp
  test_trust.cpp
  test_bounce.cpp
  test_fit.cpp
  test_probes.cpp
  test_probe_light.cpp
  test_lightmap.cpp
  test_paths.cpp
  test_contact.cpp
  test_normal_map.cpp
  test_cache.cpp
)
target_compile_options(prt_tests PRIVATE ${PRT_WARNINGS})
prt_test_flags(prt_tests)
if(PRTBAKE_SANITIZE)
  target_precompile_headers(prt_tests PRIVATE <gtest/gtest.h> <nlohmann/json.hpp> <filesystem> <functional> <random> <string> <vector>)
endif()
target_link_libraries(prt_tests PRIVATE prt_testing nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(prt_tests PRIVATE
  PRTBAKE_EXE="$<TARGET_FILE:prtbake>"
  PRTBAKE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  PRTBAKE_SHARED="${PROJECT_SOURCE_DIR}/../shared")
add_dependencies(prt_tests prtbake)

include(GoogleTest)
# COST: `ctest -j` starts the costlier tests first (a fresh build tree has no timings of its own yet), so the
# longest ones (the viewer's screenshots, the sample models, the benchmark) do not run alone at the end.
# Labels say what a test needs beyond the build: "shared" reads ../shared/gltf-samples (and, for the
# BakedGltf ones, Node.js too), "node" runs Node.js (the glTF-Validator from npm). `ctest -LE shared` runs
# without the sample models, `ctest -LE "node|shared"` without Node.js either.
set(PRT_SHARED_TESTS "Samples.*:Broken.PlyFiles")
gtest_discover_tests(prt_tests TEST_FILTER "-${PRT_SHARED_TESTS}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
gtest_discover_tests(prt_tests TEST_FILTER "${PRT_SHARED_TESTS}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS shared COST 20)

# The cluster recipes (tools/cluster/): each one's own bake and merge lines run locally, the shard index from
# the variable its scheduler sets, and the merge equals one whole bake.
add_test(NAME cluster_recipes COMMAND bash "${PROJECT_SOURCE_DIR}/tools/cluster/test_recipes.sh" "$<TARGET_FILE:prtbake>"
                                      "${PROJECT_SOURCE_DIR}/assets/box_room.glb")
set_tests_properties(cluster_recipes PROPERTIES TIMEOUT 300)
# The layers of src/prt include only those before them (tools/check_layers.sh).
add_test(NAME check_layers COMMAND bash "${PROJECT_SOURCE_DIR}/tools/check_layers.sh" "${PROJECT_SOURCE_DIR}/src")
# Every file a comment in src/, tests/ or tools/ names exists (tools/check_comment_paths.sh).
add_test(NAME check_comment_paths COMMAND bash "${PROJECT_SOURCE_DIR}/tools/check_comment_paths.sh" "${PROJECT_SOURCE_DIR}")
# The C++ files are formatted as .clang-format says (tools/check_format.sh --fix formats them).
add_test(NAME check_format COMMAND bash "${PROJECT_SOURCE_DIR}/tools/check_format.sh")
# No function in src/ is longer than 150 lines (tools/function_lengths.sh, universal-ctags).
add_test(NAME function_lengths COMMAND bash "${PROJECT_SOURCE_DIR}/tools/function_lengths.sh" 150 "${PROJECT_SOURCE_DIR}/src")
# The benchmark must keep working: a quick run on one small scene (it prints figures; nothing is timed). The
# sanitizer build does not build it: its bakes are the library's, which the other tests check there.
if(NOT PRTBAKE_SANITIZE)
  add_test(NAME bench_smoke COMMAND prtbake-bench --quick --scenes box_room)
  set_tests_properties(bench_smoke PROPERTIES COST 25)
  # The re-bake benchmark (64 rays): both of its cached re-bakes must be identical to the clean bake.
  add_test(NAME bench_cache_smoke COMMAND prtbake-bench --cache --quick)
  set_tests_properties(bench_cache_smoke PROPERTIES PASS_REGULAR_EXPRESSION "identical to a clean bake.*identical to a clean bake"
                                                    FAIL_REGULAR_EXPRESSION "DIFFERENT|cache: ")
endif()
# Outputs for engines and CI: shards and merge, compare and info, goldens (test_outputs.cpp).
add_executable(prt_output_tests test_outputs.cpp)
target_compile_options(prt_output_tests PRIVATE ${PRT_WARNINGS})
prt_test_flags(prt_output_tests)
target_link_libraries(prt_output_tests PRIVATE prt_testing GTest::gtest GTest::gtest_main)
target_compile_definitions(prt_output_tests PRIVATE
  PRTBAKE_EXE="$<TARGET_FILE:prtbake>"
  PRTBAKE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  PRTBAKE_GOLDENS="${CMAKE_CURRENT_SOURCE_DIR}/goldens")
add_dependencies(prt_output_tests prtbake)
gtest_discover_tests(prt_output_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The baked glTF (test_gltf_baked.cpp): validated with the Khronos glTF-Validator, which the setup fixture
# installs from npm into the build tree (tools/install_gltf_validator.sh); reloaded with tinygltf, an
# independent reader. If the validator cannot be installed the fixture fails and these tests are reported
# as not run, so the suite fails.
set(PRTBAKE_VALIDATOR_DIR "${PROJECT_BINARY_DIR}/gltf-validator")
add_test(NAME gltf_validator_install
         COMMAND bash "${PROJECT_SOURCE_DIR}/tools/install_gltf_validator.sh" "${PRTBAKE_VALIDATOR_DIR}")
set_tests_properties(gltf_validator_install PROPERTIES FIXTURES_SETUP gltf_validator TIMEOUT 300 LABELS node)
add_executable(prt_gltf_tests test_gltf_baked.cpp)
target_compile_options(prt_gltf_tests PRIVATE ${PRT_WARNINGS})
prt_test_flags(prt_gltf_tests)
target_link_libraries(prt_gltf_tests PRIVATE prt_testing TinyGLTF::TinyGLTF draco::draco GTest::gtest GTest::gtest_main)
target_compile_definitions(prt_gltf_tests PRIVATE
  PRTBAKE_EXE="$<TARGET_FILE:prtbake>"
  PRTBAKE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  PRTBAKE_SHARED="${PROJECT_SOURCE_DIR}/../shared"
  PRTBAKE_VALIDATOR_DIR="${PRTBAKE_VALIDATOR_DIR}"
  PRTBAKE_VALIDATE_JS="${PROJECT_SOURCE_DIR}/tools/validate_gltf.js")
add_dependencies(prt_gltf_tests prtbake)
set(PRT_GLTF_SHARED_TESTS "BakedGltf.SampleModelsValidateAndMatchTheManifest:BakedGltf.PassesImagesThroughByteForByte:BakedGltf.ReBakingKeepsATransferStillUsedElsewhere")
gtest_discover_tests(prt_gltf_tests TEST_FILTER "-${PRT_GLTF_SHARED_TESTS}" DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED gltf_validator LABELS node)
gtest_discover_tests(prt_gltf_tests TEST_FILTER "${PRT_GLTF_SHARED_TESTS}" DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED gltf_validator LABELS shared COST 30)  # they need Node.js too (the fixture)

# The three.js viewer (tools/viewer): its npm packages from the lock file, then its headless-Chromium
# screenshots of two baked assets, and of probe-lit spheres, against prtbake render of the same camera
# (tools/viewer/test_viewer.sh).
# Without node, npm, the registry or chromium the fixture or the test fails: never skipped.
# The viewer's and the lightmap-UV helper's tests check JavaScript and Python against prtbake; the sanitizer build
# (whose C++ tests cover the bakes and renders they call) leaves them to the Release build: 65 s of its time.
if(NOT PRTBAKE_SANITIZE)
  add_test(NAME viewer_install COMMAND bash "${PROJECT_SOURCE_DIR}/tools/viewer/install.sh")
  set_tests_properties(viewer_install PROPERTIES FIXTURES_SETUP viewer TIMEOUT 300 LABELS node)
  add_test(NAME viewer_matches_render COMMAND bash "${PROJECT_SOURCE_DIR}/tools/viewer/test_viewer.sh" "$<TARGET_FILE:prtbake>"
                                              "${PROJECT_SOURCE_DIR}/assets")
  set_tests_properties(viewer_matches_render PROPERTIES FIXTURES_REQUIRED viewer TIMEOUT 300 LABELS node COST 60)
  # The lightmap-UV helper (tools/lightmap_uvs/: xatlas from PyPI in a virtual environment of the build tree) on
  # models of ../shared: unwrapped, validated, baked with lightmaps.
  add_test(NAME lightmap_uvs COMMAND bash "${PROJECT_SOURCE_DIR}/tools/lightmap_uvs/test_lightmap_uvs.sh" "$<TARGET_FILE:prtbake>"
                                     "${PRTBAKE_VALIDATOR_DIR}" "${PROJECT_SOURCE_DIR}/../shared/gltf-samples")
  set_tests_properties(lightmap_uvs PROPERTIES FIXTURES_REQUIRED "gltf_validator;viewer" TIMEOUT 600 LABELS "shared;node" COST 40
                       ENVIRONMENT "PRTBAKE_LIGHTMAP_UVS_VENV=${PROJECT_BINARY_DIR}/lightmap-uvs-venv")
endif()
