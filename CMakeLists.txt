cmake_minimum_required(VERSION 3.20)
project(prtbake VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PRTBAKE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PRTBAKE_TESTS "Build the test suite" ON)
option(PRTBAKE_FUZZ "Build the libFuzzer target prtbake-fuzz-loader (clang only; see README, Fuzzing)" OFF)

# Dependencies: all from Debian packages (see README, "Building").
find_package(embree 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(draco REQUIRED)          # KHR_draco_mesh_compression (libdraco-dev)
find_package(meshoptimizer REQUIRED)  # EXT_meshopt_compression (libmeshoptimizer-dev)
find_package(OpenImageIO REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # the least-squares vertex fit's sparse solver (bake/vertex_fit.cpp)

set(PRT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion)
if(PRTBAKE_SANITIZE)
  # Our asserts (invariants, not input checks) are on in the sanitizer build, whatever the build type.
  add_compile_options(-UNDEBUG -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The core library, in layers (src/prt/<layer>/), each a static library that depends only on those above it
# in this list (tools/check_layers.sh, a CTest test, checks the includes):
#   math   SH, sampling, the hemisphere Gram matrix, the sum tree       scene  our Scene types, images, input checks
#   gltf   glTF in (tinygltf, Draco, meshopt), URIs, the glb container bake   tracing (Embree), the bake, its error
#   files  the manifest, atomic writes, JSON reading, the baked glTF    shade  light, images, preview renders
#   app    the pipelines behind the subcommands (bake, merge, compare, render/error jobs)
# prt_core is all of them: what the CLI, the tests, the benchmark and the fuzzer call. prt_testing holds the
# fixtures that only the tests and tools use (procedural scenes, glTF authoring, the PLY reader).
# Each third-party library is used by as few sources as possible: tinygltf gltf/gltf_loader.cpp; Embree
# bake/trace.cpp; Draco gltf/draco.cpp; meshoptimizer gltf/meshopt.cpp; OpenImageIO scene/image_io.cpp (the module
# prtbake-image); nlohmann-json gltf/prepass.cpp, gltf/document.h (the input's JSON, kept for the baked glTF),
# files/output.cpp, files/gltf_baked.cpp, shade/light.cpp, app/compare.cpp, testing/gltf_writer.cpp.
function(prt_layer name)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} STATIC ${L_SOURCES})
  target_include_directories(${name} PUBLIC src)
  target_compile_options(${name} PRIVATE ${PRT_WARNINGS})
  target_link_libraries(${name} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE})
endfunction()
prt_layer(prt_math SOURCES src/prt/math/sh.cpp src/prt/math/sampling.cpp src/prt/math/hemisphere.cpp src/prt/math/sum_tree.cpp)
target_compile_definitions(prt_math PUBLIC PRTBAKE_VERSION="${PROJECT_VERSION}")
prt_layer(prt_scene SOURCES src/prt/scene/scene.cpp src/prt/scene/paths.cpp src/prt/scene/input_file.cpp src/prt/scene/image_module.cpp src/prt/scene/texture.cpp src/prt/scene/normal_map.cpp
          PUBLIC prt_math PRIVATE ${CMAKE_DL_LIBS})
prt_layer(prt_gltf SOURCES src/prt/gltf/asset_uri.cpp src/prt/gltf/glb.cpp src/prt/gltf/gltf_loader.cpp src/prt/gltf/document.cpp
          src/prt/gltf/prepass.cpp src/prt/gltf/draco.cpp src/prt/gltf/meshopt.cpp
          PUBLIC prt_scene PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json draco::draco meshoptimizer::meshoptimizer)
prt_layer(prt_bake SOURCES src/prt/bake/settings.cpp src/prt/bake/trace.cpp src/prt/bake/albedo.cpp src/prt/bake/bake.cpp src/prt/bake/bounce.cpp src/prt/bake/buried.cpp src/prt/bake/probes.cpp src/prt/bake/engine_transfer.cpp src/prt/bake/vertex_fit.cpp src/prt/bake/point_tracer.cpp src/prt/bake/sparse_solve.cpp src/prt/bake/lightmap.cpp src/prt/bake/lightmap_bake.cpp
          src/prt/bake/projection_error.cpp
          PUBLIC prt_scene TBB::tbb PRIVATE embree Eigen3::Eigen)
prt_layer(prt_files SOURCES src/prt/files/settings_json.cpp src/prt/files/output.cpp src/prt/files/lightmap_files.cpp src/prt/files/json_read.cpp src/prt/files/gltf_baked.cpp src/prt/files/probe_files.cpp
          PUBLIC prt_bake prt_gltf PRIVATE nlohmann_json::nlohmann_json)
