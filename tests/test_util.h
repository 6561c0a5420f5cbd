// Shared helpers for the tests: in-memory scenes, temporary folders, running the CLI.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "prt/app/pipeline.h"
#include "prt/bake/bake.h"
#include "prt/scene/scene.h"
#include "prt/testing/gltf_writer.h"

namespace testutil {

#ifdef PRTBAKE_EXE
inline const std::string kExe = PRTBAKE_EXE;  // the prtbake executable under test
#endif

using prt::kPi;  // the one definition of pi (math/vec.h)

inline prt::Primitive toPrimitive(const prt::GltfPrimitiveData& d, int mesh = 0) {
  prt::Primitive p;
  p.mesh = mesh;
  p.primitive = 0;
  p.positions = d.positions;
  p.normals = d.normals;
  p.triangles = d.indices;
  p.texcoords[0] = d.texcoords;
  p.texcoords[1] = d.texcoords1;
  p.colors = d.colors;
  p.material = d.material;
  return p;
}

// Adds a primitive and one instance of it.
inline void addInstance(prt::Scene& s, const prt::GltfPrimitiveData& d, const prt::Mat4& world = prt::Mat4::identity()) {
  s.primitives.push_back(toPrimitive(d, int(s.primitives.size())));
  s.instances.push_back({int(s.instances.size()), int(s.primitives.size() - 1), world});
}

inline std::array<double, 3> randomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  for (;;) {
    double x = g(rng), y = g(rng), z = g(rng);
    double l = std::sqrt(x * x + y * y + z * z);
    if (l > 1e-6) return {x / l, y / l, z / l};
  }
}

// A random rotation matrix (row-major) from a random unit quaternion.
inline void randomRotation(std::mt19937_64& rng, double r[3][3]) {
  std::normal_distribution<double> g;
  double q[4];
  double l = 0;
  for (double& c : q) {
    c = g(rng);
    l += c * c;
  }
  l = std::sqrt(l);
  const prt::Mat4 m = prt::Mat4::rotation(q[0] / l, q[1] / l, q[2] / l, q[3] / l);
  m.linear(r);
}

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "prtbake-test-XXXXXX").string();
    path = mkdtemp(&tmpl[0]);
  }
  ~TempDir() { std::filesystem::remove_all(path); }
  std::string file(const std::string& name) const { return (path / name).string(); }
};

inline std::string readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

inline void writeAll(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary);
  f << bytes;
}

struct RunResult {
  int status;
  std::string output;  // stdout and stderr
};

// Runs a shell command, capturing stdout and stderr together.
inline RunResult run(const std::string& command) {
  RunResult r{-1, {}};
  std::FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

// The path of the running test binary.
inline std::string selfExe() { return std::filesystem::read_symlink("/proc/self/exe").string(); }

// The .glb and .gltf files directly in dir (the bundled assets), sorted.
inline std::vector<std::string> gltfFilesIn(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".glb" || ext == ".gltf") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The names of the files in dir.
inline std::set<std::string> fileNames(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

// The bake helpers of the tests, one of each kind. bakeScene: a bake of an in-memory scene, which must
// succeed. bakeFile: `prtbake bake input -o output` through the pipeline with these sampling settings.
inline prt::BakeResult bakeScene(const prt::Scene& scene, const prt::BakeSettings& s) {
  prt::BakeResult r;
  std::string error;
  EXPECT_TRUE(prt::bake(scene, s, &r, &error)) << error;
  return r;
}
inline prt::PipelineResult bakeFile(const std::string& input, const std::string& output, const prt::BakeSettings& s) {
  prt::PipelineOptions o;
  o.input = input;
  o.output = output;
  o.settings = s;
  return prt::runBakePipeline(o);
}

}  // namespace testutil
