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

set(PRT_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wfloat-conversion)
if(PRTBAKE_SANITIZE)
  # Our asserts (invariants, not input checks) are on in the sanitizer build, whatever the build type.
  add_compile_options(-UNDEBUG -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The core library: everything the CLI, the tests, the benchmark and the fuzzer call.
add_library(prt_core STATIC
  src/prt/sh.cpp
  src/prt/sampling.cpp
  src/prt/hemisphere.cpp
  src/prt/scene.cpp
  src/prt/asset_uri.cpp
  src/prt/gltf_loader.cpp
  src/prt/gltf_decode.cpp
  src/prt/gltf_writer.cpp
  src/prt/glb.cpp
  src/prt/trace.cpp
  src/prt/sum_tree.cpp
  src/prt/bake.cpp
  src/prt/input_file.cpp
  src/prt/json_read.cpp
  src/prt/output.cpp
  src/prt/pipeline.cpp
  src/prt/procedural.cpp
  src/prt/ply_loader.cpp
  # issue 6: lighting, images, preview renders, projection error
  src/prt/image_module.cpp
  src/prt/light.cpp
  src/prt/render.cpp
  src/prt/projection_error.cpp
  src/prt/gltf_baked.cpp
  src/prt/compare.cpp
  src/prt/shard.cpp
  src/prt/jobs.cpp
)
target_include_directories(prt_core PUBLIC src)
target_compile_options(prt_core PRIVATE ${PRT_WARNINGS})
target_compile_definitions(prt_core PUBLIC PRTBAKE_VERSION="${PROJECT_VERSION}")

# Images (OpenImageIO) in a module of their own, loaded by image_module.cpp only when an image is read or
# written: linked into the executables, OpenImageIO's 250 libraries cost every start 0.2 s and 125 MiB.
add_library(prtbake-image MODULE src/prt/image_io.cpp)
set_target_properties(prtbake-image PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}")
target_include_directories(prtbake-image PRIVATE src)
target_compile_options(prtbake-image PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-image PRIVATE OpenImageIO::OpenImageIO)
set_source_files_properties(src/prt/image_module.cpp PROPERTIES
  COMPILE_DEFINITIONS "PRTBAKE_IMAGE_MODULE=\"$<TARGET_FILE:prtbake-image>\"")
add_dependencies(prt_core prtbake-image)
# Each third-party library is used by as few sources as possible:
#   tinygltf: gltf_loader.cpp   Embree: trace.cpp   Draco, meshoptimizer: gltf_decode.cpp
#   OpenImageIO: image_io.cpp (the module prtbake-image)   nlohmann-json: gltf_writer.cpp, output.cpp, gltf_decode.cpp, light.cpp,
#   gltf_baked.cpp, compare.cpp
target_link_libraries(prt_core PRIVATE embree TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
                               draco::draco meshoptimizer::meshoptimizer ${CMAKE_DL_LIBS}
                               PUBLIC TBB::tbb)

add_executable(prtbake src/cli/main.cpp)
target_compile_options(prtbake PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake PRIVATE prt_core CLI11::CLI11)

add_executable(prtbake-make-assets tools/make_assets.cpp)
target_compile_options(prtbake-make-assets PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-make-assets PRIVATE prt_core)

# The benchmark (README, Performance): raw Embree occlusion against the full bake on the same rays.
add_executable(prtbake-bench tools/bench.cpp)
target_compile_options(prtbake-bench PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-bench PRIVATE prt_core)
target_compile_definitions(prtbake-bench PRIVATE PRTBAKE_SOURCE="${PROJECT_SOURCE_DIR}")

if(PRTBAKE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PRTBAKE_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # The loader alone (no Embree), instrumented for coverage, with ASan and UBSan.
  set(PRT_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_executable(prtbake-fuzz-loader tools/fuzz_loader.cpp src/prt/asset_uri.cpp src/prt/glb.cpp src/prt/gltf_loader.cpp src/prt/gltf_decode.cpp src/prt/input_file.cpp
                                     src/prt/scene.cpp)
  target_include_directories(prtbake-fuzz-loader PRIVATE src)
  target_compile_options(prtbake-fuzz-loader PRIVATE ${PRT_WARNINGS} ${PRT_FUZZ_FLAGS})
  target_link_options(prtbake-fuzz-loader PRIVATE ${PRT_FUZZ_FLAGS})
  target_link_libraries(prtbake-fuzz-loader PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json draco::draco
                                                    meshoptimizer::meshoptimizer)
endif()
add_executable(prtbake-error-plot tools/error_plot.cpp)
target_compile_options(prtbake-error-plot PRIVATE ${PRT_WARNINGS})
target_link_libraries(prtbake-error-plot PRIVATE prt_core)

if(PRTBAKE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
