// vertex_fit.cpp - see vertex_fit.h.
#include "prt/bake/vertex_fit.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "prt/bake/engine_transfer.h"
#include "prt/bake/point_tracer.h"
#include "prt/bake/sparse_solve.h"
#include "prt/bake/trace.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"

namespace prt {

namespace {

// A traced surface point: its triangle's (welded) vertices and barycentrics, and its coefficients.
struct FitSample {
  uint32_t v[3];
  double w[3];
  bool kept = false;
  double area = 0.0;  // the instance's area / its point count: the Monte Carlo weight
};

// One instance's fit (vertex_fit.h) into out (its vertices' coefficients, [vertex][coefficient]).
void fitInstance(const Scene& scene, const BakeSettings& s, const Tracer& tracer, const HemisphereSamples& hs, size_t instanceIndex,
                 const std::vector<uint8_t>& mirrored, const BounceSource* bounce, float* out, std::vector<uint8_t>* bakeable,
                 BakeProgress* progress) {
  const Instance& inst = scene.instances[instanceIndex];
  const Primitive& prim = scene.primitives[size_t(inst.primitive)];
  const size_t nv = prim.positions.size(), nt = prim.triangles.size() / 3, n = size_t(hs.count);
  const int nc = shCount(s.bands) * (bounce ? bounce->channels : 1);  // values a point: per channel with bounces
  if (!frameTransforms(inst.world).invertible || nt == 0 || prim.normals.size() != nv) return;
  // Welded vertices: one id per distinct (position, normal direction within 8 degrees): vertices split for a UV
  // seam or by a smoothing group's rounding share a value; a hard crease keeps one per side (each side has its
  // own hemisphere, the shading differs there anyway).
  std::map<std::array<float, 3>, std::vector<uint32_t>> atPosition;  // position -> vertices with an id
  std::vector<uint32_t> weld(nv);
  size_t nu = 0;
  for (size_t v = 0; v < nv; ++v) {
    std::vector<uint32_t>& same = atPosition[std::array<float, 3>{prim.positions[v][0], prim.positions[v][1], prim.positions[v][2]}];
    weld[v] = uint32_t(nu);
    for (uint32_t u : same)
      if (weldedNormals(prim.normals[v], prim.normals[u])) {
        weld[v] = weld[u];
        break;
      }
    if (weld[v] == nu) ++nu;
    same.push_back(uint32_t(v));
  }
  PointTracer pt(scene, s, tracer, hs, instanceIndex, mirrored);
  pt.bounce = bounce;
  const size_t np = size_t(s.surfaceSamples) * nv;
  const auto points = surfacePoints(scene, instanceIndex, np, s.seed);
  const double area = instanceArea(scene, instanceIndex);
  std::vector<uint8_t> kept(np, 0);
  std::vector<float> values(np * size_t(nc), 0.0f);
  tbb::parallel_for(size_t(0), np, [&](size_t j) {
    kept[j] = pt.trace(points[j].first, points[j].second, j, &values[j * size_t(nc)]) ? 1 : 0;
    if (progress) progress->raysDone += n;
  });
  // Normal equations over the welded vertices: (M + lambda R + eps I) x = r, M and r Monte Carlo sums.
  const double weight = area / double(np);
  std::vector<SparseEntry> m;
  std::vector<double> r(nu * size_t(nc), 0.0);
  std::vector<double> diagM(nu, 0.0);
  for (size_t j = 0; j < np; ++j) {
    if (!kept[j]) continue;
    const uint32_t* tri = &prim.triangles[3 * size_t(points[j].first)];
    const std::array<double, 3>& w = points[j].second;
    for (int a = 0; a < 3; ++a) {
      const uint32_t va = weld[tri[a]];
      for (int b = 0; b < 3; ++b) m.push_back({va, weld[tri[b]], weight * w[size_t(a)] * w[size_t(b)]});
      diagM[va] += weight * w[size_t(a)] * w[size_t(a)];
      for (int i = 0; i < nc; ++i) r[va * size_t(nc) + size_t(i)] += weight * w[size_t(a)] * values[j * size_t(nc) + size_t(i)];
    }
  }
  double meanDiag = 0.0;
  for (double d : diagM) meanDiag += d / double(nu);
  const double lambda = s.smoothness * meanDiag, eps = 1e-9 * meanDiag + 1e-300;
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = weld[prim.triangles[3 * t + size_t(k)]], b = weld[prim.triangles[3 * t + size_t((k + 1) % 3)]];
      if (a != b) edges[{std::min(a, b), std::max(a, b)}] = 1;
    }
  for (const auto& e : edges) {
    m.push_back({e.first.first, e.first.first, lambda});
    m.push_back({e.first.second, e.first.second, lambda});
    m.push_back({e.first.first, e.first.second, -lambda});
    m.push_back({e.first.second, e.first.first, -lambda});
  }
  for (size_t i = 0; i < nu; ++i) m.push_back({uint32_t(i), uint32_t(i), eps});
  std::vector<double> x;
  if (!solveSparseSpd(nu, m, nc, r, &x)) return;
  std::vector<uint8_t> onTriangle(nv, 0);
  for (uint32_t v : prim.triangles) onTriangle[v] = 1;
  for (size_t v = 0; v < nv; ++v) {
    if (!onTriangle[v]) continue;
    (*bakeable)[v] = 1;
    for (int i = 0; i < nc; ++i) out[v * size_t(nc) + size_t(i)] = float(x[weld[v] * size_t(nc) + size_t(i)]);
  }
}

}  // namespace

