// bake.h - per-vertex shadowed diffuse transfer, projected into spherical harmonics: what bake() computes
// and returns. How: bake.cpp (the method, steps 1-3, next to the code: the sample set and its table, the
// rays, the projection; ray origins), bounce.h (the interreflection passes), buried.h (the filled fit).
//
// What is baked. At each vertex p with unit normal n, the transfer function is
//     T(w) = V(w) max(0, n . w),
// V(w) = 1 when a ray from p in direction w escapes the scene, else 0. No albedo and no 1/pi: a vertex that
// sees the whole sky has t_0 = sqrt(pi)/2. T is projected with the standard or the optimal hemispherical
// projection (hemisphere.h), in the SH convention of sh.h, as a Monte Carlo estimate over `samples`
// cosine-weighted directions about the vertex's normal (HemisphereSamples below; BakeSettings::sampler),
// turned about the normal by an angle hashed from (seed, instance, vertex) (with coherent: one a group).
//
// Frames. `world`: glTF world coordinates. `mesh`: the coordinates of the primitive's POSITION and NORMAL
// attributes; when the node's world matrix W has scale or shear, its rotation part Q (W = Q S, polar
// decomposition) maps mesh directions to world directions, and a mirroring W (det < 0) gives an improper Q,
// handled by the parity of the SH. A rigidly moved instance traces exactly the moved rays of the unmoved
// one (bake.cpp, step 2).
//
// Interreflection (bounces > 0): the stored transfer is t = t^0 + t^1 + ... + t^N, t^0 the shadowed
// transfer above and t^k the light that reaches the vertex after exactly k diffuse reflections off the hit
// surfaces (their albedo, albedo.h; the receiver's own albedo is not in t). One channel when every albedo
// is grey, else three (RGB); the standard projection only. The derivation and its estimate: bounce.h.
//
// Settings that change how the rays are traced, not what is estimated (BakeSettings): originOffset, the
// rays' origins lie off the surface by originOffset x the instance's bounding-box diagonal (bake.cpp, ray
// origins); sortRays, a vertex's rays are traced in HemisphereSamples::traceOrder instead of sample index
// order (bake.cpp, step 2); coherent, neighbouring vertices are baked in groups of kCoherentGroup that share
// one angle, their rays traced as coherent streams (bake.cpp, step 2): each vertex's estimate is as good as
// with its own angle, neighbours' errors are correlated instead; off by default (slower where measured:
// tools/bench.md).
//
// Contacts. Where a surface rests against another face to face (a box's bottom on a floor, the floor under
// it), the origin offset along the normal would cross into the other surface: the box's bottom would see
// the sky through the floor. A vertex whose origin lies behind a surface it touches (the segment from the
// origin back to its own surface's plane, and a quarter of the offset past it, meets the back of a triangle
// other than its own: Tracer::behindSurface) is in contact: covered, it gets zero transfer in every pass,
// traces no rays, and is not counted as unbakeable. Points of the least-squares fit and lightmap texels in
// contact count as buried (point_tracer.h). With the filled fit (the default) buried vertices then take the
// transfer where their edges come out into the open (buried.h).
//
// Determinism: the output is a pure function of the scene, the settings and the seed, bit-identical for any
// thread count, any run, sortRays on or off, and any shard split (shardRange below).
//
// Vertices that cannot be baked (on no triangle of their primitive, whose triangles are the non-degenerate
// ones, with a zero or non-finite normal, or of an instance whose transform is singular) get all-zero
// coefficients and are counted in BakeResult::unbakeableVertices.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <functional>
#include <string>
#include <vector>

#include "prt/bake/albedo.h"
#include "prt/bake/settings.h"
#include "prt/scene/scene.h"

