// prtbake-bench: how fast the bake is against Embree's own speed, on the same rays, in one run.
//
//   build/prtbake-bench [--quick] [--samples N] [--scenes a,b,...] [--quality] [--coherence] [--memory] [--bounces] [--fit]
//                       [--lightmap] [--probes] [--cache]
//
// For each scene, thread count (1 and all cores) and sample count (256, 1024; --samples N: N only) it times, after the same
// preparation (BVH build, tables):
//   raw      Baker::traceOnly(plainOrder = true): generating and tracing exactly the rays of the bake,
//            each vertex's in plain sample order, in incoherent rtcOccluded1M streams of 1024 rays, nothing
//            else (no SH work): the best plain strategy;
//   sorted   Baker::traceOnly() in the bake's own order (sortRays, bake.h): the same rays, each vertex's in
//            Morton order of its sample points, so that Embree's packets (16 rays wide with AVX-512, 8 with
//            AVX2) hold neighbouring directions;
//   bake     the full default bake (tracing in the sorted order, projection, rotation, output files),
//            bands 3 and 5, writing a new OUT.json and OUT.bin into a folder of their own (as a first bake,
//            or CI on a clean clone); "write ms" is the part spent writing them;
//   rebake   in a second pass over the scenes (after every new output is written: see main), raw again
//            and the same bake writing over an existing output that is already on disk (as a re-bake):
//            the temporary file renamed over the old one makes ext4 write the new data out at once (its
//            auto_da_alloc safeguard for replace-by-rename), and the old output is freed, which costs some
//            0.5-0.8 ms a bake of the small scenes on the EPYC VM of 2026-12-18; "replace ms" is that write.
// bake/raw is the gain of the product over raw incoherent tracing, bake/sort its overhead over its own
// tracing, rebake/raw the gain when an output is replaced.
// Each figure is the best of interleaved runs (at least `repeats`, and enough for 1.5e8 rays, at most 60),
// so that the ratios are measured in one run on a shared machine. Peak memory is measured in a child process
// (its VmHWM less its resident size before loading) against the sum of scene data, Embree's BVH and
// geometry (its memory monitor) and the output buffer, with how much of it is code pages; then the peak of
// a second bake in that process, which is the bake's data alone (memoryChild). --memory prints only the
// memory figures.
// --fit (alone): point against least-squares vertex values at equal rays (timeFits).
// --lightmap (alone): point against least-squares lightmaps at equal rays, texels/s and surface errors
// (timeLightmaps), on assets/lightmap_courtyard.glb unless --scenes names others with lightmap UVs.
// --cache (alone): the incremental re-bake on the benchmark level, clean against the re-bake after moving a prop
// (timeCache).
// After them (or alone with --bounces): the bounce rows (timeBounces) of the bunny, box_room and cornell_box.
// --quality prints the bunny's RMS coefficient error against a 65,536-ray reference for the Sobol and the
// independent random sampler.
// --coherence (instead of the timing matrix) bounds what coherence across vertices (neighbouring origins,
// one direction) can gain with this Embree on this machine: every vertex's rays towards a shared set of
// sphere directions, traced in four orders (see coherenceBound), at about 64, 256 and 1024 rays per vertex
// (--quick: 64; sets of more than 1.5e8 rays are skipped).
#include <fcntl.h>
#include <malloc.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "prt/app/bake_cache.h"
#include "prt/bake/bake.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/files/output.h"
#include "prt/testing/ply_loader.h"
#include "prt/testing/procedural.h"
#include "prt/math/sampling.h"
#include "prt/bake/trace.h"
#include "prt/bake/lightmap.h"
#include "prt/bake/probes.h"
#include "prt/bake/vertex_fit.h"

namespace {

const std::string kSource = PRTBAKE_SOURCE;

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

prt::Scene largeScene() {
  // 5 x 5 torus knots, 1024 x 24 each: 640,625 vertices, 1,228,800 triangles, on a ground plane.
  prt::Scene s;
  prt::Primitive knot;
  const prt::GltfPrimitiveData k = prt::torusKnot(2, 3, 1.0, 0.45, 0.22, 1024, 24);
  knot.positions = k.positions;
  knot.normals = k.normals;
  knot.triangles = k.indices;
  s.primitives.push_back(knot);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) s.instances.push_back({i * 5 + j, 0, prt::Mat4::translation(i * 2.6, 0, j * 2.6)});
  return s;
}

// A coarse floor (5 x 5 quads, 8 m) with a 2 m block resting on it, two instances: the fit tests' scene of
// buried floor vertices (tests/test_fit.cpp).
prt::Scene floorBlockScene() {
  prt::Scene s;
  for (const prt::GltfPrimitiveData& d : {prt::grid({-4, 0, 4}, {8, 0, 0}, {0, 0, -8}, 5, 5), prt::box({-1, 0, -1}, {1, 2, 1}, 2, false)}) {
    prt::Primitive p;
    p.mesh = int(s.primitives.size());
    p.primitive = 0;
    p.positions = d.positions;
    p.normals = d.normals;
    p.triangles = d.indices;
    s.primitives.push_back(p);
    s.instances.push_back({p.mesh, p.mesh, prt::Mat4::identity()});
  }
  return s;
}

bool loadScene(const std::string& name, prt::Scene* scene, std::string* error, bool texcoords = false) {
  if (name == "large") {
    *scene = largeScene();
    return true;
  }
  if (name == "floor_block") {
    *scene = floorBlockScene();
    return true;
  }
  if (name == "bunny") return prt::loadPly(kSource + "/../shared/gltf-samples/StanfordBunny/ply/bun_zipper.ply", scene, error);
  prt::LoadOptions lo;
  lo.texcoords = texcoords;
  for (const char* ext : {".glb", ".gltf"}) {
    const std::string path = kSource + "/assets/" + name + ext;
    if (std::ifstream(path)) return prt::loadGltf(path, lo, scene, error);
  }
  *error = "no such scene: " + name;
  return false;
}

size_t sceneBytes(const prt::Scene& s) {
  size_t b = 0;
  for (const prt::Primitive& p : s.primitives)
    b += p.positions.size() * sizeof(prt::Vec3f) + p.normals.size() * sizeof(prt::Vec3f) + p.triangles.size() * 4;
  return b + s.instances.size() * sizeof(prt::Instance);
}

struct Timing {
  double seconds = 1e300;
};

// A field of /proc/self/status in KiB (VmRSS, VmHWM), or 0.
long statusKb(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string key = std::string(field) + ":";
  while (std::getline(f, line))
    if (line.rfind(key, 0) == 0) return std::atol(line.c_str() + key.size());
  return 0;
}

// One bake as a user runs it: load `name`, bake at all threads, write the output (then removed). The parts
// the memory is compared with: scene data, Embree's BVH and geometry, the output buffer.
struct MemoryParts {
  size_t scene = 0, bvh = 0, out = 0;
};
// The settings of a bounce row (timeBounces): the standard projection, the materials' albedo where the scene
// has materials, else a constant 0.5 (the PLY bunny has none).
prt::BakeSettings bounceSettings(const prt::Scene& scene, int samples, int bounces) {
  prt::BakeSettings s;
  s.samples = samples;
  s.projection = prt::Projection::Standard;
  s.bounces = bounces;
  if (scene.materials.empty()) s.albedo = {prt::AlbedoSource::Constant, 0.5};
  return s;
}