namespace {
// The world-space areas of an instance's triangles, summed up to each triangle (the last is its area).
std::vector<double> cumulativeAreas(const Scene& scene, size_t instance) {
  const Instance& inst = scene.instances[instance];
  const Primitive& prim = scene.primitives[size_t(inst.primitive)];
  std::vector<double> cumulative;
  double total = 0.0;
  for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3) {
    const Vec3d a = inst.world.transformPoint(Vec3d(prim.positions[prim.triangles[t]]));
    const Vec3d b = inst.world.transformPoint(Vec3d(prim.positions[prim.triangles[t + 1]]));
    const Vec3d c = inst.world.transformPoint(Vec3d(prim.positions[prim.triangles[t + 2]]));
    total += 0.5 * glm::length(glm::cross(b - a, c - a));
    cumulative.push_back(total);
  }
  return cumulative;
}
}  // namespace

bool weldedNormals(const Vec3f& na, const Vec3f& nb) {
  const Vec3d a(na), b(nb);
  const double la = glm::length(a), lb = glm::length(b);
  return la > 0 && lb > 0 && glm::dot(a, b) > std::cos(8.0 * kPi / 180.0) * la * lb;
}

double instanceArea(const Scene& scene, size_t instance) {
  const std::vector<double> cumulative = cumulativeAreas(scene, instance);
  return cumulative.empty() ? 0.0 : cumulative.back();
}

std::vector<SurfacePointOf> surfacePoints(const Scene& scene, size_t instance, size_t count, uint64_t seed) {
  const std::vector<double> cumulative = cumulativeAreas(scene, instance);
  std::vector<SurfacePointOf> out;
  if (cumulative.empty()) return out;
  const double total = cumulative.back();
  for (size_t j = 0; j < count; ++j) {
    const uint64_t h = hashCombine(hashCombine(seed ^ 0x7f17f17full, instance), j);
    const double u = (double(j) + hashToUnit(h)) / double(count) * total;
    const size_t t =
        std::min(size_t(std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin()), cumulative.size() - 1);
    // Uniform on the triangle: (1 - sqrt(a), sqrt(a) (1 - b), sqrt(a) b).
    const double a = std::sqrt(hashToUnit(hashCombine(h, 1))), b = hashToUnit(hashCombine(h, 2));
    out.push_back({uint32_t(t), {1.0 - a, a * (1.0 - b), a * b}});
  }
  return out;
}

