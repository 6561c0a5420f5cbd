// lightmap_bake.cpp - see lightmap.h: tracing the texels, the point and least-squares fits, seams.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "prt/bake/engine_transfer.h"
#include "prt/bake/lightmap.h"
#include "prt/bake/point_tracer.h"
#include "prt/bake/sparse_solve.h"
#include "prt/bake/trace.h"
#include "prt/bake/vertex_fit.h"
#include "prt/math/hemisphere.h"
#include "prt/math/sh.h"

namespace prt {

namespace {

constexpr uint64_t kPointIds = uint64_t(1) << 40;    // PointTracer ids of the point fit's texels
constexpr uint64_t kSurfaceIds = uint64_t(1) << 41;  // and of the least-squares fit's points

// What every instance's lightmap shares.
struct LightmapContext {
  const Scene& scene;
  const BakeSettings& s;
  const Tracer& tracer;
  const HemisphereSamples& hs;
  const std::vector<uint8_t>& mirrored;
  BakeProgress* progress;
  const BounceSource* bounce;  // with bounces: the final gather (point_tracer.h)
  int channels;                // of the texels: 1, or 3 with coloured bounces
};

Lightmap emptyLightmap(size_t instance, const BakeSettings& s, int channels) {
  Lightmap lm;
  lm.instance = instance;
  lm.width = s.lightmap.width;
  lm.height = s.lightmap.height;
  lm.uvSet = s.lightmap.uvSet;
  lm.channels = channels;
  lm.coefficientCount = shCount(s.bands);
  const size_t texels = size_t(lm.width) * size_t(lm.height);
  lm.coefficients.assign(texels * size_t(channels) * size_t(lm.coefficientCount), 0.0f);
  lm.normals.assign(texels * 3, 0.0f);
  lm.state.assign(texels, uint8_t(TexelState::Empty));
  return lm;
}

// The optimal projection's stored c from the fitted or traced b, per baked texel (engine_transfer.h).
void storeProjection(const BakeSettings& s, Lightmap* lm) {
  if (s.projection != Projection::Optimal) return;
  const HemisphereProjector projector(s.bands, s.regularization);
  const size_t nc = size_t(lm->coefficientCount), stride = size_t(lm->channels) * nc;
  for (size_t t = 0; t < lm->state.size(); ++t) {
    if (lm->state[t] != uint8_t(TexelState::Baked)) continue;
    double n[3] = {lm->normals[3 * t], lm->normals[3 * t + 1], lm->normals[3 * t + 2]};
    if (!normalizeInPlace(n)) continue;
    for (int ch = 0; ch < lm->channels; ++ch) {
      float* c = &lm->coefficients[t * stride + size_t(ch) * nc];
      double b[kMaxCoefficients];
      for (size_t i = 0; i < nc; ++i) b[i] = c[i];
      storedFromEngineAt(projector, n, b);
      for (size_t i = 0; i < nc; ++i) c[i] = float(b[i]);
    }
  }
}

// Point fit: every covered texel traced at its point; buried ones left Empty (filled from their neighbours).
void pointLightmap(const LightmapContext& c, const TexelCoverage& cov, Lightmap* lm, std::vector<uint8_t>* buried) {
  PointTracer pt(c.scene, c.s, c.tracer, c.hs, lm->instance, c.mirrored);
  pt.bounce = c.bounce;
  pt.normalMaps = !c.s.lightmap.ignoreNormalMaps;
  std::vector<uint32_t> texels;
  for (size_t t = 0; t < cov.texels.size(); ++t)
    if (cov.texels[t].triangle >= 0) texels.push_back(uint32_t(t));
  const size_t nc = size_t(lm->channels) * size_t(lm->coefficientCount);  // values a texel
  tbb::parallel_for(size_t(0), texels.size(), [&](size_t j) {
    const size_t t = texels[j];
    const TexelPoint& tp = cov.texels[t];
    double n[3];
    if (pt.trace(uint32_t(tp.triangle), tp.w, kPointIds + t, &lm->coefficients[t * nc], n)) {
      for (int k = 0; k < 3; ++k) lm->normals[3 * t + size_t(k)] = float(n[k]);
      lm->state[t] = uint8_t(TexelState::Baked);
    } else {
      std::fill(&lm->coefficients[t * nc], &lm->coefficients[t * nc] + nc, 0.0f);
      (*buried)[t] = 1;
    }
    if (c.progress) c.progress->raysDone += uint64_t(c.hs.count);
  });
}

}  // namespace

std::vector<SeamSample> seamSamples(const Primitive& prim, int uvSet, int width, int height) {
  std::map<std::array<float, 6>, std::vector<std::pair<uint32_t, uint32_t>>> edges;  // by their positions, lower first
  const auto pos = [&](uint32_t v) { return std::array<float, 3>{prim.positions[v][0], prim.positions[v][1], prim.positions[v][2]}; };
  for (size_t t = 0; 3 * t + 2 < prim.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = prim.triangles[3 * t + size_t(k)], b = prim.triangles[3 * t + size_t((k + 1) % 3)];
      if (pos(b) < pos(a)) std::swap(a, b);
      const std::array<float, 3> pa = pos(a), pb = pos(b);
      edges[{pa[0], pa[1], pa[2], pb[0], pb[1], pb[2]}].push_back({a, b});
    }
  const auto sameNormal = [&](uint32_t u, uint32_t v) { return weldedNormals(prim.normals[u], prim.normals[v]); };
  const auto& uv = prim.texcoords[uvSet];
  const auto sameUv = [&](uint32_t u, uint32_t v) { return uv[u] == uv[v]; };
  std::vector<SeamSample> out;
  for (const auto& e : edges) {
    const auto& occ = e.second;
    for (size_t i = 0; i < occ.size(); ++i)
      for (size_t j = i + 1; j < occ.size(); ++j) {
        const auto &p = occ[i], &q = occ[j];
        if (sameUv(p.first, q.first) && sameUv(p.second, q.second)) continue;  // one chart: filtered alike already
        if (!sameNormal(p.first, q.first) || !sameNormal(p.second, q.second)) continue;
        const auto len = [&](uint32_t a, uint32_t b) {
          return std::hypot(double(uv[b][0] - uv[a][0]) * width, double(uv[b][1] - uv[a][1]) * height);
        };
        const int n = std::min(4096, std::max(1, int(std::ceil(5.0 * std::max(len(p.first, p.second), len(q.first, q.second))))));
        for (int k = 0; k < n; ++k) {
          const double s = (k + 0.5) / n;
          const auto at = [&](uint32_t a, uint32_t b, int c) { return (1 - s) * uv[a][c] + s * uv[b][c]; };
          out.push_back({bilinearStencil(at(p.first, p.second, 0), at(p.first, p.second, 1), width, height),
                         bilinearStencil(at(q.first, q.second, 0), at(q.first, q.second, 1), width, height)});
        }
      }
  }
  return out;
}

namespace {

// The fit's points (texelStratifiedPoints), traced. *rays: their rays.
TexelSamples traceFitPoints(const LightmapContext& c, const Lightmap& lm, uint64_t* rays) {
  const Primitive& prim = c.scene.primitives[size_t(c.scene.instances[lm.instance].primitive)];
  const auto points = texelStratifiedPoints(c.scene, lm.instance, lm.uvSet, lm.width, lm.height, c.s.surfaceSamples, c.s.seed ^ 0x11a7u);
  const size_t np = points.size(), nc = size_t(lm.channels) * size_t(lm.coefficientCount);  // values a point
  *rays = uint64_t(np) * uint64_t(c.hs.count);
  PointTracer pt(c.scene, c.s, c.tracer, c.hs, lm.instance, c.mirrored);
  pt.bounce = c.bounce;
  pt.normalMaps = !c.s.lightmap.ignoreNormalMaps;
  TexelSamples f;
  f.stencil.resize(np);
  f.kept.assign(np, 0);
  f.values.assign(np * nc, 0.0f);
  f.normal.assign(np * 3, 0.0);
  f.weight.resize(np);
  tbb::parallel_for(size_t(0), np, [&](size_t j) {
    const std::array<double, 2> uv = uvAt(prim, lm.uvSet, points[j].triangle, points[j].w);
    f.stencil[j] = bilinearStencil(uv[0], uv[1], lm.width, lm.height);
    f.weight[j] = points[j].weight;
    f.kept[j] = pt.trace(points[j].triangle, points[j].w, kSurfaceIds + j, &f.values[j * nc], &f.normal[3 * j]) ? 1 : 0;
    if (c.progress) c.progress->raysDone += uint64_t(c.hs.count);
  });
  return f;
}

}  // namespace

bool fitTexels(const TexelSamples& f, const std::vector<SeamSample>& seams, double smoothness, const TexelCoverage& cov, Lightmap* lm,
               std::vector<uint8_t>* mustFill) {
  const size_t nc = size_t(lm->channels) * size_t(lm->coefficientCount), texels = lm->state.size();  // values a texel
  // The unknowns: every texel a kept point's or a seam's footprint reads, numbered in texel order.
  std::vector<int64_t> unknown(texels, -1);
  for (size_t j = 0; j < f.kept.size(); ++j)
    if (f.kept[j])
      for (uint32_t t : f.stencil[j].texel) unknown[t] = 0;
  for (const SeamSample& s : seams)
    for (const BilinearStencil* st : {&s.a, &s.b})
      for (uint32_t t : st->texel) unknown[t] = 0;
  std::vector<uint32_t> texelOf;
  for (size_t t = 0; t < texels; ++t)
    if (unknown[t] == 0) {
      unknown[t] = int64_t(texelOf.size());
      texelOf.push_back(uint32_t(t));
    }
  const size_t nu = texelOf.size();
  for (size_t t = 0; t < texels; ++t) (*mustFill)[t] = cov.texels[t].triangle >= 0 && unknown[t] < 0 ? 1 : 0;
  if (nu == 0) return true;
  std::vector<SparseEntry> m;
  std::vector<double> r(nu * nc, 0.0), diag(nu, 0.0), normal(nu * 3, 0.0);
  std::vector<uint64_t> pairs;  // 4-neighbour texel pairs within a footprint, for the smoothness term
  for (size_t j = 0; j < f.kept.size(); ++j) {
    if (!f.kept[j]) continue;
    const BilinearStencil& st = f.stencil[j];
    for (int a = 0; a < 4; ++a) {
      const uint32_t ua = uint32_t(unknown[st.texel[a]]);
      const double w = f.weight[j];
      for (int b = 0; b < 4; ++b) m.push_back({ua, uint32_t(unknown[st.texel[b]]), w * st.weight[a] * st.weight[b]});
      diag[ua] += w * st.weight[a] * st.weight[a];
      for (size_t i = 0; i < nc; ++i) r[ua * nc + i] += w * st.weight[a] * f.values[j * nc + i];
      for (int k = 0; k < 3; ++k) normal[3 * ua + size_t(k)] += st.weight[a] * f.normal[3 * j + size_t(k)];
    }
    for (const auto& e : {std::pair<int, int>{0, 1}, {2, 3}, {0, 2}, {1, 3}}) {
      const uint32_t a = uint32_t(unknown[st.texel[e.first]]), b = uint32_t(unknown[st.texel[e.second]]);
      if (a != b) pairs.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
    }
  }
  double meanDiag = 0.0;
  for (double d : diag) meanDiag += d / double(nu);
  if (!(meanDiag > 0)) meanDiag = 1.0;
  const double lambda = smoothness * meanDiag, mu = kSeamWeight * meanDiag, eps = 1e-9 * meanDiag;
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (uint64_t p : pairs) {
    const uint32_t a = uint32_t(p >> 32), b = uint32_t(p & 0xffffffffu);
    m.push_back({a, a, lambda});
    m.push_back({b, b, lambda});
    m.push_back({a, b, -lambda});
    m.push_back({b, a, -lambda});
  }
  for (const SeamSample& s : seams) {
    // mu g g^T, g = phi_A - phi_B at the sample.
    uint32_t idx[8];
    double g[8];
    for (int k = 0; k < 4; ++k) {
      idx[k] = uint32_t(unknown[s.a.texel[k]]);
      g[k] = s.a.weight[k];
      idx[4 + k] = uint32_t(unknown[s.b.texel[k]]);
      g[4 + k] = -s.b.weight[k];
    }
    for (int a = 0; a < 8; ++a)
      for (int b = 0; b < 8; ++b) m.push_back({idx[a], idx[b], mu * g[a] * g[b]});
  }
  for (size_t i = 0; i < nu; ++i) m.push_back({uint32_t(i), uint32_t(i), eps});
  std::vector<double> x;
  if (!solveSparseSpd(nu, m, int(nc), r, &x)) return false;
  for (size_t u = 0; u < nu; ++u) {
    const size_t t = texelOf[u];
    for (size_t i = 0; i < nc; ++i) lm->coefficients[t * nc + i] = float(x[u * nc + i]);
    double n[3] = {normal[3 * u], normal[3 * u + 1], normal[3 * u + 2]};
    if (!normalizeInPlace(n)) {
      // No point read it (only seams did): left to the gutters, filled from its neighbours if covered.
      (*mustFill)[t] = cov.texels[t].triangle >= 0 ? 1 : 0;
      std::fill(&lm->coefficients[t * nc], &lm->coefficients[t * nc] + nc, 0.0f);
      continue;
    }
    for (int k = 0; k < 3; ++k) lm->normals[3 * t + size_t(k)] = float(n[k]);
    lm->state[t] = uint8_t(TexelState::Baked);
  }
  return true;
}

namespace {
// Least-squares fit of one instance's lightmap (lightmap.h): its points traced, its seams, one solve.
bool leastSquaresLightmap(const LightmapContext& c, const TexelCoverage& cov, Lightmap* lm, std::vector<uint8_t>* mustFill,
                          uint64_t* rays) {
  const Primitive& prim = c.scene.primitives[size_t(c.scene.instances[lm->instance].primitive)];
  return fitTexels(traceFitPoints(c, *lm, rays), seamSamples(prim, lm->uvSet, lm->width, lm->height), c.s.smoothness, cov, lm, mustFill);
}
}  // namespace

bool bakeLightmaps(const Scene& scene, const BakeSettings& settings, std::vector<Lightmap>* out, uint64_t* rays, std::string* error,
                   BakeProgress* progress, int channels, const std::vector<float>* gatherSource, const std::vector<uint8_t>* only,
                   const Tracer* given) {
  out->clear();
  *rays = 0;
  const std::string bad = lightmapSettingsProblem(settings);  // (the scene's UVs: checked by the caller, bake())
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  if (settings.lightmap.width == 0) return true;
  std::unique_ptr<Tracer> built = given ? nullptr : Tracer::build(scene, settings.threads, error);
  const Tracer* tracer = given ? given : built.get();
  if (!tracer) return false;
  const HemisphereSamples hs(settings.bands, settings.samples, settings.seed, settings.sampler);  // the standard table
  const std::vector<uint8_t> mirrored = mirroredInstances(scene);
  BounceSource bounce;
  bounce.sum = gatherSource;
  bounce.channels = channels;
  for (size_t i = 0, first = 0; i < scene.instances.size(); ++i) {
    bounce.firstVertex.push_back(first);
    first += scene.primitives[size_t(scene.instances[i].primitive)].positions.size();
  }
  const bool bounced = settings.bounces > 0 && gatherSource && !gatherSource->empty();
  if (settings.bounces > 0 && !bounced) {
    *error = "lightmaps with bounces need the vertex passes (bake() gathers them)";
    return false;
  }
  const LightmapContext c{scene, settings, *tracer, hs, mirrored, progress, bounced ? &bounce : nullptr, bounced ? channels : 1};
  const VertexRange mine = shardRange(scene.instances.size(), settings.shard, settings.shards);  // the shard's instances
  std::vector<TexelCoverage> coverage(scene.instances.size());
  for (size_t i = mine.first; i < mine.first + mine.count; ++i)
    if (!only || (*only)[i])
      coverage[i] = coverTexels(scene.primitives[size_t(scene.instances[i].primitive)], settings.lightmap.uvSet, settings.lightmap.width,
                                settings.lightmap.height);
  // For the progress display (least squares: an upper bound, its points in partly covered texels may fall outside).
  const uint64_t perTexel =
      uint64_t(settings.samples) * (settings.lightmap.fit == Fit::LeastSquares ? uint64_t(settings.surfaceSamples) : 1);
  if (progress)
    for (const TexelCoverage& cov : coverage) progress->raysTotal += perTexel * cov.covered;
  auto work = [&] {
    for (size_t i = mine.first; i < mine.first + mine.count; ++i) {
      Lightmap lm = emptyLightmap(i, settings, c.channels);
      if (only && !(*only)[i]) {
        out->push_back(std::move(lm));
        continue;
      }
      const Instance& inst = scene.instances[i];
      const Primitive& prim = scene.primitives[size_t(inst.primitive)];
      std::vector<uint8_t> mustFill(lm.state.size(), 0);
      lm.coveredTexels = coverage[i].covered;
      if (frameTransforms(inst.world).invertible && prim.normals.size() == prim.positions.size()) {
        uint64_t traced = uint64_t(settings.samples) * coverage[i].covered;
        if (settings.lightmap.fit == Fit::LeastSquares) {
          if (!leastSquaresLightmap(c, coverage[i], &lm, &mustFill, &traced) && error->empty())
            *error = "the least-squares lightmap of instance " + std::to_string(i) + " (node " + std::to_string(inst.node) +
                     ") could not be solved (its system is not positive definite)";
        } else
          pointLightmap(c, coverage[i], &lm, &mustFill);
        *rays += traced;
        lm.rays = traced;
      }
      for (uint8_t& b : mustFill) {
        lm.buriedTexels += b;
        if (b && settings.lightmap.fit == Fit::Point) b = 0;  // plain point sampling: a buried texel keeps its zero
      }
      if (settings.lightmap.fit == Fit::Point)
        for (size_t t = 0; t < lm.state.size(); ++t)
          if (coverage[i].texels[t].triangle >= 0) lm.state[t] = uint8_t(TexelState::Baked);
      storeProjection(settings, &lm);
      fillGutters(&lm, mustFill, settings.lightmap.padding);
      out->push_back(std::move(lm));
    }
  };
  error->clear();
  if (settings.threads > 0) {
    tbb::task_arena arena(settings.threads);
    arena.execute(work);
  } else {
    work();
  }
  if (!error->empty()) out->clear();
  return error->empty();
}

}  // namespace prt