bool bakeOnce(const std::string& name, int samples, MemoryParts* parts, int bounces = -1) {
  std::string error;
  prt::Scene scene;
  if (!loadScene(name, &scene, &error)) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return false;
  }
  prt::BakeSettings s;
  s.samples = samples;
  if (bounces >= 0) s = bounceSettings(scene, samples, bounces);
  prt::BakeResult r;
  if (!prt::bake(scene, s, &r, &error)) return false;
  const std::string out = "/tmp/prtbake-bench-" + std::to_string(::getpid()) + ".json";
  if (!prt::writeBake(out, name, s, r, {}, &error)) return false;
  std::remove(out.c_str());
  std::remove(prt::bufferPathFor(out).c_str());
  *parts = {sceneBytes(scene), r.traceMemoryBytes, r.coefficients.size() * sizeof(float)};
  return true;
}

// Memory child (a fresh process, so VmHWM is its own). It bakes `name` twice and prints, in KiB: the
// resident size before loading and the peak of the first bake (the whole cost a user sees); how much of
// that growth is file-backed (RssFile: the pages of prtbake's and its libraries' code that the bake
// touched); and the peak of the second bake over its start, after the first bake's memory was returned
// (malloc_trim) and VmHWM reset (/proc/self/clear_refs): the code is then resident and the worker threads
// exist, so this is the bake's data alone. -1 if the reset is not available.
int memoryChild(const std::string& name, int samples, int bounces) {
  mallopt(M_ARENA_MAX, 1);  // one malloc arena for all threads, so that malloc_trim returns what was freed
  const long startKb = statusKb("VmRSS"), startFileKb = statusKb("RssFile");
  MemoryParts parts;
  if (!bakeOnce(name, samples, &parts, bounces)) return 1;
  const long hwmKb = statusKb("VmHWM"), fileKb = statusKb("RssFile") - startFileKb;
  malloc_trim(0);
  long dataKb = -1;
  {
    std::ofstream reset("/proc/self/clear_refs");
    reset << "5" << std::flush;
    if (reset) dataKb = 0;
  }
  if (dataKb == 0) {
    const long baseKb = statusKb("VmRSS");
    if (!bakeOnce(name, samples, &parts, bounces)) return 1;
    dataKb = statusKb("VmHWM") - baseKb;
  }
  std::printf("%zu %zu %zu %ld %ld %ld %ld\n", parts.scene, parts.bvh, parts.out, startKb, hwmKb, fileKb, dataKb);
  return 0;
}

struct MemoryFigures {
  MemoryParts parts;
  long base = 0, hwm = 0, file = 0, data = -1;  // KiB
  double peak() const { return double(hwm - base) * 1024.0; }
  double sum() const { return double(parts.scene + parts.bvh + parts.out); }
};

