find_package(GTest REQUIRED)

add_executable(prt_tests
  test_sh.cpp
  test_hemisphere.cpp
  test_bake.cpp
  test_cli.cpp
  test_samples.cpp
  test_broken.cpp
  test_light.cpp
  test_render.cpp
)
target_compile_options(prt_tests PRIVATE ${PRT_WARNINGS})
target_link_libraries(prt_tests PRIVATE prt_core nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(prt_tests PRIVATE
  PRTBAKE_EXE="$<TARGET_FILE:prtbake>"
  PRTBAKE_ASSETS="${PROJECT_SOURCE_DIR}/assets"
  PRTBAKE_SHARED="${PROJECT_SOURCE_DIR}/../shared")
add_dependencies(prt_tests prtbake)

include(GoogleTest)
gtest_discover_tests(prt_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The benchmark must keep working: a quick run on one small scene (it prints figures; nothing is timed).
add_test(NAME bench_smoke COMMAND prtbake-bench --quick --scenes box_room)