namespace prt {

class Tracer;  // trace.h

// Progress counters, updated by the bake's worker threads and read by any other thread.
struct BakeProgress {
  std::atomic<uint64_t> raysDone{0};
  std::atomic<uint64_t> raysTotal{0};  // over all passes
  std::atomic<int> pass{0};            // 0: the direct pass, k: bounce k
  std::atomic<int> passes{1};          // 1 + bounces
  // Through a cache (app/bake_cache.h), set before the rays: the instances reused and those being traced.
  std::atomic<bool> cached{false};
  std::atomic<size_t> cacheReused{0}, cacheTraced{0};
};

// Sharding: the scene's vertices (in instance order) are cut into `shards` contiguous ranges of equal size
// (within one vertex): shard i is [floor(i V / n), floor((i + 1) V / n)). Every vertex traces the same number
// of rays, so equal vertex counts are equal ray counts. A vertex's coefficients depend only on the scene,
// the settings and its (instance, vertex) index, never on the shard, so concatenating the shards' buffers
// in order gives exactly the single-machine buffer.
struct VertexRange {
  size_t first = 0, count = 0;
};
VertexRange shardRange(size_t vertices, int shard, int shards);  // (bake.cpp)

struct InstanceRange {
  int node = -1, mesh = -1, primitive = -1;
  size_t firstVertex = 0, vertexCount = 0;
};

// One instance's lightmap (lightmap.h): texel (x, y) covers u in [x, x + 1) / width, v in [y, y + 1) /
// height, row 0 at v = 0 (the top row of the image, as glTF maps texture coordinates).
enum class TexelState : uint8_t { Empty = 0, Baked = 1, Filled = 2 };  // Filled: a gutter (or buried) texel
struct Lightmap {
  size_t instance = 0;  // index into the bake's instances
  int width = 0, height = 0, channels = 1, coefficientCount = 0, uvSet = 1;
  std::vector<float> coefficients;  // [y][x][channel][coefficient], stored as the vertices' (optimal: c)
  std::vector<float> normals;       // [y][x][3]: the unit normal in the bake's frame each texel's hemisphere is about
  std::vector<uint8_t> state;       // [y][x]: TexelState
  size_t coveredTexels = 0;         // touched by a triangle (conservatively)
  size_t buriedTexels = 0;          // covered, but their points lie inside other geometry: filled from neighbours
  uint64_t rays = 0;                // traced for its texels (in BakeResult::texelRays; 0 in one read from files)
};

constexpr uint8_t kVertexUnbakeable = 1, kVertexFilled = 2;  // BakeResult::vertexFlags

// How much of a bake came from an incremental re-bake's cache (app/bake_cache.h).
struct CacheStats {
  bool used = false;
  size_t reused = 0, traced = 0;  // instances
  size_t checked = 0;             // of the reused: entries of an earlier scene kept by the reach rule or the ray test
                                  // (the run's own figure, not in the manifest)
  double secondsSaved = 0.0;      // the reused entries' recorded times
};

struct BakeResult {
  int bands = 0;
  int coefficientCount = 0;         // bands^2
  int channels = 1;                 // 1, or 3 (RGB) for bounces off coloured surfaces
  std::vector<float> coefficients;  // [vertex][channel][coefficient], vertices in instance order (shard only)
  std::vector<InstanceRange> instances;
  size_t vertices = 0;   // baked vertices (the shard's)
  VertexRange shard;     // the baked range of the scene's vertices (all of them unless sharded)
  uint64_t rays = 0;     // the shard's vertices x samples x (1 + bounces)
  double seconds = 0.0;  // wall time of tracing and projection
  size_t unbakeableVertices = 0;
  size_t filledVertices = 0;  // buried vertices given the transfer next to them (the filled fit, buried.h)
  // The same two per instance (of a fresh bake; empty in one read from files), and setters of both forms.
  std::vector<size_t> instanceUnbakeable, instanceFilled;
  void setUnbakeable(const std::vector<size_t>& perInstance);
  void setFilled(const std::vector<size_t>& perInstance);
  size_t traceMemoryBytes = 0;      // Embree's own allocations (geometry and BVH)
  double gramCondition = 0.0;       // condition number of A_z at this band count
  std::vector<Lightmap> lightmaps;  // with LightmapSettings: one per baked instance, in instance order
  uint64_t texelRays = 0;           // the lightmaps' rays (also in rays)
  CacheStats cache;                 // through a cache (bake_cache.h): what it reused
  // The filled fit's burial of the shard's vertices (without bounces; else empty): 0 open, 1 buried (filled from its
  // edges), 2 unbakeable (buried.h). A re-bake's ray test replays it (BakeTracing).
  std::vector<uint8_t> burial;
  // Per vertex of the shard (fresh bakes without bounces; else empty): kVertexUnbakeable, kVertexFilled, the
  // vertices the two counts above count (an incremental shard counts them from its instances' entries).
  std::vector<uint8_t> vertexFlags;
  // Baker::run with bounces and lightmaps, the least-squares fit or Baker::keepGatherSource: t^0 + ... + t^(N-1) of
  // every vertex of the scene, world frame, [vertex][channel][coefficient] (point_tracer.h, BounceSource: the final
  // gather of lightmap texels, fit points and probes); bake() releases it once the lightmaps are baked.
  std::vector<float> gatherSource;
  std::vector<std::string> warnings;  // the bake's findings on the scene (lightmap UVs: lightmapSceneProblem)
};

// The fixed direction set and its SH table (bake.cpp, step 1), exposed for tests and tools.
struct HemisphereSamples {
  int bands = 0, count = 0;
  std::vector<float> directions;  // 3 per sample, unit, z > 0
  std::vector<double> table;      // [sample][coefficient] = (pi / count) Y_i(d_k)
  // The sample indices sorted by the Morton code of their points in the unit square (ties by index): the
  // order in which a vertex's rays are traced when BakeSettings::sortRays is set, and the order of the
  // projection's sum tree (bake.cpp, step 1). Nearby points of the square map to nearby directions (the
  // concentric map is continuous and low-distortion).
  std::vector<uint32_t> traceOrder;
  HemisphereSamples(int bands, int count, uint64_t seed, Sampler sampler = Sampler::Sobol);
};

// An optional observer of each baked vertex's traced visibility (projection_error.h uses it): called from
// the worker threads, for every bakeable vertex, with its global vertex index, the rotation from its
// tangent frame to the output frame (row-major 3x3, the columns are t, b, n), and occluded[k] (0 or 1) for
// sample k of HemisphereSamples(bands, samples, seed, sampler).
using VisibilityObserver = std::function<void(size_t vertex, const double frame[3][3], const uint8_t* occluded)>;

// Bakes every vertex of every instance (only the shard's with shards > 1; with settings.lightmap also one
// lightmap an instance, lightmap.h) into *result, as described at the top; result->warnings gets the bake's
// findings on the scene. Returns false with *error set, and nothing to use in *result, if the settings are
// invalid (settingsProblem), the scene cannot serve them (lightmapSceneProblem) or the tracer cannot be
// built (Tracer::build: among others world coordinates beyond kMaxTraceCoordinate). progress and observer
// may be null; progress is updated from the worker threads. With an observer the vertex values of a
// least-squares fit are the point values instead (the observer sees the rays of each vertex's own point).
//
// instances (may be null: all): per instance of the scene, whether to bake it. The others' vertex values stay zero,
// their lightmaps empty and their counts zero; each baked instance's values, lightmap and counts are bit for bit
// those of the whole bake (an incremental re-bake fills in the others: app/bake_cache.h). With bounces every
// instance must be baked (the passes gather from all of them).
//
// tracing (may be null): how the bake traces, for the incremental cache's ray test (app/bake_cache.h). tracer: traces
// every query instead of a tracer built from the scene. probes (null: tracer): answers the filled fit's probes along
// the edges of buried vertices (buried.h). burial: per vertex of the scene (instance order), the filled fit's
// burial of the selected instances' vertices (BakeResult::burial of an earlier bake), used instead of finding it.
// With a witness (Tracer::witness) answering as if nothing were there as tracer, the truth (a tracer of the whole
// scene) answering as probes and an earlier bake's burial, a bake issues every query its real bake issues (and
// more: rays of points in contact, texels the real bake finds buried), provided none meets the change.
struct BakeTracing {
  const Tracer* tracer = nullptr;
  const Tracer* probes = nullptr;
  const std::vector<uint8_t>* burial = nullptr;
};
bool bake(const Scene& scene, const BakeSettings& settings, BakeResult* result, std::string* error, BakeProgress* progress = nullptr,
          const VisibilityObserver* observer = nullptr, const std::vector<uint8_t>* instances = nullptr,
          const BakeTracing* tracing = nullptr);

// The same bake in two steps, so that preparation (acceleration structure, sample tables, Gram inverse,
// vertex groups) and the run can be timed apart, and so that a benchmark can trace exactly the bake's rays
// without the projection. The scene must outlive the Baker.
class Baker {
 public:
  // instances, tracing: as bake()'s (may be null: all, the default tracing).
  static std::unique_ptr<Baker> create(const Scene& scene, const BakeSettings& settings, std::string* error,
                                       const std::vector<uint8_t>* instances = nullptr, const BakeTracing* tracing = nullptr);
  ~Baker();
  // The bake proper: trace, project, rotate, store. observer may be null.
  void run(BakeResult* result, BakeProgress* progress = nullptr, const VisibilityObserver* observer = nullptr) const;
  // With bounces, run() then leaves BakeResult::gatherSource to the caller whatever the settings (probes.h gathers it).
  void keepGatherSource();
  // Only generate and trace the rays run() would trace (same origins, directions, order and streams);
  // returns the number of occluded rays. plainOrder: each vertex's rays in sample index order instead of
  // the bake's own order (BakeSettings::sortRays), the plain strategy. For benchmarks.
  uint64_t traceOnly(bool plainOrder = false) const;

  struct State;

 private:
  Baker() = default;
  std::unique_ptr<State> state_;
};

// The bake's own findings (unbakeable vertices, BakeResult::warnings), appended to the loader's warnings.
void appendBakeWarnings(const BakeResult& result, std::vector<std::string>* warnings);

}  // namespace prt