prt_layer(prt_shade SOURCES src/prt/shade/light.cpp src/prt/shade/probe_light.cpp src/prt/shade/render.cpp
          PUBLIC prt_files PRIVATE nlohmann_json::nlohmann_json)
prt_layer(prt_app SOURCES src/prt/app/pipeline.cpp src/prt/app/bake_cache.cpp src/prt/app/shard.cpp src/prt/app/compare.cpp src/prt/app/jobs.cpp
          src/prt/app/shade_job.cpp src/prt/app/probe_pipeline.cpp
          PUBLIC prt_shade PRIVATE nlohmann_json::nlohmann_json)
add_library(prt_core INTERFACE)
target_link_libraries(prt_core INTERFACE prt_app)
prt_layer(prt_testing SOURCES src/prt/testing/procedural.cpp src/prt/testing/ply_loader.cpp src/prt/testing/gltf_writer.cpp
          PUBLIC prt_core PRIVATE nlohmann_json::nlohmann_json)

# Images (OpenImageIO) in a module of their own, loaded by scene/image_module.cpp only when an image is read or
# written: linked into the executables, OpenImageIO's 250 libraries cost every start 0.2 s and 125 MiB.
add_library(prtbake-image MODULE src/prt/scene/image_io.cpp)
set_target_properties(prtbake-image PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
target_include_directories(prtbake-image PRIVATE src)
target_compile_options(prtbake-image PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-image PRIVATE OpenImageIO::OpenImageIO)
set_source_files_properties(src/prt/scene/image_module.cpp PROPERTIES
  COMPILE_DEFINITIONS "PRTBAKE_IMAGE_MODULE=\"$<TARGET_FILE:prtbake-image>\"")
add_dependencies(prt_scene prtbake-image)

add_executable(prtbake src/cli/main.cpp)
target_compile_options(prtbake PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake PRIVATE prt_core CLI11::CLI11)
if(PRTBAKE_SANITIZE)
  # Still instrumented, but not optimised: CLI11's templates made it the sanitizer build's longest compile (35 s
  # at -O1 on the 2-core machine), and a thin CLI gains nothing from -O1.
  set_source_files_properties(src/cli/main.cpp PROPERTIES COMPILE_OPTIONS "-O0")
  # (The gltf, files and app layers at -O0 built 58 s of CPU faster, and their tests ran slower by about as much:
  # GLM's and the loader's per-element functions are calls at -O0; Broken.AbsurdCounts took 25 s instead of 12.)
endif()

add_executable(prtbake-make-assets tools/make_assets.cpp)
target_compile_options(prtbake-make-assets PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-make-assets PRIVATE prt_testing)

# The benchmark (README, Performance): raw Embree occlusion against the full bake on the same rays.
add_executable(prtbake-bench tools/bench.cpp)
target_compile_options(prtbake-bench PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-bench PRIVATE prt_testing)
target_compile_definitions(prtbake-bench PRIVATE PRTBAKE_SOURCE="${PROJECT_SOURCE_DIR}")

if(PRTBAKE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PRTBAKE_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # The loader alone (no Embree), instrumented for coverage, with ASan and UBSan.
  set(PRT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_executable(prtbake-fuzz-loader tools/fuzz_loader.cpp src/prt/gltf/asset_uri.cpp src/prt/gltf/glb.cpp src/prt/gltf/gltf_loader.cpp src/prt/gltf/document.cpp
                                     src/prt/gltf/prepass.cpp src/prt/gltf/draco.cpp src/prt/gltf/meshopt.cpp src/prt/scene/input_file.cpp
                                     src/prt/scene/scene.cpp src/prt/scene/paths.cpp src/prt/scene/texture.cpp src/prt/scene/normal_map.cpp src/prt/scene/image_module.cpp
                                     src/prt/math/sampling.cpp)
  target_include_directories(prtbake-fuzz-loader PRIVATE src)
  target_compile_options(prtbake-fuzz-loader PRIVATE ${PRT_WARNINGS} ${PRT_FUZZ_FLAGS})
  target_link_options(prtbake-fuzz-loader PRIVATE ${PRT_FUZZ_FLAGS})
  target_link_libraries(prtbake-fuzz-loader PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json draco::draco
                                                    meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS})
  add_dependencies(prtbake-fuzz-loader prtbake-image)
endif()
add_executable(prtbake-error-plot tools/error_plot.cpp)
target_compile_options(prtbake-error-plot PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-error-plot PRIVATE prt_core)
if(PRTBAKE_SANITIZE)  # tools no sanitized test runs: not in its default build
  set_target_properties(prtbake-bench prtbake-make-assets prtbake-error-plot PROPERTIES EXCLUDE_FROM_ALL ON)
endif()

if(PRTBAKE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
