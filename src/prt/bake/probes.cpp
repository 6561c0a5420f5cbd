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

constexpr size_t kValidityRays = 256;  // without bounces, the closest hits that judge a probe's validity

// Everything the probes share: the tracer, the direction set, the bounce source.
struct ProbeContext {
  const Scene& scene;
  const ProbeSettings& s;
  const Tracer& tracer;
  std::vector<double> directions;              // 3 per sample, uniform over the sphere
  size_t tableWidth = 0;                       // max(bands, lightBands)^2
  std::vector<double> table;                   // [sample][tableWidth]: Y(d_k)
  std::vector<double> full;                    // [i][tableWidth]: the sum over all samples of Y_i(d_k) Y_j(d_k)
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

// A probe's rays: the direction set turned by its rotation r, from p.
std::vector<Ray> probeRays(const std::vector<double>& directions, const double r[3][3], const std::array<double, 3>& p) {
  std::vector<Ray> rays(directions.size() / 3);
  for (size_t k = 0; k < rays.size(); ++k) {
    const double* d = &directions[3 * k];
    double w[3];
    for (int a = 0; a < 3; ++a) w[a] = r[a][0] * d[0] + r[a][1] * d[1] + r[a][2] * d[2];
    rays[k] = rayFrom(float(p[0]), float(p[1]), float(p[2]), float(w[0]), float(w[1]), float(w[2]), std::numeric_limits<float>::infinity(),
                      unsigned(k));
  }
  return rays;
}

// One probe's matrix into out ([channel][i][j]); returns whether it is valid (few back faces). The sums run in the
// probe's own frame over the fixed direction set, whose SH (c.table) and full-sphere sum of Y Y^T (c.full) are
// computed once: with w = R d, Y(w) = M(R) Y(d), so T = M(R) (T_d M(R)^T + B_d) with T_d = sum_visible y y^T
// (= full - sum_occluded, whichever set is smaller) and B_d = sum_front-hits y (rho / pi) t^T. Without bounces
// the rays are occlusion queries and validity is judged from the hits of the first kValidityRays of them.
bool traceProbe(const ProbeContext& c, size_t probe, const std::array<double, 3>& p, float* out) {
  const size_t n = c.directions.size() / 3, ni = size_t(shCount(c.s.bands)), nj = size_t(shCount(c.s.lightBands)), nt = c.tableWidth;
  double r[3][3];
  probeRotation(c.s.seed, probe, r);
  std::vector<Ray> rays = probeRays(c.directions, r, p);
  const size_t hitCount = c.source ? n : std::min(n, kValidityRays);
  std::vector<Tracer::Hit> hits(hitCount);
  c.tracer.intersect(rays.data(), hitCount, hits.data());
  std::vector<uint8_t> occluded(n, 0);
  for (size_t k = 0; k < hitCount; ++k) occluded[k] = hits[k].instance >= 0 ? 1 : 0;
  if (hitCount < n) {  // (their tfar is overwritten: the direct part needs no more of them)
    c.tracer.occluded(rays.data() + hitCount, n - hitCount);
    for (size_t k = hitCount; k < n; ++k) occluded[k] = Tracer::isOccluded(rays[k]) ? 1 : 0;
  }
  size_t back = 0, blocked = 0;
  for (size_t k = 0; k < hitCount; ++k) {
    const float d[3] = {rays[k].dirX, rays[k].dirY, rays[k].dirZ};
    if (hits[k].instance >= 0 && backFace(hits[k].ng, d, c.mirrored[size_t(hits[k].instance)] != 0)) ++back;
  }
  for (uint8_t o : occluded) blocked += o;
  // T_d, from the smaller of the two sets.
  const bool fromOccluded = 2 * blocked < n;
  std::vector<double> td(ni * nj, 0.0);
  if (fromOccluded)
    for (size_t i = 0; i < ni; ++i)
      for (size_t j = 0; j < nj; ++j) td[i * nj + j] = c.full[i * nt + j];
  for (size_t k = 0; k < n; ++k) {
    if (bool(occluded[k]) != fromOccluded) continue;
    const double* y = &c.table[k * nt];
    const double sign = fromOccluded ? -1.0 : 1.0;
    for (size_t i = 0; i < ni; ++i)
      for (size_t j = 0; j < nj; ++j) td[i * nj + j] += sign * y[i] * y[j];
  }
  std::vector<double> bd(size_t(c.channels) * ni * nj, 0.0), at(size_t(c.channels) * nj);
  for (size_t k = 0; c.source && k < n; ++k) {
    const float d[3] = {rays[k].dirX, rays[k].dirY, rays[k].dirZ};
    if (hits[k].instance < 0 || !bounceAt(c, hits[k], d, at.data())) continue;
    const double* y = &c.table[k * nt];
    for (size_t ch = 0; ch < size_t(c.channels); ++ch)
      for (size_t i = 0; i < ni; ++i)
        for (size_t j = 0; j < nj; ++j) bd[(ch * ni + i) * nj + j] += y[i] * at[ch * nj + j];
  }
  // T = M(R) (T_d M(R)^T + B_d), times the weight 4 pi / n.
  const double weight = 4.0 * kPi / double(n);
  std::vector<double> row(nj), rowOut(nj), col(ni), colOut(ni), x(ni * nj);
  for (size_t i = 0; i < ni; ++i) {
    std::copy_n(&td[i * nj], nj, row.data());
    shRotate(c.s.lightBands, r, row.data(), rowOut.data());
    std::copy_n(rowOut.data(), nj, &x[i * nj]);
  }
  for (size_t ch = 0; ch < size_t(c.channels); ++ch)
    for (size_t j = 0; j < nj; ++j) {
      for (size_t i = 0; i < ni; ++i) col[i] = x[i * nj + j] + bd[(ch * ni + i) * nj + j];
      shRotate(c.s.bands, r, col.data(), colOut.data());
      for (size_t i = 0; i < ni; ++i) out[(ch * ni + i) * nj + j] = float(colOut[i] * weight);
    }
  return back * 4 <= hitCount;
}

// Uniform sphere directions from the scrambled Sobol set: z = 1 - 2u, phi = 2 pi v. The first kValidityRays in
// Sobol order (a well-spread prefix, whose closest hits judge validity), the others sorted by the Morton code of
// their (u, v) (ties by index), so that each packet of consecutive rays holds nearby directions, as the vertex
// bake's trace order does (bake.h).
std::vector<double> sphereDirections(int count, uint64_t seed) {
  const std::vector<double> uv = scrambledSobol2D(uint32_t(count), seed);
  std::vector<uint32_t> order(static_cast<size_t>(count));
  for (size_t k = 0; k < order.size(); ++k) order[k] = uint32_t(k);
  const auto code = [&](uint32_t k) { return morton2(uint32_t(uv[2 * k] * 65535.0), uint32_t(uv[2 * k + 1] * 65535.0)); };
  if (order.size() > kValidityRays)
    std::sort(order.begin() + std::ptrdiff_t(kValidityRays), order.end(),
              [&](uint32_t a, uint32_t b) { return code(a) != code(b) ? code(a) < code(b) : a < b; });
  std::vector<double> d(3 * size_t(count));
  for (size_t k = 0; k < size_t(count); ++k) {
    const size_t q = order[k];
    const double z = 1.0 - 2.0 * uv[2 * q], phi = 2.0 * kPi * uv[2 * q + 1], s = std::sqrt(std::max(0.0, 1.0 - z * z));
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
  baker->keepGatherSource();
  baker->run(passes);
  if (passes->gatherSource.empty()) {
    *error = "the vertex passes kept no gather source";
    return false;
  }
  return true;
}

// In a grid, an invalid probe of the shard takes the mean of its valid face neighbours (their baked matrices, or
// traced here when outside the shard: each probe is a pure function of its index, so shards merge exactly).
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
        const float* values = m.data();
        if (nb >= r->shard.first && nb < r->shard.first + r->probes) {  // baked already
          if (!r->valid[nb - r->shard.first]) continue;
          values = &r->matrices[(nb - r->shard.first) * stride];
        } else if (!traceProbe(c, nb, points[nb], m.data())) {
          continue;
        }
        for (size_t i = 0; i < stride; ++i) sum[i] += values[i];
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

ProbeStencil probeStencil(const ProbeGrid& g, const std::array<double, 3>& p) {
  size_t i0[3], i1[3];
  double f[3];
  for (size_t a = 0; a < 3; ++a) {
    const int n = g.n[a];
    const double x = n > 1 && g.hi[a] > g.lo[a] ? (p[a] - g.lo[a]) / (g.hi[a] - g.lo[a]) * (n - 1) : 0.0;
    const double c = std::min(std::max(x, 0.0), double(n - 1));
    i0[a] = size_t(std::floor(c));
    i1[a] = std::min(i0[a] + 1, size_t(n - 1));
    f[a] = c - double(i0[a]);
  }
  ProbeStencil st;
  for (size_t corner = 0; corner < 8; ++corner) {
    double w = 1.0;
    size_t idx[3];
    for (size_t a = 0; a < 3; ++a) {
      const bool up = (corner >> a) & 1;
      idx[a] = up ? i1[a] : i0[a];
      w *= up ? f[a] : 1.0 - f[a];
    }
    st.probe[corner] = (idx[2] * size_t(g.n[1]) + idx[1]) * size_t(g.n[0]) + idx[0];
    st.weight[corner] = w;
  }
  return st;
}

void sampleProbeGrid(const ProbeGrid& g, const ProbeResult& r, const std::array<double, 3>& p, float* out) {
  const size_t stride = size_t(r.channels) * size_t(r.bands * r.bands) * size_t(r.lightBands * r.lightBands);
  const ProbeStencil st = probeStencil(g, p);
  std::vector<double> acc(stride, 0.0);
  for (size_t corner = 0; corner < 8; ++corner) {
    if (st.weight[corner] == 0.0) continue;
    const float* m = &r.matrices[st.probe[corner] * stride];
    for (size_t x = 0; x < stride; ++x) acc[x] += st.weight[corner] * m[x];
  }
  for (size_t x = 0; x < stride; ++x) out[x] = float(acc[x]);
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

namespace {

// The context's tables (the directions' SH and their full-sphere Y Y^T) and per-instance data.
void prepare(ProbeContext* cp) {
  ProbeContext& c = *cp;
  const ProbeSettings& s = c.s;
  const Scene& scene = c.scene;
  c.tableWidth = size_t(shCount(std::max(s.bands, s.lightBands)));
  c.table.resize(size_t(s.samples) * c.tableWidth);
  c.full.assign(c.tableWidth * c.tableWidth, 0.0);
  for (size_t k = 0; k < size_t(s.samples); ++k) {
    double* y = &c.table[k * c.tableWidth];
    shEvaluate(std::max(s.bands, s.lightBands), c.directions[3 * k], c.directions[3 * k + 1], c.directions[3 * k + 2], y);
    for (size_t i = 0; i < c.tableWidth; ++i)
      for (size_t j = 0; j < c.tableWidth; ++j) c.full[i * c.tableWidth + j] += y[i] * y[j];
  }
  for (size_t i = 0, first = 0; i < scene.instances.size(); ++i) {
    c.mirrored.push_back(frameTransforms(scene.instances[i].world).mirrored ? 1 : 0);
    c.firstVertex.push_back(first);
    first += scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
  }
}

}  // namespace

std::vector<uint8_t> probesMeeting(const ProbeSettings& s, const std::vector<std::array<double, 3>>& points,
                                   const std::vector<size_t>& candidates, const Tracer& witness) {
  const std::vector<double> directions = sphereDirections(s.samples, s.seed);
  std::vector<uint8_t> meets(points.size(), 0);
  auto work = [&] {
    tbb::parallel_for(size_t(0), candidates.size(), [&](size_t q) {
      const size_t g = candidates[q];
      double r[3][3];
      probeRotation(s.seed, g, r);
      const std::vector<Ray> rays = probeRays(directions, r, points[g]);  // (traceProbe's, whichever query traces them)
      meets[g] = witness.meetsChange(rays.data(), rays.size()) ? 1 : 0;
    });
  };
  if (s.threads > 0) {
    tbb::task_arena arena(s.threads);
    arena.execute(work);
  } else {
    work();
  }
  return meets;
}

bool bakeProbes(const Scene& scene, const ProbeSettings& given, const std::vector<std::array<double, 3>>& points, const ProbeGrid* grid,
                ProbeResult* result, std::string* error, const ProbeReuse* reuse) {
  const auto t0 = std::chrono::steady_clock::now();
  ProbeSettings s = given;
  if (s.lightBands == 0) s.lightBands = s.bands;
  *result = ProbeResult();
  if (const std::string bad = probeSettingsProblem(s); !bad.empty()) {
    *error = bad;
    return false;
  }
  if (reuse && (s.shards > 1 || reuse->trace.size() != points.size())) {
    *error = "a probe bake reusing probes bakes them all, not a shard";
    return false;
  }
  const bool traces = !reuse || std::count(reuse->trace.begin(), reuse->trace.end(), 1) > 0;
  BakeResult passes;
  if (s.bounces > 0 && traces && !vertexPasses(scene, s, &passes, error)) return false;
  std::unique_ptr<Tracer> tracer = Tracer::build(scene, s.threads, error);
  if (!tracer) return false;
  ProbeContext c{scene, s, *tracer, sphereDirections(s.samples, s.seed), 0, {}, {}, {}, {}, nullptr, 1};
  prepare(&c);
  if (s.bounces > 0) {
    c.source = traces ? &passes.gatherSource : nullptr;
    c.channels = traces ? passes.channels : reuse->channels;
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
      if (reuse && !reuse->trace[g]) {
        std::copy_n(&reuse->matrices[g * stride], stride, &result->matrices[k * stride]);
        result->valid[k] = reuse->valid[g];
        return;
      }
      result->valid[k] = traceProbe(c, g, points[g], &result->matrices[k * stride]) ? 1 : 0;
    });
    if (reuse) result->ownMatrices = result->matrices;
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