bool memoryChildRun(const char* self, const std::string& name, int samples, MemoryFigures* m, int bounces = -1) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  pid_t pid = fork();
  if (pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    const std::string sm = std::to_string(samples), bm = std::to_string(bounces);
    execl(self, self, "--memory-child", name.c_str(), sm.c_str(), bm.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  char buf[256] = {};
  ssize_t n = read(fds[0], buf, sizeof buf - 1);
  close(fds[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  return n > 0 && std::sscanf(buf, "%zu %zu %zu %ld %ld %ld %ld", &m->parts.scene, &m->parts.bvh, &m->parts.out, &m->base, &m->hwm,
                              &m->file, &m->data) == 7;
}

// Peak memory against scene + BVH + output: the whole peak, what of it is code pages, and the bake's data
// alone (memoryChild). On scenes of a few thousand triangles the whole peak is mostly the runtime's fixed
// part (code pages, worker threads and their stacks, allocator arenas, Embree's device), and the data
// varies by some 0.1 MiB from run to run (which threads take part in the BVH build and allocate their own
// blocks), so small scenes are measured in `runs` children and the range is printed.
void measureMemory(const char* self, const std::string& name, int samples, int runs) {
  std::vector<MemoryFigures> ms;
  for (int r = 0; r < runs; ++r) {
    MemoryFigures m;
    if (!memoryChildRun(self, name, samples, &m)) {
      std::printf("  memory: child failed\n");
      return;
    }
    ms.push_back(m);
  }
  auto range = [&](auto value) {
    double lo = 1e300, hi = -1e300;
    for (const MemoryFigures& m : ms) lo = std::min(lo, value(m)), hi = std::max(hi, value(m));
    return std::pair<double, double>(lo, hi);
  };
  const double mib = 1048576.0;
  const MemoryFigures& m = ms.front();
  const auto peak = range([&](const MemoryFigures& x) { return x.peak() / mib; });
  const auto file = range([&](const MemoryFigures& x) { return x.file / 1024.0; });
  std::printf(
      "  memory (%d samples, all threads, %d runs): peak %.2f-%.2f MiB over a %.1f MiB baseline (%.1f-%.1f MiB of it code "
      "pages); scene %.2f + BVH %.2f + output %.2f = %.2f MiB; ratio %.2f-%.2f\n",
      samples, runs, peak.first, peak.second, m.base / 1024.0, file.first, file.second, m.parts.scene / mib, m.parts.bvh / mib,
      m.parts.out / mib, m.sum() / mib, peak.first * mib / m.sum(), peak.second * mib / m.sum());
  if (range([](const MemoryFigures& x) { return double(x.data); }).first < 0) {
    std::printf("  memory, data alone: n/a (no /proc/self/clear_refs)\n");
    return;
  }
  const auto data = range([&](const MemoryFigures& x) { return x.data / 1024.0; });
  std::printf("  memory, data alone (a second bake in the same process): peak %.2f-%.2f MiB; ratio %.2f-%.2f\n", data.first, data.second,
              data.first * mib / m.sum(), data.second * mib / m.sum());
}

// Where the timed bakes write: a private folder (mkdtemp), and in it a folder of its own for every output,
// created untimed before the bake, as a CI job or a user writes into a folder of a few files. (Into one
// folder that already holds the run's hundreds of earlier outputs, the lookups and the insertion of a new
// name cost more: on the EPYC VM of 2026-12-18 a new output's write was 0.27-0.32 ms there, 0.15-0.21 ms
// in a fresh folder.) Nothing is removed until the end of the run: see main.
class OutputArea {
 public:
  OutputArea() {
    char dir[] = "/tmp/prtbake-bench-XXXXXX";
    if (::mkdtemp(dir)) root_ = dir;
  }
  ~OutputArea() { removeAll(); }
  bool ok() const { return !root_.empty(); }
  // A new, empty folder's OUT.json.
  std::string freshManifest() {
    const std::string dir = root_ + "/" + std::to_string(folders_.size());
    if (::mkdir(dir.c_str(), 0755) != 0) return std::string();
    folders_.push_back(dir);
    return dir + "/out.json";
  }
  void removeAll() {
    for (const std::string& d : folders_) {
      for (const std::string& f : {d + "/out.json", prt::bufferPathFor(d + "/out.json")}) std::remove(f.c_str());
      ::rmdir(d.c_str());
    }
    folders_.clear();
    if (!root_.empty()) ::rmdir(root_.c_str());
    root_.clear();
  }

 private:
  std::string root_;
  std::vector<std::string> folders_;
};

// Waits until a bake's two files are on the disk (fsync).
void settleOutput(const std::string& manifest) {
  for (const std::string& p : {manifest, prt::bufferPathFor(manifest)}) {
    const int fd = ::open(p.c_str(), O_RDONLY);
    if (fd < 0) continue;
    ::fsync(fd);
    ::close(fd);
  }
}

// One configuration of a scene's timing: its settings (bands 3) and one Baker (one BVH) per band count, 3
// and 5, so that raw, sorted and the bake trace the very same acceleration structure; reps repetitions.
struct Config {
  prt::BakeSettings base;
  std::vector<std::unique_ptr<prt::Baker>> bakers;
  double rays = 0;
  int reps = 0;
  prt::BakeSettings settings(int b) const {
    prt::BakeSettings s = base;
    s.bands = b ? 5 : 3;
    return s;
  }
};

// Calls fn(config) for each of the sample counts (rays per vertex), at 1 thread and all threads.
template <class Fn>
void forEachConfig(const prt::Scene& scene, const std::vector<int>& sampleCounts, int repeats, Fn fn) {
  const int all = int(std::max(1u, std::thread::hardware_concurrency()));
  for (int samples : sampleCounts)
    for (int threads : all > 1 ? std::vector<int>{1, all} : std::vector<int>{1}) {
      Config c;
      c.base.samples = samples;
      c.base.threads = threads;
      std::string error;
      for (int b = 0; b < 2; ++b) {
        c.bakers.push_back(prt::Baker::create(scene, c.settings(b), &error));
        if (!c.bakers.back()) {
          std::printf("  cannot prepare the bake: %s\n", error.c_str());
          return;
        }
      }
      c.rays = double(scene.vertexCount()) * samples;
      // Repeat until each figure rests on about 1.5e8 rays (best of; the machines are shared and noisy), at
      // most 60 times; one run (--quick, a smoke test of the benchmark itself) is one run.
      c.reps = repeats <= 1 ? 1 : std::max(repeats, std::min(60, int(std::ceil(1.5e8 / c.rays))));
      fn(c);
      std::fflush(stdout);
    }
}

bool loadForBench(const std::string& name, prt::Scene* scene) {
  std::string error;
  if (loadScene(name, scene, &error)) return true;
  std::printf("%s: %s\n", name.c_str(), error.c_str());
  return false;
}

// The first pass: raw, sorted and the full bake writing a new output, interleaved.
void timeBakes(const std::string& name, const std::vector<int>& sampleCounts, int repeats, OutputArea& area) {
  prt::Scene scene;
  if (!loadForBench(name, &scene)) return;
  std::printf("\n== %s: %zu instances, %zu vertices, %zu triangles\n", name.c_str(), scene.instances.size(), scene.vertexCount(),
              scene.triangleCount());
  std::printf("  %-7s %-7s %-5s %11s %11s %7s %11s %8s %8s %8s\n", "threads", "samples", "bands", "raw Mray/s", "sort Mray/s", "sort/raw",
              "bake Mray/s", "bake/raw", "bake/sort", "write ms");
  struct Row {
    int threads, samples, bands;
    double raw, sorted, bake;
  };
  std::vector<Row> rows;
  std::string error;
  forEachConfig(scene, sampleCounts, repeats, [&](const Config& c) {
    double tRaw[2] = {1e300, 1e300}, tSorted[2] = {1e300, 1e300}, tBake[2] = {1e300, 1e300}, tWrite[2] = {1e300, 1e300};
    for (int rep = 0; rep < c.reps; ++rep)
      for (int b = 0; b < 2; ++b) {
        double t0 = now();
        c.bakers[b]->traceOnly(true);
        tRaw[b] = std::min(tRaw[b], now() - t0);
        t0 = now();
        c.bakers[b]->traceOnly();
        tSorted[b] = std::min(tSorted[b], now() - t0);
        const std::string out = area.freshManifest();
        prt::BakeResult r;
        t0 = now();
        c.bakers[b]->run(&r);
        const double t1 = now();
        if (!prt::writeBake(out, name, c.settings(b), r, {}, &error)) std::printf("  write failed: %s\n", error.c_str());
        const double t2 = now();
        tBake[b] = std::min(tBake[b], t2 - t0);
        tWrite[b] = std::min(tWrite[b], t2 - t1);
        // Untimed: wait until the output is on the disk, so that none of it is in flight when the next
        // figures are taken.
        settleOutput(out);
      }
    for (int b = 0; b < 2; ++b) {
      rows.push_back(
          {c.base.threads, c.base.samples, b ? 5 : 3, c.rays / tRaw[b] * 1e-6, c.rays / tSorted[b] * 1e-6, c.rays / tBake[b] * 1e-6});
      const Row& r = rows.back();
      std::printf("  %-7d %-7d %-5d %11.2f %11.2f %8.3f %11.2f %8.3f %9.3f %8.2f\n", r.threads, r.samples, r.bands, r.raw, r.sorted,
                  r.sorted / r.raw, r.bake, r.bake / r.raw, r.bake / r.sorted, tWrite[b] * 1e3);
    }
  });
  for (const Row& a : rows)
    for (const Row& b : rows)
      if (a.threads == 1 && b.threads > 1 && a.samples == b.samples && a.bands == b.bands)
        std::printf("  scaling 1 -> %d threads, %d samples, %d bands: raw %.2fx, sorted %.2fx, bake %.2fx\n", b.threads, a.samples, a.bands,
                    b.raw / a.raw, b.sorted / a.sorted, b.bake / a.bake);
}

// The second pass: raw and the bake writing over an existing output, interleaved (the output replaced by
// each repetition was written, untimed, before the first).
void timeRebakes(const std::string& name, const std::vector<int>& sampleCounts, int repeats, OutputArea& area) {
  prt::Scene scene;
  if (!loadForBench(name, &scene)) return;
  std::printf("\n== %s, re-bake\n", name.c_str());
  std::printf("  %-7s %-7s %-5s %11s %12s %10s %10s\n", "threads", "samples", "bands", "raw Mray/s", "rebake Mray/s", "rebake/raw",
              "replace ms");
  std::string error;
  forEachConfig(scene, sampleCounts, repeats, [&](const Config& c) {
    double tRaw[2] = {1e300, 1e300}, tRebake[2] = {1e300, 1e300}, tReplace[2] = {1e300, 1e300};
    std::string outs[2];
    for (int b = 0; b < 2; ++b) {
      outs[b] = area.freshManifest();
      prt::BakeResult r;
      c.bakers[b]->run(&r);
      if (!prt::writeBake(outs[b], name, c.settings(b), r, {}, &error)) std::printf("  write failed: %s\n", error.c_str());
      settleOutput(outs[b]);
    }
    for (int rep = 0; rep < c.reps; ++rep)
      for (int b = 0; b < 2; ++b) {
        double t0 = now();
        c.bakers[b]->traceOnly(true);
        tRaw[b] = std::min(tRaw[b], now() - t0);
        prt::BakeResult r;
        t0 = now();
        c.bakers[b]->run(&r);
        const double t1 = now();
        if (!prt::writeBake(outs[b], name, c.settings(b), r, {}, &error)) std::printf("  write failed: %s\n", error.c_str());
        const double t2 = now();
        tRebake[b] = std::min(tRebake[b], t2 - t0);
        tReplace[b] = std::min(tReplace[b], t2 - t1);
        // Untimed, as above: the replaced data is being written out.
        settleOutput(outs[b]);
      }
    for (int b = 0; b < 2; ++b) {
      const double raw = c.rays / tRaw[b] * 1e-6, rebake = c.rays / tRebake[b] * 1e-6;
      std::printf("  %-7d %-7d %-5d %11.2f %12.2f %10.3f %10.2f\n", c.base.threads, c.base.samples, b ? 5 : 3, raw, rebake, rebake / raw,
                  tReplace[b] * 1e3);
    }
  });
}

// RMS coefficient error of the bunny against a high-sample reference, for both samplers.
void quality() {
  std::string error;
  prt::Scene scene;
  if (!loadScene("bunny", &scene, &error)) {
    std::printf("%s\n", error.c_str());
    return;
  }
  prt::BakeSettings s;
  s.projection = prt::Projection::Standard;
  s.bands = 3;
  s.samples = 65536;
  s.seed = 12345;  // the reference's own seed, independent of the test bakes
  prt::BakeResult ref;
  const double t0 = now();
  prt::bake(scene, s, &ref, &error);
  std::printf("\n== quality: bunny, standard projection, 3 bands; reference 65,536 rays/vertex (%.0f s)\n", now() - t0);
  std::printf("  %-8s %14s %14s %8s\n", "rays", "RMS sobol", "RMS random", "ratio");
  for (int n : {64, 256, 1024, 4096}) {
    double rms[2];
    for (int k = 0; k < 2; ++k) {
      s.samples = n;
      s.seed = 0;
      s.sampler = k ? prt::Sampler::Random : prt::Sampler::Sobol;
      prt::BakeResult r;
      prt::bake(scene, s, &r, &error);
      double sum = 0;
      for (size_t i = 0; i < r.coefficients.size(); ++i) {
        const double d = double(r.coefficients[i]) - ref.coefficients[i];
        sum += d * d;
      }
      rms[k] = std::sqrt(sum / r.coefficients.size());
    }
    std::printf("  %-8d %14.6f %14.6f %8.2f\n", n, rms[0], rms[1], rms[1] / rms[0]);
  }
}

// The most coherent rays a bake could trace, against the bake's own order. Every vertex traces towards
// those directions of one shared set of 2 x `samples` points on the sphere (spherical Fibonacci) that lie in
// its hemisphere (about `samples` rays per vertex, as in a bake), from its position offset along the
// normal. These rays are traced on one thread, in streams of 1024, in four orders:
//   vertex-major   each vertex's rays in turn (the bake's order), incoherent;
//   bundles        direction by direction, each direction's rays sorted along a 2D Morton curve of their
//                  origins projected on the plane perpendicular to it: exactly parallel rays from
//                  neighbouring origins, what a rasteriser-like "ray bundle" tracer would shoot;
//                  incoherent (Embree packs them into SIMD-wide packets and traverses them as packets
//                  while they agree);
//   bundles, coherent flag  the same streams flagged RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
//   shuffled       the same rays in random order (no locality at all), incoherent.
// Rays are generated into the stream from (vertex, direction) pairs in every order alike. The bundles'
// ratio to vertex-major bounds from above what grouping different vertices' rays by direction can gain: a
// bake's rays are cosine distributed about each vertex's own normal, so across vertices they can only be
// less parallel than the bundles. (It says nothing of ordering one vertex's own rays, which the bake does.)
void coherenceBound(const std::string& name, int samples) {
  std::string error;
  prt::Scene scene;
  if (!loadScene(name, &scene, &error)) {
    std::printf("%s: %s\n", name.c_str(), error.c_str());
    return;
  }
  // The orders are held as (vertex, direction) lists, 8 bytes a ray, three of them: bounded.
  if (double(scene.vertexCount()) * samples > 1.5e8) {
    std::printf("\n== coherence bound, %s, %d rays per vertex: skipped (%.0f M rays, more than 150 M)\n", name.c_str(), samples,
                double(scene.vertexCount()) * samples * 1e-6);
    return;
  }
  for (prt::Primitive& p : scene.primitives)
    if (p.normals.size() != p.positions.size()) prt::computeVertexNormals(p);
  std::unique_ptr<prt::Tracer> tracer = prt::Tracer::build(scene, 1, &error);
  if (!tracer) {
    std::printf("%s: %s\n", name.c_str(), error.c_str());
    return;
  }
  struct Origin {
    float p[3], n[3];
  };
  std::vector<Origin> origins;
  const prt::Bounds bounds = prt::worldBounds(scene);
  const double diagonal = bounds.diagonal();
  for (const prt::Instance& inst : scene.instances) {
    const prt::Primitive& prim = scene.primitives[inst.primitive];
    const prt::FrameTransforms ft = prt::frameTransforms(inst.world);
    for (size_t v = 0; v < prim.positions.size(); ++v) {
      const prt::Vec3f& pm = prim.positions[v];
      const prt::Vec3f& nm = prim.normals[v];
      const prt::Vec3d pw = inst.world.transformPoint({pm[0], pm[1], pm[2]});
      double n[3];
      for (int i = 0; i < 3; ++i) n[i] = ft.normal[i][0] * nm[0] + ft.normal[i][1] * nm[1] + ft.normal[i][2] * nm[2];
      const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0.0) || !std::isfinite(len)) continue;
      Origin o;
      for (int i = 0; i < 3; ++i) {
        o.n[i] = float(n[i] / len);
        o.p[i] = float(pw[i] + n[i] / len * 1e-5 * diagonal);
      }
      origins.push_back(o);
    }
  }
  const int directions = 2 * samples;
  std::vector<std::array<float, 3>> dirs(directions);
  for (int k = 0; k < directions; ++k) {
    const double z = 1.0 - 2.0 * (k + 0.5) / directions, r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = k * 2.399963229728653;  // the golden angle
    dirs[k] = {float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)};
  }
  auto faces = [&](uint32_t v, uint32_t k) {
    const Origin& o = origins[v];
    return o.n[0] * dirs[k][0] + o.n[1] * dirs[k][1] + o.n[2] * dirs[k][2] > 0.0f;
  };
  // Each order as a list of (vertex, direction) pairs.
  using Pair = std::pair<uint32_t, uint32_t>;
  std::vector<Pair> vertexMajor, bundles;
  for (uint32_t v = 0; v < origins.size(); ++v)
    for (uint32_t k = 0; k < uint32_t(directions); ++k)
      if (faces(v, k)) vertexMajor.push_back({v, k});
  bundles.reserve(vertexMajor.size());
  std::vector<std::pair<uint32_t, uint32_t>> keys;
  for (uint32_t k = 0; k < uint32_t(directions); ++k) {
    const auto& d = dirs[k];
    // (u, w, d) orthonormal; origins projected on (u, w), normalised by the scene's diagonal.
    const float a[3] = {std::fabs(d[0]) > 0.9f ? 0.0f : 1.0f, std::fabs(d[0]) > 0.9f ? 1.0f : 0.0f, 0.0f};
    float u[3] = {d[1] * a[2] - d[2] * a[1], d[2] * a[0] - d[0] * a[2], d[0] * a[1] - d[1] * a[0]};
    const float ul = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (float& c : u) c /= ul;
    const float w[3] = {d[1] * u[2] - d[2] * u[1], d[2] * u[0] - d[0] * u[2], d[0] * u[1] - d[1] * u[0]};
    keys.clear();
    for (uint32_t v = 0; v < origins.size(); ++v) {
      if (!faces(v, k)) continue;
      const Origin& o = origins[v];
      double c[3];
      for (int i = 0; i < 3; ++i) c[i] = o.p[i] - 0.5 * (bounds.lo[i] + bounds.hi[i]);
      const double x = (c[0] * u[0] + c[1] * u[1] + c[2] * u[2]) / diagonal + 0.5;
      const double y = (c[0] * w[0] + c[1] * w[1] + c[2] * w[2]) / diagonal + 0.5;
      keys.push_back({prt::morton2(uint32_t(std::clamp(x, 0.0, 1.0) * 65535.0), uint32_t(std::clamp(y, 0.0, 1.0) * 65535.0)), v});
    }
    std::sort(keys.begin(), keys.end());
    for (const auto& key : keys) bundles.push_back({key.second, k});
  }
  std::vector<Pair> shuffled = vertexMajor;
  std::mt19937_64 rng(1);
  std::shuffle(shuffled.begin(), shuffled.end(), rng);

  // Best of two passes; returns Mrays/s and the occluded fraction (the same in every order).
  auto rate = [&](const std::vector<Pair>& order, bool coherent, double* occludedFraction) {
    std::vector<prt::Ray> rays(1024);
    double best = 1e300;
    size_t occluded = 0;
    for (int rep = 0; rep < 2; ++rep) {
      occluded = 0;
      const double t0 = now();
      for (size_t i = 0; i < order.size(); i += rays.size()) {
        const size_t m = std::min(rays.size(), order.size() - i);
        for (size_t j = 0; j < m; ++j) {
          const Origin& o = origins[order[i + j].first];
          const auto& d = dirs[order[i + j].second];
          prt::Ray& r = rays[j];
          r.orgX = o.p[0], r.orgY = o.p[1], r.orgZ = o.p[2], r.tnear = 0.0f;
          r.dirX = d[0], r.dirY = d[1], r.dirZ = d[2], r.time = 0.0f;
          r.tfar = std::numeric_limits<float>::infinity();
          r.mask = 0xffffffffu, r.id = 0, r.flags = 0;
        }
        tracer->occluded(rays.data(), m, coherent);
        for (size_t j = 0; j < m; ++j) occluded += prt::Tracer::isOccluded(rays[j]);
      }
      best = std::min(best, now() - t0);
    }
    *occludedFraction = double(occluded) / double(order.size());
    return double(order.size()) / best * 1e-6;
  };
  std::printf("\n== coherence bound, %s: %zu vertices, %d shared directions, %.1f rays per vertex, %zu rays, 1 thread\n", name.c_str(),
              origins.size(), directions, double(vertexMajor.size()) / double(origins.size()), vertexMajor.size());
  double occ[4];
  const double base = rate(vertexMajor, false, &occ[0]);
  const double bundle = rate(bundles, false, &occ[1]);
  const double bundleCoherent = rate(bundles, true, &occ[2]);
  const double random = rate(shuffled, false, &occ[3]);
  std::printf("  %-32s %8.2f Mrays/s  ratio 1.00  (occluded %.4f)\n", "vertex-major (the bake's order)", base, occ[0]);
  std::printf("  %-32s %8.2f Mrays/s  ratio %.2f  (occluded %.4f)\n", "parallel bundles", bundle, bundle / base, occ[1]);
  std::printf("  %-32s %8.2f Mrays/s  ratio %.2f  (occluded %.4f)\n", "parallel bundles, coherent flag", bundleCoherent,
              bundleCoherent / base, occ[2]);
  std::printf("  %-32s %8.2f Mrays/s  ratio %.2f  (occluded %.4f)\n", "shuffled", random, random / base, occ[3]);
  std::fflush(stdout);
}

}  // namespace

