// probes.cpp - see probes.h.
#include "prt/bake/probes.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

#include "prt/bake/settings.h"
#include "prt/bake/trace.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"

namespace prt {

namespace {

// Everything the probes share: the tracer, the direction set, the bounce source.
struct ProbeContext {
  const Scene& scene;
  const ProbeSettings& s;
  const Tracer& tracer;
  std::vector<double> directions;              // 3 per sample, uniform over the sphere
  std::vector<uint8_t> mirrored;               // per instance
  std::vector<size_t> firstVertex;             // per instance, in source
  const std::vector<float>* source = nullptr;  // bounces: the vertex passes' sum, world, [vertex][channel][coefficient]
  int channels = 1;
};

// A rotation hashed from (seed, probe): a uniform random unit quaternion (Shoemake), as a matrix.
void probeRotation(uint64_t seed, size_t probe, double r[3][3]) {
  const uint64_t h = hashCombine(seed, hashCombine(0x70726f6265ull, probe));
  const double u1 = hashToUnit(h), u2 = hashToUnit(mix64(h + 1)), u3 = hashToUnit(mix64(h + 2));
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(2 * kPi * u2), y = a * std::cos(2 * kPi * u2), z = b * std::sin(2 * kPi * u3),
               w = b * std::cos(2 * kPi * u3);
  r[0][0] = 1 - 2 * (y * y + z * z), r[0][1] = 2 * (x * y - z * w), r[0][2] = 2 * (x * z + y * w);
  r[1][0] = 2 * (x * y + z * w), r[1][1] = 1 - 2 * (x * x + z * z), r[1][2] = 2 * (y * z - x * w);
  r[2][0] = 2 * (x * z - y * w), r[2][1] = 2 * (y * z + x * w), r[2][2] = 1 - 2 * (x * x + y * y);
}

// The hit's incident radiance per unit light: (rho / pi) t(q), into at[channel][j] (lightBands^2 each); false for
// a miss handled by the caller, a back face or no source.
bool bounceAt(const ProbeContext& c, const Tracer::Hit& h, const float d[3], double* at) {
  if (!c.source || !frontFace(h.ng, d, c.mirrored[size_t(h.instance)] != 0)) return false;
  const Primitive& prim = c.scene.primitives[size_t(c.scene.instances[size_t(h.instance)].primitive)];
  float rho[3];
  albedoAt(c.scene, c.s.albedo, prim, surfacePoint(prim, h.triangle, h.u, h.v), rho);
  const uint32_t* tri = &prim.triangles[3 * size_t(h.triangle)];
  const double w[3] = {1.0 - double(h.u) - double(h.v), h.u, h.v};
  const int m = shCount(c.s.lightBands);  // the source's bands are the light's
  const size_t stride = size_t(c.channels) * size_t(m);
  for (int ch = 0; ch < c.channels; ++ch)
    for (int j = 0; j < m; ++j) {
      double t = 0.0;
      for (int k = 0; k < 3; ++k)
        t += w[k] * (*c.source)[(c.firstVertex[size_t(h.instance)] + tri[k]) * stride + size_t(ch) * size_t(m) + size_t(j)];
      at[size_t(ch) * size_t(m) + size_t(j)] = rho[c.channels == 3 ? ch : 0] / kPi * t;
    }
  return true;
}

// One probe's matrix into out ([channel][i][j]); returns whether it is valid (few back faces).
bool traceProbe(const ProbeContext& c, size_t probe, const std::array<double, 3>& p, float* out) {
  const size_t n = c.directions.size() / 3;
  const int ni = shCount(c.s.bands), nj = shCount(c.s.lightBands);
  double r[3][3];
  probeRotation(c.s.seed, probe, r);
  std::vector<Ray> rays(n);
  for (size_t k = 0; k < n; ++k) {
    const double* d = &c.directions[3 * k];
    double w[3];
    for (int a = 0; a < 3; ++a) w[a] = r[a][0] * d[0] + r[a][1] * d[1] + r[a][2] * d[2];
    rays[k] = rayFrom(float(p[0]), float(p[1]), float(p[2]), float(w[0]), float(w[1]), float(w[2]), std::numeric_limits<float>::infinity(),
                      unsigned(k));
  }
  std::vector<Tracer::Hit> hits(n);
  c.tracer.intersect(rays.data(), n, hits.data());
  std::vector<double> acc(size_t(c.channels) * size_t(ni) * size_t(nj), 0.0), at(size_t(c.channels) * size_t(nj));
  size_t back = 0;
  double y[kMaxCoefficients];
  for (size_t k = 0; k < n; ++k) {
    const float d[3] = {rays[k].dirX, rays[k].dirY, rays[k].dirZ};
    shEvaluate(std::max(c.s.bands, c.s.lightBands), double(d[0]), double(d[1]), double(d[2]), y);
    const Tracer::Hit& h = hits[k];
    if (h.instance < 0) {  // the sky: Y_i Y_j in every channel
      for (int ch = 0; ch < c.channels; ++ch)
        for (int i = 0; i < ni; ++i)
          for (int j = 0; j < nj; ++j) acc[(size_t(ch) * size_t(ni) + size_t(i)) * size_t(nj) + size_t(j)] += y[i] * y[j];
      continue;
    }
    if (backFace(h.ng, d, c.mirrored[size_t(h.instance)] != 0)) ++back;
    if (!bounceAt(c, h, d, at.data())) continue;
    for (int ch = 0; ch < c.channels; ++ch)
      for (int i = 0; i < ni; ++i)
        for (int j = 0; j < nj; ++j)
          acc[(size_t(ch) * size_t(ni) + size_t(i)) * size_t(nj) + size_t(j)] += y[i] * at[size_t(ch) * size_t(nj) + size_t(j)];
  }
  const double weight = 4.0 * kPi / double(n);
  for (size_t x = 0; x < acc.size(); ++x) out[x] = float(acc[x] * weight);
  return back * 4 <= n;
}

// Uniform sphere directions from the scrambled Sobol set: z = 1 - 2u, phi = 2 pi v.
std::vector<double> sphereDirections(int count, uint64_t seed) {
  const std::vector<double> uv = scrambledSobol2D(uint32_t(count), seed);
  std::vector<double> d(3 * size_t(count));
  for (size_t k = 0; k < size_t(count); ++k) {
    const double z = 1.0 - 2.0 * uv[2 * k], phi = 2.0 * kPi * uv[2 * k + 1], s = std::sqrt(std::max(0.0, 1.0 - z * z));
    d[3 * k] = s * std::cos(phi);
    d[3 * k + 1] = s * std::sin(phi);
    d[3 * k + 2] = z;
  }
  return d;
}

// The vertex passes' sum for the bounces (bounce.h), world frame, standard projection: t^0 + ... + t^(N-1).
bool vertexPasses(const Scene& scene, const ProbeSettings& s, BakeResult* passes, std::string* error) {
  BakeSettings b;
  b.bands = s.lightBands;
  b.samples = s.vertexSamples;
  b.projection = Projection::Standard;
  b.frame = Frame::World;
  b.seed = s.seed;
  b.threads = s.threads;
  b.bounces = s.bounces;
  b.albedo = s.albedo;
  std::unique_ptr<Baker> baker = Baker::create(scene, b, error);
  if (!baker) return false;
  baker->run(passes);
  if (passes->gatherSource.empty()) {
    *error = "the vertex passes kept no gather source";
    return false;
  }
  return true;
}

// In a grid, an invalid probe of the shard takes the mean of its valid face neighbours (traced here when outside the
// shard: each probe is a pure function of its index).
void fillInvalid(const ProbeContext& c, const std::vector<std::array<double, 3>>& points, const ProbeGrid& grid, ProbeResult* r) {
  const size_t stride = size_t(c.channels) * size_t(shCount(c.s.bands)) * size_t(shCount(c.s.lightBands));
  const size_t nx = size_t(grid.n[0]), ny = size_t(grid.n[1]), nz = size_t(grid.n[2]);
  std::vector<size_t> invalid;
  for (size_t k = 0; k < r->probes; ++k)
    if (!r->valid[k]) invalid.push_back(k);
  std::vector<float> filledValues(invalid.size() * stride, 0.0f);
  std::vector<uint8_t> ok(invalid.size(), 0);
  tbb::parallel_for(size_t(0), invalid.size(), [&](size_t q) {
    const size_t g = r->shard.first + invalid[q];
    const size_t x = g % nx, y = (g / nx) % ny, z = g / (nx * ny);
    std::vector<double> sum(stride, 0.0);
    std::vector<float> m(stride);
    int count = 0;
    const long step[3] = {1, long(nx), long(nx * ny)};
    const size_t at[3] = {x, y, z}, size[3] = {nx, ny, nz};
    for (int a = 0; a < 3; ++a)
      for (int dir : {-1, 1}) {
        if ((dir < 0 && at[a] == 0) || (dir > 0 && at[a] + 1 >= size[a])) continue;
        const size_t nb = size_t(long(g) + dir * step[a]);
        if (!traceProbe(c, nb, points[nb], m.data())) continue;
        for (size_t i = 0; i < stride; ++i) sum[i] += m[i];
        ++count;
      }
    if (count == 0) return;
    for (size_t i = 0; i < stride; ++i) filledValues[q * stride + i] = float(sum[i] / count);
    ok[q] = 1;
  });
  for (size_t q = 0; q < invalid.size(); ++q) {
    if (!ok[q]) continue;
    std::copy_n(&filledValues[q * stride], stride, &r->matrices[invalid[q] * stride]);
    r->filled[invalid[q]] = 1;
    ++r->filledProbes;
  }
}

}  // namespace

std::vector<std::array<double, 3>> gridPoints(const ProbeGrid& g) {
  std::vector<std::array<double, 3>> out;
  if (g.n[0] < 1 || g.n[1] < 1 || g.n[2] < 1) return out;
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y)
      for (int x = 0; x < g.n[0]; ++x) {
        const int at[3] = {x, y, z};
        std::array<double, 3> p;
        for (int a = 0; a < 3; ++a)
          p[size_t(a)] = g.n[a] == 1 ? 0.5 * (g.lo[size_t(a)] + g.hi[size_t(a)])
                                     : g.lo[size_t(a)] + (g.hi[size_t(a)] - g.lo[size_t(a)]) * at[a] / double(g.n[a] - 1);
        out.push_back(p);
      }
  return out;
}

