// fuzz_loader.cpp - libFuzzer target for the glTF loader (built with -DPRTBAKE_FUZZ=ON and clang; see
// README, "Fuzzing"). Each input is one whole file, .glb or .gltf: it is loaded from memory with small
// limits (so that legitimately large claims are refused quickly instead of allocating gigabytes) and with
// external buffers resolved in a folder that does not exist. The loader must either fail with a message
// or return a scene satisfying the invariants of scene.h; anything else aborts.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "prt/gltf/gltf_loader.h"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_loader: invariant violated: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  prt::LoadOptions options;
  options.limits.maxFileBytes = uint64_t(1) << 24;
  options.limits.maxElements = uint64_t(1) << 20;
  options.limits.maxSceneVertices = uint64_t(1) << 21;
  // Images are OpenImageIO's to decode (a module the fuzzer does not instrument); the materials and their
  // references are still read.
  options.surfaces = prt::Surfaces::None;
  prt::Scene scene;
  std::string error;
  const bool ok = prt::loadGltfFromMemory("fuzz-input", std::string(reinterpret_cast<const char*>(data), size),
                                          "/nonexistent-prtbake-fuzz-dir", options, &scene, &error);
  if (!ok) {
    check(!error.empty(), "failure without a message");
    check(error.rfind("fuzz-input: ", 0) == 0, "message does not name the file");
    check(scene.instances.empty() && scene.primitives.empty(), "failure with a partial scene");
    return 0;
  }
  size_t vertices = 0;
  for (const prt::Instance& in : scene.instances) {
    check(in.primitive >= 0 && size_t(in.primitive) < scene.primitives.size(), "instance primitive out of range");
    for (double m : in.world.m) check(std::isfinite(m), "non-finite world matrix");
    vertices += scene.primitives[in.primitive].positions.size();
  }
  check(vertices <= options.limits.maxSceneVertices, "vertex limit exceeded");
  for (const prt::Primitive& p : scene.primitives) {
    check(p.triangles.size() % 3 == 0, "triangle list not a multiple of 3");
    check(p.normals.empty() || p.normals.size() == p.positions.size(), "normal count");
    check(p.positions.size() <= options.limits.maxElements, "element limit exceeded");
    for (uint32_t i : p.triangles) check(i < p.positions.size(), "triangle index out of range");
    for (const prt::Vec3f& v : p.positions)
      for (int c = 0; c < 3; ++c) check(std::isfinite(v[c]), "non-finite position");
  }
  return 0;
}