// Bounce-sample rows: the 1-bounce bake with B = bounceSamples 64 .. samples (bounce.h): what its bounce pass
// costs against the direct pass (seconds over the 0-bounce bake's, best of `repeats`), and the RMS over the
// vertices of the error of t_0 (every channel) against a reference with 4 x the samples, all of them in the
// bounce pass, relative to the reference's RMS t_0.
void timeBounceSamples(const prt::Scene& scene, int samples, int repeats) {
  prt::BakeSettings ref = bounceSettings(scene, 4 * samples, 1);
  ref.bounceSamples = ref.samples;
  prt::BakeResult rr;
  std::string error;
  double direct = 1e300;
  prt::BakeResult r0;
  for (int rep = 0; rep < repeats; ++rep) {
    const double t0 = now();
    if (!prt::bake(scene, bounceSettings(scene, samples, 0), &r0, &error) || !prt::bake(scene, ref, &rr, &error)) {
      std::printf("  bounce samples: %s\n", error.c_str());
      return;
    }
    direct = std::min(direct, now() - t0);  // (the reference's time excluded below)
  }
  direct = 1e300;
  for (int rep = 0; rep < repeats; ++rep) {
    const double t0 = now();
    prt::bake(scene, bounceSettings(scene, samples, 0), &r0, &error);
    direct = std::min(direct, now() - t0);
  }
  const size_t nc = size_t(rr.coefficientCount), stride = size_t(rr.channels) * nc;
  double norm = 0;
  for (size_t v = 0; v < rr.vertices; ++v)
    for (int c = 0; c < rr.channels; ++c) norm += std::pow(rr.coefficients[v * stride + size_t(c) * nc], 2);
  std::printf("  bounce samples (1 bounce, %d samples; error against %d samples with all of them bouncing):\n", samples, ref.samples);
  for (int b = 64; b <= samples; b *= 2) {
    prt::BakeSettings s = bounceSettings(scene, samples, 1);
    s.bounceSamples = b;
    prt::BakeResult r;
    double best = 1e300;
    for (int rep = 0; rep < repeats; ++rep) {
      const double t0 = now();
      prt::bake(scene, s, &r, &error);
      best = std::min(best, now() - t0);
    }
    double e = 0;
    for (size_t v = 0; v < r.vertices; ++v)
      for (int c = 0; c < r.channels; ++c)
        e += std::pow(double(r.coefficients[v * stride + size_t(c) * nc]) - rr.coefficients[v * stride + size_t(c) * nc], 2);
    std::printf("    bounce samples %5d: pass %.2f x the direct pass, t_0 RMS error %.4f%s\n", b, (best - direct) / direct,
                std::sqrt(e / norm), b == prt::kDefaultBounceSamples ? "  (the default)" : "");
  }
}

