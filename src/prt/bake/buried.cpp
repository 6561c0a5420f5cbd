// buried.cpp - see buried.h.
#include "prt/bake/buried.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cassert>

#include "prt/bake/engine_transfer.h"
#include "prt/math/hemisphere.h"
#include "prt/math/sh.h"

namespace prt {
namespace bakestate {

namespace {

struct ProbeScratch {
  std::vector<Ray> rays;
  std::vector<Tracer::Hit> hits;
};

// PointTracer ids of the edge points (vertex_fit.cpp's points count from 0, lightmap texels from 2^40).
constexpr uint64_t kFillIds = uint64_t(1) << 41;

// The buried vertices of one instance, [k] its k-th, with the triangles each is a corner of (ascending).
struct InstanceBuried {
  size_t instance = 0;
  std::vector<uint32_t> vertices;
  std::vector<std::vector<uint32_t>> triangles;
};

std::vector<InstanceBuried> byInstance(const Baker::State& st, const VertexRange& range, const std::vector<uint8_t>& burial) {
  std::vector<InstanceBuried> out;
  for (size_t j = 0; j < st.scene->instances.size(); ++j) {
    if (!st.bakes(j)) continue;
    const Primitive& prim = st.scene->primitives[size_t(st.scene->instances[j].primitive)];
    const size_t first = st.firstVertex[j], nv = prim.positions.size();
    const size_t lo = std::max(first, range.first), hi = std::min(first + nv, range.first + range.count);
    InstanceBuried ib;
    ib.instance = j;
    std::vector<int32_t> slot(nv, -1);
    for (size_t gv = lo; gv < hi; ++gv)
      if (burial[gv - range.first] == kBuried) {
        slot[gv - first] = int32_t(ib.vertices.size());
        ib.vertices.push_back(uint32_t(gv - first));
      }
    if (ib.vertices.empty()) continue;
    ib.triangles.resize(ib.vertices.size());
    for (size_t t = 0; 3 * t + 2 < prim.triangles.size(); ++t)
      for (int a = 0; a < 3; ++a)
        if (slot[prim.triangles[3 * t + size_t(a)]] >= 0)
          ib.triangles[size_t(slot[prim.triangles[3 * t + size_t(a)]])].push_back(uint32_t(t));
    out.push_back(std::move(ib));
  }
  return out;
}

// The mean over vertex v's edges of the transfer where each edge comes out into the open (buried.h), into
// out (channels x bands^2); false when no edge does. probe: pt with the State's probes tracer (bake.h, BakeTracing).
bool fillVertex(const PointTracer& pt, const PointTracer& probe, const Primitive& prim, uint32_t v, const std::vector<uint32_t>& triangles,
                size_t values, float* out) {
  std::vector<double> sum(values, 0.0);
  std::vector<uint32_t> seen;
  std::vector<float> at(values);
  size_t edges = 0;
  for (uint32_t t : triangles) {
    const uint32_t* tri = &prim.triangles[3 * size_t(t)];
    const int a = tri[0] == v ? 0 : tri[1] == v ? 1 : 2;
    for (int b = 0; b < 3; ++b) {
      const uint32_t u = tri[b];
      if (b == a || u == v || std::find(seen.begin(), seen.end(), u) != seen.end()) continue;
      seen.push_back(u);
      const uint64_t id = kFillIds | (uint64_t(v) << 8) | uint64_t(seen.size() & 255);
      const auto point = [&](double x) {
        std::array<double, 3> w{0.0, 0.0, 0.0};
        w[size_t(a)] = 1.0 - x;
        w[size_t(b)] = x;
        return w;
      };
      if (probe.buried(t, point(1.0), id)) continue;  // its other end is buried too
      double lo = 0.0, hi = 1.0;
      for (int step = 0; step < kFillSteps; ++step) {
        const double mid = 0.5 * (lo + hi);
        (probe.buried(t, point(mid), id) ? lo : hi) = mid;
      }
      // Buried up to the last step before u: the edge shows (almost) nothing of v's value.
      if (hi == 1.0 || !pt.trace(t, point(hi), id, at.data())) continue;
      for (size_t x = 0; x < values; ++x) sum[x] += at[x];
      ++edges;
    }
  }
  if (edges == 0) return false;
  for (size_t x = 0; x < values; ++x) out[x] = float(sum[x] / double(edges));
  return true;
}

// Vertex v's unit normal in the bake's frame (as setupVertex computes it), false if it has none.
bool bakeFrameNormal(const Baker::State& st, size_t j, uint32_t v, double n[3]) {
  const Primitive& prim = st.scene->primitives[size_t(st.scene->instances[j].primitive)];
  const FrameTransforms& ft = st.frames[j];
  const Vec3f& nm = prim.normals[v];
  double nw[3];
  for (int a = 0; a < 3; ++a) nw[a] = ft.normal[a][0] * nm[0] + ft.normal[a][1] * nm[1] + ft.normal[a][2] * nm[2];
  if (!normalizeInPlace(nw)) return false;
  if (st.settings.frame == Frame::World) {
    std::copy(nw, nw + 3, n);
    return true;
  }
  for (int a = 0; a < 3; ++a) n[a] = ft.rotation[0][a] * nw[0] + ft.rotation[1][a] * nw[1] + ft.rotation[2][a] * nw[2];
  return normalizeInPlace(n);
}

}  // namespace

std::vector<uint8_t> buriedVertices(const Baker::State& st, const VertexRange& range, const float* direct, size_t stride) {
  const size_t n = size_t(st.samples->count);
  const TraceOrder& to = st.traceOrder;
  std::vector<uint8_t> burial(range.count, kOpen);
  tbb::enumerable_thread_specific<ProbeScratch> scratches;
  forEachVertex(st, range, [&](size_t gv, const VertexSetup& vs) {
    const size_t k0 = gv - range.first;
    if (!vs.valid) {
      burial[k0] = vs.contact ? kBuried : vs.onTriangle ? kUnbakeable : kOpen;
      return;
    }
    const float* d0 = direct + k0 * stride;
    if (std::any_of(d0, d0 + stride, [](float x) { return x != 0.0f; })) return;  // sees some sky
    ProbeScratch& sc = scratches.local();
    sc.rays.clear();
    const size_t step = (n + PointTracer::kProbeRays - 1) / PointTracer::kProbeRays;
    for (size_t k = 0; k < n; k += step) sc.rays.push_back(vertexRay(vs, to.directions + 3 * k, k, rayLength(st.settings)));
    sc.hits.resize(sc.rays.size());
    st.tracer->intersect(sc.rays.data(), sc.rays.size(), sc.hits.data());
    size_t back = 0;
    for (size_t j = 0; j < sc.rays.size(); ++j) {
      const Tracer::Hit& h = sc.hits[j];
      const float d[3] = {sc.rays[j].dirX, sc.rays[j].dirY, sc.rays[j].dirZ};
      if (h.instance >= 0 && backFace(h.ng, d, st.frames[size_t(h.instance)].mirrored)) ++back;
    }
    burial[k0] = back * 4 > sc.rays.size() ? kBuried : kOpen;
  });
  return burial;
}

std::vector<size_t> fillBuried(const Baker::State& st, const VertexRange& range, const std::vector<uint8_t>& burial,
                               const BounceSource* bounce, int channels, float* values, uint8_t* flags) {
  assert(burial.size() == range.count && (bounce == nullptr) == (channels == 1 && st.settings.bounces == 0));
  const size_t nc = size_t(shCount(st.settings.bands)), stride = size_t(channels) * nc;
  const std::vector<InstanceBuried> buried = byInstance(st, range, burial);
  std::vector<size_t> perInstance(st.scene->instances.size(), 0);
  if (buried.empty()) return perInstance;
  // The standard table (the Baker's own became its projection's rows), the same directions.
  const HemisphereSamples hs(st.settings.bands, st.settings.samples, st.settings.seed, st.settings.sampler);
  const std::vector<uint8_t> mirrored = mirroredInstances(*st.scene);
  const bool optimal = st.settings.projection == Projection::Optimal;
  const HemisphereProjector projector(optimal ? st.settings.bands : 1, st.settings.regularization);
  auto work = [&] {
    for (const InstanceBuried& ib : buried) {
      std::atomic<size_t> filled{0};
      PointTracer pt(*st.scene, st.settings, *st.tracer, hs, ib.instance, mirrored);
      pt.bounce = bounce;
      PointTracer probe(*st.scene, st.settings, *st.probes, hs, ib.instance, mirrored);
      probe.bounce = bounce;
      const Primitive& prim = st.scene->primitives[size_t(st.scene->instances[ib.instance].primitive)];
      tbb::parallel_for(size_t(0), ib.vertices.size(), [&](size_t k) {
        const uint32_t v = ib.vertices[k];
        float* dst = values + (st.firstVertex[ib.instance] + v - range.first) * stride;
        std::vector<float> b(stride);
        if (!fillVertex(pt, probe, prim, v, ib.triangles[k], stride, b.data())) return;
        double n[3];
        if (optimal && !bakeFrameNormal(st, ib.instance, v, n)) return;
        for (size_t ch = 0; ch < size_t(channels); ++ch) {
          double c[kMaxCoefficients];
          for (size_t x = 0; x < nc; ++x) c[x] = b[ch * nc + x];
          if (optimal) storedFromEngineAt(projector, n, c);  // the c whose A_n c is the mean b (engine_transfer.h)
          for (size_t x = 0; x < nc; ++x) dst[ch * nc + x] = float(c[x]);
        }
        ++filled;
        if (flags) flags[st.firstVertex[ib.instance] + v - range.first] |= kVertexFilled;
      });
      perInstance[ib.instance] = filled;
    }
  };
  if (st.settings.threads > 0) {
    tbb::task_arena arena(st.settings.threads);
    arena.execute(work);
  } else {
    work();
  }
  return perInstance;
}

}  // namespace bakestate
}  // namespace prt