std::string probeSettingsProblem(const ProbeSettings& s) {
  const int m = s.lightBands == 0 ? s.bands : s.lightBands;
  if (s.bands < 1 || s.bands > kMaxBands) return "--bands must be between 1 and " + std::to_string(kMaxBands);
  if (m < 1 || m > kMaxBands) return "--light-bands must be between 1 and " + std::to_string(kMaxBands);
  if (s.samples < 1 || s.samples > kMaxProbeSamples) return "--samples must be between 1 and " + std::to_string(kMaxProbeSamples);
  if (s.bounces < 0 || s.bounces > kMaxBounces) return "--bounces must be between 0 and " + std::to_string(kMaxBounces);
  if (s.vertexSamples < 1 || s.vertexSamples > kMaxSamples) return "--vertex-samples must be between 1 and " + std::to_string(kMaxSamples);
  if (s.threads < 0) return "--threads must be >= 0";
  if (s.shards < 1 || s.shard < 0 || s.shard >= s.shards) return "--shard must be I/N with 0 <= I < N";
  return {};
}

bool bakeProbes(const Scene& scene, const ProbeSettings& given, const std::vector<std::array<double, 3>>& points, const ProbeGrid* grid,
                ProbeResult* result, std::string* error) {
  const auto t0 = std::chrono::steady_clock::now();
  ProbeSettings s = given;
  if (s.lightBands == 0) s.lightBands = s.bands;
  *result = ProbeResult();
  if (const std::string bad = probeSettingsProblem(s); !bad.empty()) {
    *error = bad;
    return false;
  }
  BakeResult passes;
  if (s.bounces > 0 && !vertexPasses(scene, s, &passes, error)) return false;
  std::unique_ptr<Tracer> tracer = Tracer::build(scene, s.threads, error);
  if (!tracer) return false;
  ProbeContext c{scene, s, *tracer, sphereDirections(s.samples, s.seed), {}, {}, nullptr, 1};
  for (size_t i = 0, first = 0; i < scene.instances.size(); ++i) {
    c.mirrored.push_back(frameTransforms(scene.instances[i].world).mirrored ? 1 : 0);
    c.firstVertex.push_back(first);
    first += scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
  }
  if (s.bounces > 0) {
    c.source = &passes.gatherSource;
    c.channels = passes.channels;
  }
  result->bands = s.bands;
  result->lightBands = s.lightBands;
  result->channels = c.channels;
  result->shard = shardRange(points.size(), s.shard, s.shards);
  result->probes = result->shard.count;
  const size_t stride = size_t(c.channels) * size_t(shCount(s.bands)) * size_t(shCount(s.lightBands));
  result->matrices.assign(result->probes * stride, 0.0f);
  result->valid.assign(result->probes, 0);
  result->filled.assign(result->probes, 0);
  auto work = [&] {
    tbb::parallel_for(size_t(0), result->probes, [&](size_t k) {
      const size_t g = result->shard.first + k;
      result->valid[k] = traceProbe(c, g, points[g], &result->matrices[k * stride]) ? 1 : 0;
    });
    if (grid) fillInvalid(c, points, *grid, result);
  };
  if (s.threads > 0) {
    tbb::task_arena arena(s.threads);
    arena.execute(work);
  } else {
    work();
  }
  for (uint8_t v : result->valid) result->invalidProbes += v ? 0 : 1;
  result->rays = uint64_t(result->probes) * uint64_t(s.samples);
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace prt