// Bounce rows: the bake with 0, 1 and 3 bounces (bounceSettings; all threads; 1024 samples, --quick 256),
// best of `repeats` interleaved runs: seconds, the bake's rays (vertices x samples x passes, as its stats
// count them; a bounce re-traces only the rays the direct pass found occluded, as closest hits) per second,
// what a bounce adds over the 0-bounce bake relative to it
// (the target: at most 1), and the peak memory of each (a child process, as measureMemory) against
// the 0-bounce bake's plus the output's growth.
void timeBounces(const char* self, const std::string& name, bool quick, int repeats) {
  prt::Scene scene;
  if (!loadForBench(name, &scene)) return;
  const int samples = quick ? 256 : 1024;
  const int counts[3] = {0, 1, 3};
  double best[3] = {1e300, 1e300, 1e300};
  prt::BakeResult r[3];
  for (int rep = 0; rep < repeats; ++rep)
    for (int b = 0; b < 3; ++b) {
      std::string error;
      const double t0 = now();
      if (!prt::bake(scene, bounceSettings(scene, samples, counts[b]), &r[b], &error)) {
        std::printf("  bounces: %s\n", error.c_str());
        return;
      }
      best[b] = std::min(best[b], now() - t0);
    }
  const prt::BakeSettings s1 = bounceSettings(scene, samples, 1);
  std::printf("  bounces (%d samples, all threads, best of %d, albedo %s, %d channel(s)):\n", samples, repeats,
              prt::toString(s1.albedo.source), r[1].channels);
  MemoryFigures m0;
  const bool mem0 = memoryChildRun(self, name, samples, &m0, 0);
  for (int b = 0; b < 3; ++b) {
    MemoryFigures m;
    const bool mem = memoryChildRun(self, name, samples, &m, counts[b]);
    const double perBounce = counts[b] ? (best[b] - best[0]) / counts[b] / best[0] : 0.0;
    std::printf("    %d bounce(s): %8.3f s %8.2f Mrays/s", counts[b], best[b], double(r[b].rays) / best[b] * 1e-6);
    if (counts[b]) std::printf("  %.2f x the 0-bounce bake per bounce", perBounce);
    if (mem && mem0)
      std::printf("  peak %.2f MiB (%.2f x the 0-bounce bake's %.2f + output growth %.2f)", m.peak() / 1048576.0,
                  m.peak() / (m0.peak() + double(m.parts.out) - double(m0.parts.out)), m0.peak() / 1048576.0,
                  (double(m.parts.out) - double(m0.parts.out)) / 1048576.0);
    std::printf("\n");
  }
  timeBounceSamples(scene, samples, repeats);
}

