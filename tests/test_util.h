// Shared helpers for the tests: in-memory scenes, temporary folders, running the CLI.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "prt/app/pipeline.h"
#include "prt/bake/bake.h"
#include "prt/files/output.h"
#include "prt/scene/image.h"
#include "prt/scene/scene.h"
#include "prt/testing/gltf_writer.h"

namespace testutil {

#ifdef PRTBAKE_EXE
inline const std::string kExe = PRTBAKE_EXE;  // the prtbake executable under test
#endif

using prt::kPi;                                  // the one definition of pi (math/vec.h)
inline const double kT0 = std::sqrt(kPi) / 2.0;  // t_0 of an unoccluded vertex
#ifdef PRTBAKE_ASSETS
inline const std::string kAssets = PRTBAKE_ASSETS;  // the bundled sample assets
#endif

// The sanitizer build (PRTBAKE_SANITIZE, tests/CMakeLists.txt) leaves to the Release build the sample models whose
// bake is mostly Embree's tracing at scale, through the code paths every smaller model takes: under ASan
// MetalRoughSpheresNoTextures (528,291 vertices) was 8.8 s of each of the two tests that bake every sample model.
#ifdef PRTBAKE_SANITIZED
inline constexpr bool kSanitized = true;
#else
inline constexpr bool kSanitized = false;
#endif
inline bool leftToTheReleaseBuild(const std::string& samplePath) {
  return kSanitized && samplePath.find("MetalRoughSpheresNoTextures") != std::string::npos;
}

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

// Appends the bytes of v (a number, as the machine holds it: little-endian) to bin, as a glTF buffer holds it.
template <typename T>
void appendBytes(std::string& bin, const T& v) {
  bin.append(reinterpret_cast<const char*>(&v), sizeof v);
}

struct RunResult {
  int status;          // the exit status; -1 if the command was killed by a signal
  std::string output;  // stdout and stderr, as written, through one pipe
};

// How run() starts a command. There is no shell in between: argv[0] is executed directly (looked up in PATH
// when it has no '/'), and every argument reaches the command as it is, whatever characters it holds.
struct RunOptions {
  std::string cwd;               // the command's working directory; empty: the test's own
  std::vector<std::string> env;  // NAME=VALUE entries set for the command, over the test's environment
  bool discardStderr = false;    // stderr to /dev/null: output is then stdout alone
  // Called in the test once the command's process exists and before it executes argv[0], with its pid (the
  // command's own: exec keeps it), e.g. to make a file named after it first.
  std::function<void(pid_t pid)> beforeExec;
};

// A command started by start(): its process and the read end of its output pipe, until finish() waits for it.
struct Started {
  pid_t pid = -1;
  int output = -1;
  std::string error;  // why it did not start (pid -1)
};

// The program a command runs: argv[0] itself if it names a path, else the first executable file of that name
// in PATH (as execvp finds it, but before the fork, so that the child only calls async-signal-safe functions).
inline std::string programPath(const std::string& name) {
  if (name.find('/') != std::string::npos) return name;
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    std::error_code ec;
    if (::access(candidate.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(candidate, ec)) return candidate;
  }
  return "";
}

// Starts argv with stdin from /dev/null and stdout and stderr into one pipe (see RunOptions).
inline Started start(const std::vector<std::string>& argv, const RunOptions& options = {}) {
  Started s;
  const std::string program = argv.empty() ? "" : programPath(argv[0]);
  if (program.empty()) {
    s.error = "testutil::run: " + (argv.empty() ? std::string("no command") : argv[0] + ": not found in PATH");
    return s;
  }
  // Everything the child needs is made here: between fork and exec it may only call async-signal-safe functions.
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e, name = entry.substr(0, entry.find('=') + 1);
    const bool replaced = std::any_of(options.env.begin(), options.env.end(), [&](const std::string& x) { return x.rfind(name, 0) == 0; });
    if (!replaced) env.push_back(entry);
  }
  env.insert(env.end(), options.env.begin(), options.env.end());
  std::vector<char*> args, envp;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  for (const std::string& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  args.push_back(nullptr);
  envp.push_back(nullptr);
  const std::string cannot = "testutil::run: cannot execute " + program + (options.cwd.empty() ? "" : " in " + options.cwd) + "\n";
  int out[2] = {-1, -1}, go[2] = {-1, -1};
  const int devnull = ::open("/dev/null", O_RDWR | O_CLOEXEC);
  if (devnull < 0 || ::pipe2(out, O_CLOEXEC) != 0 || (options.beforeExec && ::pipe2(go, O_CLOEXEC) != 0)) {
    for (int fd : {devnull, out[0], out[1]})
      if (fd >= 0) ::close(fd);
    s.error = "testutil::run: no pipe or no /dev/null";
    return s;
  }
  s.pid = ::fork();
  if (s.pid == 0) {
    if (go[0] >= 0) {
      ::close(go[1]);
      char c;
      while (::read(go[0], &c, 1) < 0 && errno == EINTR) {
      }
    }
    ::dup2(devnull, 0);
    ::dup2(out[1], 1);
    ::dup2(options.discardStderr ? devnull : out[1], 2);
    if (options.cwd.empty() || ::chdir(options.cwd.c_str()) == 0) ::execve(program.c_str(), args.data(), envp.data());
    ssize_t ignored = ::write(2, cannot.data(), cannot.size());
    (void)ignored;
    ::_exit(127);  // as a shell's "not found"
  }
  ::close(out[1]);
  ::close(devnull);
  if (s.pid < 0) {
    ::close(out[0]);
    s.error = "testutil::run: fork failed";
  } else {
    s.output = out[0];
  }
  if (go[0] >= 0) {
    ::close(go[0]);
    if (s.pid > 0) options.beforeExec(s.pid);
    const char c = 1;
    ssize_t ignored = ::write(go[1], &c, 1);
    (void)ignored;
    ::close(go[1]);
  }
  return s;
}

// Waits for a started command: its output up to its end, then its exit status.
inline RunResult finish(Started& s) {
  RunResult r{-1, s.error};
  if (s.pid < 0) return r;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(s.output, buf, sizeof buf);
    if (n > 0) {
      r.output.append(buf, size_t(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(s.output);
  int st = 0;
  while (::waitpid(s.pid, &st, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  s.pid = -1;
  return r;
}

// Runs a command to its end: run({kExe, "bake", in, "-o", out, "--samples", "16"}).
inline RunResult run(const std::vector<std::string>& argv, const RunOptions& options = {}) {
  Started s = start(argv, options);
  return finish(s);
}

// The arguments of `a` followed by those of `b`: a command line built from parts.
inline std::vector<std::string> concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// A command line as one string, for messages only (an argument with a space or a quote, or an empty one, is
// shown in single quotes; nothing runs it).
inline std::string commandLine(const std::vector<std::string>& argv) {
  std::string out;
  for (const std::string& a : argv) {
    if (!out.empty()) out += ' ';
    const bool plain = !a.empty() && a.find_first_of(" \t\n'\"\\$`*?[]{}()<>|&;#~!") == std::string::npos;
    if (plain) {
      out += a;
      continue;
    }
    out += '\'';
    for (char c : a) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
    out += '\'';
  }
  return out;
}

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

// A PNG of the given RGBA pixels (values in [0, 1], 8 bits), through the image module.
inline std::string pngBytes(int w, int h, const std::vector<float>& rgba, const TempDir& dir) {
  prt::Image img(w, h, 4);
  img.pixels = rgba;
  std::string error;
  const std::string path = dir.file("texture.png");
  EXPECT_TRUE(prt::writeImage(path, img, &error)) << error;
  return readAll(path);
}

// The bake helpers of the tests, one of each kind. bakeScene: a bake of an in-memory scene, which must
// succeed; bakeStored: the same as stored. bakeFile: `prtbake bake input -o output` through the pipeline with
// these sampling settings; bakeFileShard and bakeStandardBeside: the same with the settings most tests vary.
// bakeGltfArgs: the command line of a bake with a baked glTF, for run().
inline prt::BakeResult bakeScene(const prt::Scene& scene, const prt::BakeSettings& s) {
  prt::BakeResult r;
  std::string error;
  EXPECT_TRUE(prt::bake(scene, s, &r, &error)) << error;
  return r;
}
// bakeScene's bake as stored (prt::storedBake: what render and error take, as readBake gives it from disk).
inline prt::StoredBake bakeStored(const prt::Scene& scene, const prt::BakeSettings& s) { return prt::storedBake(s, bakeScene(scene, s)); }
inline prt::PipelineResult bakeFile(const std::string& input, const std::string& output, const prt::BakeSettings& s) {
  prt::PipelineOptions o;
  o.input = input;
  o.output = output;
  o.settings = s;
  return prt::runBakePipeline(o);
}
// bakeFile with the default settings but for the samples, the shard (shard of shards; 0 of 1: the whole bake)
// and the seed.
inline prt::PipelineResult bakeFileShard(const std::string& input, const std::string& output, int samples, int shard = 0, int shards = 1,
                                         uint64_t seed = 0) {
  prt::BakeSettings s;
  s.samples = samples;
  s.shard = shard;
  s.shards = shards;
  s.seed = seed;
  return bakeFile(input, output, s);
}
// A standard-projection bake of input through the pipeline, written beside it (as NAME.json), which must succeed.
inline prt::PipelineResult bakeStandardBeside(const std::string& input, int samples) {
  prt::BakeSettings s;
  s.samples = samples;
  s.projection = prt::Projection::Standard;
  prt::PipelineResult r = bakeFile(input, input.substr(0, input.find_last_of('.')) + ".json", s);
  EXPECT_TRUE(r.ok) << r.error;
  return r;
}
#ifdef PRTBAKE_EXE
// The command line `prtbake bake in -o manifest --gltf gltf --samples 16 --quiet --bands N` (concat() adds options).
inline std::vector<std::string> bakeGltfArgs(const std::string& in, const std::string& manifest, const std::string& gltf, int bands) {
  return {kExe, "bake", in, "-o", manifest, "--gltf", gltf, "--samples", "16", "--quiet", "--bands", std::to_string(bands)};
}
#endif

}  // namespace testutil