bool surfaceTransfer(const Scene& scene, const BakeSettings& settings, size_t instance, const std::vector<SurfacePointOf>& points,
                     std::vector<float>* out, std::vector<uint8_t>* kept, std::string* error) {
  std::unique_ptr<Tracer> tracer = Tracer::build(scene, settings.threads, error);
  if (!tracer) return false;
  const HemisphereSamples hs(settings.bands, settings.samples, settings.seed ^ 0x5151u, settings.sampler);
  const std::vector<uint8_t> mirrored = mirroredInstances(scene);
  const PointTracer pt(scene, settings, *tracer, hs, instance, mirrored);
  const size_t nc = size_t(shCount(settings.bands));
  out->assign(points.size() * nc, 0.0f);
  kept->assign(points.size(), 0);
  tbb::parallel_for(size_t(0), points.size(), [&](size_t j) {
    (*kept)[j] = pt.trace(points[j].first, points[j].second, j ^ 0x100000000ull, &(*out)[j * nc]) ? 1 : 0;
  });
  return true;
}

bool bakeLeastSquares(const Scene& scene, const BakeSettings& settings, BakeResult* result, std::string* error, BakeProgress* progress,
                      BakeResult* passes, const std::vector<uint8_t>* only, const Tracer* given) {
  std::unique_ptr<Tracer> built = given ? nullptr : Tracer::build(scene, settings.threads, error);
  const Tracer* tracer = given ? given : built.get();
  if (!tracer) return false;
  const HemisphereSamples hs(settings.bands, settings.samples, settings.seed, settings.sampler);  // the standard projection's table
  const int channels = passes ? passes->channels : 1, nc = shCount(settings.bands) * channels;
  BounceSource bounce;  // with bounces: the vertex passes' sum, which the points gather (point_tracer.h)
  if (passes) {
    bounce.sum = &passes->gatherSource;
    bounce.channels = channels;
    for (const InstanceRange& r : passes->instances) bounce.firstVertex.push_back(r.firstVertex);
  }
  *result = BakeResult();
  result->bands = settings.bands;
  result->coefficientCount = shCount(settings.bands);
  result->channels = channels;
  size_t first = 0;
  for (const Instance& inst : scene.instances) {
    const Primitive& prim = scene.primitives[size_t(inst.primitive)];
    result->instances.push_back({inst.node, prim.mesh, prim.primitive, first, prim.positions.size()});
    first += prim.positions.size();
  }
  result->vertices = first;
  result->shard = {0, first};
  result->coefficients.assign(first * size_t(nc), 0.0f);
  result->vertexFlags.assign(first, 0);
  result->rays = uint64_t(first) * raysPerVertex(settings);  // (the vertex passes' included)
  result->traceMemoryBytes = tracer->memoryBytes();
  if (progress) {
    uint64_t traced = result->rays;  // of the selected instances
    for (size_t i = 0; only && i < scene.instances.size(); ++i)
      if (!(*only)[i]) traced -= uint64_t(result->instances[i].vertexCount) * raysPerVertex(settings);
    progress->raysDone = 0;
    progress->raysTotal = traced;
    progress->pass = 0;
    progress->passes = 1;
  }
  const std::vector<uint8_t> mirrored = mirroredInstances(scene);
  std::vector<size_t> unbakeable(scene.instances.size(), 0);
  auto work = [&] {
    for (size_t i = 0; i < scene.instances.size(); ++i) {
      if (only && !(*only)[i]) continue;
      const InstanceRange& r = result->instances[i];
      std::vector<uint8_t> bakeable(r.vertexCount, 0);
      fitInstance(scene, settings, *tracer, hs, i, mirrored, passes ? &bounce : nullptr, &result->coefficients[r.firstVertex * size_t(nc)],
                  &bakeable, progress);
      for (size_t v = 0; v < bakeable.size(); ++v) {
        unbakeable[i] += bakeable[v] ? 0 : 1;
        if (!bakeable[v]) result->vertexFlags[r.firstVertex + v] |= kVertexUnbakeable;
      }
    }
  };
  if (settings.threads > 0) {
    tbb::task_arena arena(settings.threads);
    arena.execute(work);
  } else {
    work();
  }
  result->setUnbakeable(unbakeable);
  storedFromEngine(scene, result->instances, settings.bands, channels, settings.projection, settings.regularization, settings.frame,
                   &result->coefficients);
  if (passes && settings.lightmap.width > 0) result->gatherSource = std::move(passes->gatherSource);  // the lightmaps gather it too
  return true;
}

}  // namespace prt