// Fit rows (--fit): point sampling, the filled fit (the default, buried.h) and least-squares vertex values
// (vertex_fit.h) at equal total rays (point and filled: 1024 a vertex; least squares: 4 points a vertex, 256 rays
// each; --quick: a quarter), standard projection, all threads: seconds, and the surface error of t_0, the
// relative RMS of the interpolated vertex values against the transfer traced at 8 points a vertex (at least 2000
// per instance) with 16x the rays (16384; --quick: 4096), over all instances; and the same near contacts.
void timeFits(const std::string& name, bool quick) {
  prt::Scene scene;
  if (!loadForBench(name, &scene)) return;
  const int scale = quick ? 4 : 1;
  prt::BakeSettings ref;
  ref.projection = prt::Projection::Standard;
  ref.samples = 16384 / scale;
  prt::BakeSettings point = ref;
  point.samples = 1024 / scale;
  point.fit = prt::Fit::Point;
  prt::BakeSettings filled = point, ls = point;
  filled.fit = prt::Fit::Filled;
  ls.samples = 256 / scale;
  ls.fit = prt::Fit::LeastSquares;
  if (const char* sm = std::getenv("PRTBAKE_BENCH_SMOOTHNESS")) ls.smoothness = std::atof(sm);  // for tuning
  std::string error;
  constexpr int kFits = 3;
  const prt::BakeSettings* settings[kFits] = {&point, &filled, &ls};
  prt::BakeResult r[kFits];
  double seconds[kFits];
  for (int k = 0; k < kFits; ++k) {
    const double t0 = now();
    if (!prt::bake(scene, *settings[k], &r[k], &error)) {
      std::printf("  fit: %s\n", error.c_str());
      return;
    }
    seconds[k] = now() - t0;
  }
  // Near contacts: the points on triangles with a vertex whose point-sampled transfer is zero (in contact,
  // buried, or seeing no sky), where that zero is interpolated into the visible surface: within one edge.
  double err[kFits] = {}, norm = 0, errNear[kFits] = {}, normNear = 0;
  size_t near = 0;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const prt::Primitive& prim = scene.primitives[size_t(scene.instances[i].primitive)];
    const size_t first = r[0].instances[i].firstVertex;
    const auto pts = prt::surfacePoints(scene, i, std::max<size_t>(2000, 8 * prim.positions.size()), 12345);
    std::vector<float> rv;
    std::vector<uint8_t> kept;
    if (!prt::surfaceTransfer(scene, ref, i, pts, &rv, &kept, &error)) return;
    for (size_t j = 0; j < pts.size(); ++j) {
      if (!kept[j]) continue;
      const uint32_t* t = &prim.triangles[3 * size_t(pts[j].first)];
      norm += double(rv[j * 9]) * rv[j * 9];
      bool byZero = false;
      for (int c = 0; c < 3; ++c) byZero = byZero || r[0].coefficients[(first + t[c]) * 9] == 0.0f;
      if (byZero) normNear += double(rv[j * 9]) * rv[j * 9], ++near;
      for (int k = 0; k < kFits; ++k) {
        double f = 0;
        for (int c = 0; c < 3; ++c) f += pts[j].second[size_t(c)] * r[k].coefficients[(r[k].instances[i].firstVertex + t[c]) * 9];
        err[k] += (f - rv[j * 9]) * (f - rv[j * 9]);
        if (byZero) errNear[k] += (f - rv[j * 9]) * (f - rv[j * 9]);
      }
    }
  }
  std::printf(
      "  fit (%d rays a vertex in all): point %.3f s, surface error %.4f; filled %.3f s, %.4f (%.2f x point's, %zu filled); "
      "least squares %.3f s, %.4f (%.2f x)\n",
      point.samples, seconds[0], std::sqrt(err[0] / norm), seconds[1], std::sqrt(err[1] / norm), std::sqrt(err[1] / err[0]),
      r[1].filledVertices, seconds[2], std::sqrt(err[2] / norm), std::sqrt(err[2] / err[0]));
  if (near > 0)
    std::printf(
        "    near contacts (%zu points on triangles with a zero-transfer vertex): point %.4f, filled %.4f (%.2f x), least squares "
        "%.4f (%.2f x)\n",
        near, std::sqrt(errNear[0] / normNear), std::sqrt(errNear[1] / normNear), std::sqrt(errNear[1] / errNear[0]),
        std::sqrt(errNear[2] / normNear), std::sqrt(errNear[2] / errNear[0]));
}

