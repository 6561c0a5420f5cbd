// probes.h - transfer matrices at points in space (probe volumes), for what moves through a baked scene (D3DX's
// ComputeVolumeSamplesDirectSH and its bounce variant; Far Cry 3's radiance transfer probes).
//
// What is baked. At a point p, the radiance arriving from direction w under a distant light L is
//     L_in(p, w) = V(p, w) L(w) + (1 - V(p, w)) L_out(q, -w),
// q the first surface hit from p in direction w and L_out its exit radiance. A probe stores the linear map from
// the light's SH coefficients l (M^2 of them, the light's bands) to the SH coefficients of L_in at p (N^2, the
// incident radiance's bands): L_in_i = sum_j T_ij l_j, in the world frame, the project's SH (sh.h). Directly,
//     T_ij = integral_S2 V(p, w) Y_i(w) Y_j(w) dw
// (T = the identity on the shared bands far from all geometry; the Gram matrix of the SH over the upper
// hemisphere just above an infinite black floor). With bounces, the surfaces' exit radiance adds
// L_out(q) = (rho(q) / pi) sum_j l_j t_j(q), t(q) = t^0 + ... + t^(N-1) the vertex passes' sum (bounce.h) at
// the hit, mixed from its triangle's vertices, rho its albedo (albedo.h), on front faces only:
//     T_ij += integral_S2 (1 - V) Y_i(w) (rho(q) / pi) t_j(q) dw      (per channel: one, or RGB)
// so a probe sees up to N reflections, as a vertex of an N-bounce bake does.
//
// Estimate: `samples` directions uniform over the sphere (the scrambled Sobol set mapped by z = 1 - 2u,
// phi = 2 pi v), the same set for every probe turned by a rotation hashed from (seed, probe), weight 4 pi / S,
// traced from p (no offset: a probe is not on a surface). The sums run in the probe's own frame, over SH values
// tabulated once, and are rotated into the world at the end (probes.cpp). Without bounces all but the first 256
// directions (a well-spread prefix, traced as closest hits) are occlusion queries in Morton order, as the vertex
// bake traces; with bounces every ray is a closest hit. Deterministic for any thread count and any shard split
// (each probe depends only on its index, its point, the scene and the settings).
//
// Validity: a probe whose closest hits (the first 256 rays; with bounces all) meet back faces more than a
// quarter of the time is inside geometry (a wall, a closed box): its matrix describes nothing a moving object
// can be lit by. It is flagged invalid, and in a grid filled with the mean of its valid face neighbours (as
// Unity's adaptive probe volumes dilate, one layer); one without a valid neighbour, or of a point list, keeps
// its own traced matrix.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "prt/bake/albedo.h"
#include "prt/bake/bake.h"
#include "prt/scene/scene.h"

namespace prt {

struct ProbeSettings {
  int bands = 3;             // N: the incident radiance's SH bands, 1..kMaxBands
  int lightBands = 0;        // M: the distant light's bands, 1..kMaxBands (0: bands)
  int samples = 4096;        // rays per probe, over the sphere
  int bounces = 0;           // reflections a probe sees, 0..kMaxBounces
  int vertexSamples = 1024;  // with bounces: the vertex passes' rays per vertex (BakeSettings::samples)
  uint64_t seed = 0;
  int threads = 0;            // 0: all cores; never changes the result
  int shard = 0, shards = 1;  // bake only shard `shard` of `shards` of the probes (shardRange, bake.h)
  AlbedoSettings albedo;      // the surfaces' albedo with bounces
};
constexpr int kMaxProbeSamples = 1 << 20;

// The probes' positions: a grid of nx x ny x nz points spanning [lo, hi] (one point on an axis: its middle),
// x fastest, or a list.
struct ProbeGrid {
  std::array<double, 3> lo{}, hi{};
  std::array<int, 3> n{0, 0, 0};
};
std::vector<std::array<double, 3>> gridPoints(const ProbeGrid& grid);

struct ProbeResult {
  int bands = 0, lightBands = 0, channels = 1;
  size_t probes = 0;            // the shard's
  VertexRange shard;            // the baked range of all the probes
  std::vector<float> matrices;  // [probe][channel][i][j], i < bands^2, j < lightBands^2 (the shard's)
  std::vector<uint8_t> valid;   // per probe of the shard: 1 valid, 0 inside geometry
  std::vector<uint8_t> filled;  // per probe of the shard: 1 an invalid one given its neighbours' mean
  size_t invalidProbes = 0, filledProbes = 0;
  uint64_t rays = 0;  // the shard's probes x samples (the vertex passes' not counted)
  double seconds = 0.0;
  CacheStats cache;                // through a cache (app/bake_cache.h): what it reused
  std::vector<float> ownMatrices;  // with a ProbeReuse: every probe's own matrix, before invalid ones are filled
};

// An incremental probe bake (app/bake_cache.h): which probes to trace, and the others' own (traced, unfilled)
// matrices and validity, [probe] over all the points. channels: theirs (with bounces and nothing to trace, the
// vertex passes are not run).
struct ProbeReuse {
  std::vector<uint8_t> trace;
  std::vector<float> matrices;
  std::vector<uint8_t> valid;
  int channels = 1;
};

// Trilinear interpolation in a grid at point p: the eight probes around it (indices into gridPoints' order)
// and their weights (summing to 1; p clamped to the grid's points, an axis of one probe constant).
struct ProbeStencil {
  std::array<size_t, 8> probe{};
  std::array<double, 8> weight{};
};
ProbeStencil probeStencil(const ProbeGrid& grid, const std::array<double, 3>& p);

// The grid's matrices at point p by trilinear interpolation of the eight probes around it (p clamped to the grid;
// an axis of one probe is constant), as engines sample a probe volume: out gets channels x bands^2 x lightBands^2
// values. probes: every probe of the grid (no shard).
void sampleProbeGrid(const ProbeGrid& grid, const ProbeResult& probes, const std::array<double, 3>& p, float* out);

// An empty string if the settings are valid, else what is wrong, naming the option.
std::string probeSettingsProblem(const ProbeSettings& s);

// Bakes the probes at points (all of them; only the shard's with shards > 1; grid, when given, is the grid they
// came from, for filling invalid probes from their neighbours). False with *error for invalid settings or a
// scene the tracer cannot take.
// reuse (may be null; not with shards): the probes not to trace and what they hold (ProbeReuse above); the result
// is then bit for bit the full bake's if theirs were.
bool bakeProbes(const Scene& scene, const ProbeSettings& settings, const std::vector<std::array<double, 3>>& points, const ProbeGrid* grid,
                ProbeResult* result, std::string* error, const ProbeReuse* reuse = nullptr);

// The cache's ray test for probes (app/bake_cache.h; without bounces): per point, whether one of the rays of a
// candidate probe meets the edit (Tracer::witness, meetsChange: a probe's rays do not depend on answers).
std::vector<uint8_t> probesMeeting(const ProbeSettings& settings, const std::vector<std::array<double, 3>>& points,
                                   const std::vector<size_t>& candidates, const Tracer& witness);

}  // namespace prt