// Lightmap rows (--lightmap): point against least-squares texels (lightmap.h) at equal rays, at several sizes
// (32 to 256 texels a side; --quick: 16 and 32, a quarter of the rays): point 1024 rays a texel; least squares
// with 4 points a texel of 256 rays, and with 1 point a texel of 1024; the filled fit (the default: point with
// buried texels filled from their neighbours) at 1024; standard projection, all threads. Per
// size: texels per second (covered texels / the bake's seconds, the vertices' share included) and the surface
// error of t_0, the relative RMS of the lightmaps looked up bilinearly at 20,000 points an instance against the
// transfer traced there with 16384 rays, 16x (--quick: 4096, 4000 points); also near contacts, over the points
// whose lookup reads a texel point sampling left at zero.
void timeLightmaps(const std::string& name, bool quick) {
  prt::Scene scene;
  std::string error;
  if (!loadScene(name, &scene, &error, true)) {
    std::printf("  %s\n", error.c_str());
    return;
  }
  const int scale = quick ? 4 : 1;
  prt::BakeSettings ref;
  ref.projection = prt::Projection::Standard;
  ref.samples = 16384 / scale;
  struct Reference {
    std::vector<prt::SurfacePointOf> points;
    std::vector<float> values;
    std::vector<uint8_t> kept;
  };
  std::vector<Reference> refs(scene.instances.size());
  for (size_t i = 0; i < refs.size(); ++i) {
    refs[i].points = prt::surfacePoints(scene, i, quick ? 4000 : 20000, 12345);
    if (!prt::surfaceTransfer(scene, ref, i, refs[i].points, &refs[i].values, &refs[i].kept, &error)) return;
  }
  // The surface error of t_0 of a bake's lightmaps: over all points, and near contacts, the points whose bilinear
  // lookup reads a texel that point sampling (`near`, its lightmaps) left at zero: within one texel of them.
  struct Errors {
    double all = 0, near = 0;
    size_t nearPoints = 0;
  };
  const auto surfaceError = [&](const prt::BakeResult& r, const prt::BakeResult& near) {
    double err = 0, norm = 0, errNear = 0, normNear = 0;
    size_t nearPoints = 0;
    std::vector<double> v(size_t(r.coefficientCount));
    for (size_t i = 0; i < refs.size(); ++i) {
      const prt::Primitive& prim = scene.primitives[size_t(scene.instances[i].primitive)];
      const prt::Lightmap& zero = near.lightmaps[i];
      const size_t stride = size_t(zero.channels) * size_t(zero.coefficientCount);
      for (size_t j = 0; j < refs[i].points.size(); ++j) {
        if (!refs[i].kept[j]) continue;
        const auto uv = prt::uvAt(prim, 1, refs[i].points[j].first, refs[i].points[j].second);
        prt::sampleLightmap(r.lightmaps[i], uv[0], uv[1], v.data());
        const double t = refs[i].values[j * size_t(r.coefficientCount)];
        err += (v[0] - t) * (v[0] - t);
        norm += t * t;
        const prt::BilinearStencil st = prt::bilinearStencil(uv[0], uv[1], zero.width, zero.height);
        bool byZero = false;
        for (uint32_t q : st.texel)
          byZero = byZero || (zero.state[q] == uint8_t(prt::TexelState::Baked) && zero.coefficients[q * stride] == 0.0f);
        if (byZero) errNear += (v[0] - t) * (v[0] - t), normNear += t * t, ++nearPoints;
      }
    }
    return Errors{std::sqrt(err / norm), nearPoints ? std::sqrt(errNear / normNear) : 0.0, nearPoints};
  };
  std::printf("  %-7s %8s %12s %12s %10s %12s %10s %7s %12s %10s %7s %10s %7s\n", "size", "texels", "point s", "texels/s", "error",
              "ls(4) s", "error", "/point", "ls(1) s", "error", "/point", "filled", "/point");
  for (int size : quick ? std::vector<int>{16, 32} : std::vector<int>{32, 64, 128, 256}) {
    prt::BakeSettings point = ref;
    point.samples = 1024 / scale;
    point.lightmap.width = point.lightmap.height = size;
    point.lightmap.fit = prt::Fit::Point;
    prt::BakeSettings ls4 = point, ls1 = point, filled = point;
    ls4.samples = 256 / scale;
    ls4.lightmap.fit = ls1.lightmap.fit = prt::Fit::LeastSquares;
    ls1.surfaceSamples = 1;
    filled.lightmap.fit = prt::Fit::Filled;
    prt::BakeResult r[4];
    double seconds[4], e[4];
    Errors en[4];
    const prt::BakeSettings* settings[4] = {&point, &ls4, &ls1, &filled};
    for (int k = 0; k < 4; ++k) {
      const double t0 = now();
      if (!prt::bake(scene, *settings[k], &r[k], &error)) {
        std::printf("  lightmap: %s\n", error.c_str());
        return;
      }
      seconds[k] = now() - t0;
      en[k] = surfaceError(r[k], r[0]);
      e[k] = en[k].all;
    }
    size_t covered = 0;
    for (const prt::Lightmap& m : r[0].lightmaps) covered += m.coveredTexels;
    std::printf("  %-7s %8zu %12.3f %12.0f %10.4f %12.3f %10.4f %7.2f %12.3f %10.4f %7.2f %10.4f %7.2f\n",
                (std::to_string(size) + "^2").c_str(), covered, seconds[0], double(covered) / seconds[0], e[0], seconds[1], e[1],
                e[1] / e[0], seconds[2], e[2], e[2] / e[0], e[3], e[3] / e[0]);
    if (en[0].nearPoints)
      std::printf(
          "    near contacts (%zu points reading a zero texel of point sampling): point %.4f, ls(4) %.4f (%.2f x), ls(1) %.4f (%.2f x), "
          "filled %.4f (%.2f x)\n",
          en[0].nearPoints, en[0].near, en[1].near, en[1].near / en[0].near, en[2].near, en[2].near / en[0].near, en[3].near,
          en[3].near / en[0].near);
  }
}

// Probe rows (--probes): the vertex bake at the defaults (1024 rays a vertex, all threads) against a probe bake
// (probes.h) of a 16 x 16 x 16 grid over the scene's bounds at 4096 rays a probe, 3 x 3 bands, without bounces:
// seconds, probes/s and rays/s, and the probes' rays/s as a fraction of the vertex bake's (best of 3).
void timeProbes(const std::string& name, bool quick) {
  prt::Scene scene;
  if (!loadForBench(name, &scene)) return;
  prt::BakeSettings vs;
  prt::ProbeSettings ps;
  ps.samples = quick ? 1024 : 4096;
  prt::ProbeGrid grid;
  const prt::Bounds b = prt::worldBounds(scene);
  for (int a = 0; a < 3; ++a) {
    grid.lo[size_t(a)] = b.lo[a];
    grid.hi[size_t(a)] = b.hi[a];
    grid.n[size_t(a)] = quick ? 8 : 16;
  }
  const auto points = prt::gridPoints(grid);
  std::string error;
  double tv = 1e300, tp = 1e300;
  prt::BakeResult vr;
  prt::ProbeResult pr;
  for (int rep = 0; rep < 3; ++rep) {
    double t0 = now();
    if (!prt::bake(scene, vs, &vr, &error)) return (void)std::printf("  probes: %s\n", error.c_str());
    tv = std::min(tv, now() - t0);
    t0 = now();
    if (!prt::bakeProbes(scene, ps, points, &grid, &pr, &error)) return (void)std::printf("  probes: %s\n", error.c_str());
    tp = std::min(tp, now() - t0);
  }
  const double vrate = double(vr.rays) / tv, prate = double(pr.rays) / tp;
  std::printf(
      "  vertex bake: %zu vertices, %.3f s, %.2f Mrays/s; probes: %zu (%zu invalid), %.3f s, %.0f probes/s, %.2f Mrays/s (%.2f x "
      "the vertex bake's rays/s)\n",
      vr.vertices, tv, vrate * 1e-6, pr.probes, pr.invalidProbes, tp, double(pr.probes) / tp, prate * 1e-6, prate / vrate);
}

// The incremental re-bake (app/bake_cache.h) on the benchmark level (procedural.h, benchLevel: 121 instances): a clean
// bake, the same through an empty cache, the re-bake after moving one prop, and again with nothing changed; without
// --max-distance (the ray test decides) and with 2. In-process bake times (loading excluded), best of the runs; the
// cached re-bake's values are compared with a clean bake of the moved level (they must be identical).
void timeCache(bool quick) {
  char root[] = "/tmp/prtbake-bench-cache-XXXXXX";
  if (!::mkdtemp(root)) return (void)std::printf("  cache: cannot create a folder in /tmp\n");
  const std::string dir = root;
  prt::Scene level, moved;
  std::string error;
  bool ok = true;
  for (bool m : {false, true}) {
    const std::string path = dir + (m ? "/moved.glb" : "/level.glb");
    ok = ok && prt::writeGltfFile(prt::benchLevel(m), path, &error) && prt::loadGltf(path, prt::LoadOptions(), m ? &moved : &level, &error);
  }
  const int runs = quick ? 1 : 3;
  for (double reach : {0.0, 2.0}) {
    if (!ok) break;
    prt::BakeSettings s;
    s.samples = quick ? 64 : 1024;
    s.maxDistance = reach;
    const prt::BakeCache cache(dir + "/cache", 0);
    double clean = 1e30, empty = 1e30, rebake = 1e30, same = 1e30;
    prt::BakeResult r, reference;
    std::vector<std::string> notes;
    ok = prt::bake(moved, s, &reference, &error);
    for (int k = 0; ok && k < runs; ++k) {
      double t0 = now();
      ok = prt::bake(level, s, &r, &error);
      clean = std::min(clean, now() - t0);
      std::filesystem::remove_all(dir + "/cache");
      ok = ok && cache.problem().empty();
      t0 = now();
      ok = ok && prt::bakeWithCache(level, s, cache, &r, &error, &notes);
      empty = std::min(empty, now() - t0);
      t0 = now();
      ok = ok && prt::bakeWithCache(moved, s, cache, &r, &error, &notes);
      rebake = std::min(rebake, now() - t0);
    }
    const prt::CacheStats moveStats = r.cache;
    const bool identical = ok && r.coefficients == reference.coefficients;
    for (int k = 0; ok && k < runs; ++k) {
      const double t0 = now();
      ok = prt::bakeWithCache(moved, s, cache, &r, &error, &notes);
      same = std::min(same, now() - t0);
    }
    if (!ok) break;
    std::printf(
        "  level: %zu instances, %zu vertices, %d rays, %s: clean %.3f s; through an empty cache %.3f s; after moving one prop %.3f s "
        "(%zu traced, %zu kept, %zu of them checked against the edit: %.2f x the clean bake, %s); nothing changed %.3f s\n",
        level.instances.size(), reference.vertices, s.samples, reach > 0 ? "--max-distance 2" : "no --max-distance", clean, empty, rebake,
        moveStats.traced, moveStats.reused, moveStats.checked, rebake / clean,
        identical ? "identical to a clean bake" : "DIFFERENT from a clean bake", same);
  }
  if (!ok) std::printf("  cache: %s\n", error.c_str());
  std::filesystem::remove_all(dir);
}

int main(int argc, char** argv) {
  bool quick = false, doQuality = false, doCoherence = false, memoryOnly = false, bouncesOnly = false, fitOnly = false;
  bool lightmapOnly = false, scenesGiven = false, probesOnly = false, cacheOnly = false;
  int samplesGiven = 0;
  std::vector<std::string> scenes = {"sphere_on_plane", "box_room", "torus_knot", "instanced", "bunny", "large"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--noop") return 0;
    if (a == "--memory-child" && i + 3 < argc) return memoryChild(argv[i + 1], std::atoi(argv[i + 2]), std::atoi(argv[i + 3]));
    if (a == "--quick")
      quick = true;
    else if (a == "--samples" && i + 1 < argc)
      samplesGiven = std::atoi(argv[++i]);
    else if (a == "--quality")
      doQuality = true;
    else if (a == "--coherence")
      doCoherence = true;
    else if (a == "--memory")
      memoryOnly = true;
    else if (a == "--bounces")
      bouncesOnly = true;
    else if (a == "--fit")
      fitOnly = true;
    else if (a == "--probes")
      probesOnly = true;
    else if (a == "--lightmap")
      lightmapOnly = true;
    else if (a == "--cache")
      cacheOnly = true;
    else if (a == "--scenes" && i + 1 < argc) {
      scenes.clear();
      std::string list = argv[++i];
      for (size_t p = 0; p != std::string::npos;) {
        const size_t q = list.find(',', p);
        scenes.push_back(list.substr(p, q == std::string::npos ? q : q - p));
        p = q == std::string::npos ? q : q + 1;
      }
    } else {
      std::fprintf(
          stderr,
          "usage: prtbake-bench [--quick] [--quality] [--coherence] [--memory] [--bounces] [--fit] [--lightmap] [--probes] [--cache] "
          "[--scenes a,b,...]\n");
      return 2;
    }
  }
  std::printf("prtbake-bench: %u hardware threads\n", std::thread::hardware_concurrency());
  if (doCoherence) {
    for (const std::string& s : scenes)
      for (int samples : quick ? std::vector<int>{64} : std::vector<int>{64, 256, 1024}) coherenceBound(s, samples);
    return 0;
  }
  if (cacheOnly) {
    std::printf("incremental re-bakes\n");
    timeCache(quick);
    return 0;
  }
  if (lightmapOnly) {
    for (const std::string& s : scenesGiven ? scenes : std::vector<std::string>{"lightmap_courtyard"}) {
      std::printf("%s\n", s.c_str());
      timeLightmaps(s, quick);
    }
    return 0;
  }
  if (probesOnly) {
    for (const std::string& s : scenesGiven ? scenes : std::vector<std::string>{"cornell_box", "bunny"}) {
      std::printf("%s\n", s.c_str());
      timeProbes(s, quick);
    }
    return 0;
  }
  if (fitOnly) {
    for (const std::string& s : scenes) {
      std::printf("%s\n", s.c_str());
      timeFits(s, quick);
    }
    return 0;
  }
  if (bouncesOnly) {
    for (const std::string& s : scenes) {
      std::printf("%s\n", s.c_str());
      timeBounces(argv[0], s, quick, quick ? 1 : 3);
    }
    return 0;
  }
  if (memoryOnly) {
    for (const std::string& s : scenes) {
      std::printf("%s\n", s.c_str());
      measureMemory(argv[0], s, quick ? 256 : 1024, s == "large" ? 1 : 5);
    }
    return 0;
  }
  // Two passes over the scenes. First every scene's bakes writing new outputs; then every scene's re-bakes,
  // which replace outputs, and the memory figures, whose child processes remove theirs. Nothing is deleted
  // before the last new output is written, because deleted files slow the creation of new ones on some
  // file systems: ext4 without a journal (as on the EPYC VM) skips, when it allocates an inode, those freed
  // in the last 60 s (360 s while their inode table block is unwritten; fs/ext4/ialloc.c, recently_deleted),
  // and there the re-bakes' replaced outputs, interleaved with the new ones as before, made creating the
  // new OUT.bin 190 us instead of 47 (medians). For the same reason a run started within some minutes of
  // the end of another, which removes its outputs, can see slower writes.
  const std::vector<int> sampleCounts = samplesGiven > 0 ? std::vector<int>{samplesGiven}
                                        : quick          ? std::vector<int>{256}
                                                         : std::vector<int>{256, 1024};
  OutputArea area;
  if (!area.ok()) {
    std::fprintf(stderr, "prtbake-bench: cannot create a folder in /tmp for the outputs\n");
    return 1;
  }
  // Runs per figure: 5 (the large scene 1); --quick, a smoke test of the benchmark itself, 1.
  auto repeats = [&](const std::string& s) { return quick ? 1 : s == "large" ? 1 : 5; };
  for (const std::string& s : scenes) timeBakes(s, sampleCounts, repeats(s), area);
  for (const std::string& s : scenes) {
    timeRebakes(s, sampleCounts, repeats(s), area);
    measureMemory(argv[0], s, quick ? 256 : 1024, repeats(s));
  }
  area.removeAll();
  // The interreflection passes on the bunny and the bundled Cornell box (or the scenes asked for).
  for (const std::string& s : scenes)
    if (s == "bunny" || s == "box_room" || scenes.size() == 1) {
      std::printf("%s\n", s.c_str());
      timeBounces(argv[0], s, quick, quick ? 1 : 3);
    }
  if (std::find(scenes.begin(), scenes.end(), "cornell_box") == scenes.end() && scenes.size() > 1) {
    std::printf("cornell_box\n");
    timeBounces(argv[0], "cornell_box", quick, quick ? 1 : 3);
  }

  if (doQuality) quality();
  return 0;
}
