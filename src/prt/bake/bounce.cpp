// bounce.cpp - see bounce.h.
#include "prt/bake/bounce.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <limits>
#include <vector>

#include "prt/bake/albedo.h"
#include "prt/bake/baker_state.h"
#include "prt/bake/buried.h"
#include "prt/bake/trace.h"
#include "prt/math/sh.h"

namespace prt {

namespace {
using bakestate::TraceOrder;
using bakestate::VertexSetup;

// Per-thread buffers of a pass: one vertex's rays and their hits.
struct PassScratch {
  std::vector<Ray> rays;
  std::vector<Tracer::Hit> hits;
};

// Whether a ray in world direction d meets the front of the hit triangle (trace.h, frontFace).
bool frontHit(const Baker::State& st, const Tracer::Hit& h, const float d[3]) {
  return frontFace(h.ng, d, st.frames[size_t(h.instance)].mirrored);
}

// One interreflection pass (bounce.h, t^k) over `range`: next[(v - range.first)] from prev (every
// vertex of the scene, prevChannels x nc each, world frame), channels x nc each. Of the vertex's first
// bounceSamples samples (in sample index order: a prefix of the scrambled Sobol set is itself well spread),
// only those the direct pass found occluded (occludedBits, by slot, every vertex) are traced again: the
// others escape.
void bouncePass(const Baker::State& st, const VertexRange& range, const std::vector<uint64_t>& occludedBits, const std::vector<float>& prev,
                int prevChannels, int channels, float* next, BakeProgress* progress) {
  const int nc = shCount(st.settings.bands);
  const size_t n = size_t(st.samples->count), words = (n + 63) / 64, used = size_t(st.settings.bounceSamples);
  assert(used >= 1 && used <= n);
  const size_t prevStride = size_t(prevChannels) * nc, stride = size_t(channels) * nc;
  const float* directions = st.samples->directions.data();
  tbb::enumerable_thread_specific<PassScratch> scratches;
  bakestate::forEachVertex(st, range, [&](size_t gv, const VertexSetup& vs) {
    PassScratch& sc = scratches.local();
    float* dst = next + (gv - range.first) * stride;
    std::fill(dst, dst + stride, 0.0f);
    if (progress) progress->raysDone += used;
    if (!vs.valid) return;
    const uint64_t* occ = &occludedBits[gv * words];
    sc.rays.resize(used);
    size_t m = 0;
    for (size_t k = 0; k < used; ++k) {
      const uint32_t slot = st.positions[k];  // sample k's place in traceOrder, where its bit is
      if (!((occ[slot >> 6] >> (slot & 63)) & 1)) continue;
      const float* d = directions + 3 * k;
      sc.rays[m++] = vertexRay(vs, d, k, rayLength(st.settings));
    }
    sc.hits.resize(m);
    st.tracer->intersect(sc.rays.data(), m, sc.hits.data());
    double acc[3 * kMaxCoefficients] = {};
    for (size_t k = 0; k < m; ++k) {
      const Tracer::Hit& h = sc.hits[k];
      if (h.instance < 0 || !st.frames[size_t(h.instance)].invertible) continue;
      const float d[3] = {sc.rays[k].dirX, sc.rays[k].dirY, sc.rays[k].dirZ};
      if (!frontHit(st, h, d)) continue;
      const int pi = st.scene->instances[size_t(h.instance)].primitive;
      const Primitive& prim = st.scene->primitives[size_t(pi)];
      float rho[3] = {st.albedo[size_t(pi)][0], st.albedo[size_t(pi)][1], st.albedo[size_t(pi)][2]};
      if (st.albedoVaries[size_t(pi)]) albedoAt(*st.scene, st.settings.albedo, prim, surfacePoint(prim, h.triangle, h.u, h.v), rho);
      const uint32_t* tri = &prim.triangles[size_t(h.triangle) * 3];
      const double w[3] = {1.0 - double(h.u) - double(h.v), h.u, h.v};
      const size_t first = st.firstVertex[size_t(h.instance)];
      // The previous pass at the hit, per channel (one shared channel: interpolated once), times rho.
      for (int pc = 0; pc < prevChannels; ++pc) {
        double at[kMaxCoefficients];
        const float* q0 = &prev[(first + tri[0]) * prevStride + size_t(pc) * nc];
        const float* q1 = &prev[(first + tri[1]) * prevStride + size_t(pc) * nc];
        const float* q2 = &prev[(first + tri[2]) * prevStride + size_t(pc) * nc];
        for (int x = 0; x < nc; ++x) at[x] = w[0] * q0[x] + w[1] * q1[x] + w[2] * q2[x];
        for (int c = prevChannels == 1 ? 0 : pc; c < (prevChannels == 1 ? channels : pc + 1); ++c) {
          double* a = acc + size_t(c) * nc;
          for (int x = 0; x < nc; ++x) a[x] += rho[c] * at[x];
        }
      }
    }
    for (size_t x = 0; x < stride; ++x) dst[x] = float(acc[x] / double(used));
  });
}

// How buried vertices are filled from their neighbours along the mesh's edges (bounce.h, Buried vertices),
// planned once for every pass: breadth first from the unburied ones, a buried vertex next to them takes their
// mean, the next layer the mean of its neighbours in the layers before, and so on. A buried vertex no unburied
// one can reach keeps its value. Scene vertex indices; vertex[k] is the mean of from[start[k] .. start[k + 1]).
struct BuriedFill {
  std::vector<size_t> vertex, from;
  std::vector<size_t> start{0};

  // values: stride floats a vertex, every vertex of the scene; deterministic, in plan order.
  void apply(size_t stride, float* values) const {
    std::vector<double> sum(stride);
    for (size_t k = 0; k < vertex.size(); ++k) {
      std::fill(sum.begin(), sum.end(), 0.0);
      for (size_t q = start[k]; q < start[k + 1]; ++q)
        for (size_t x = 0; x < stride; ++x) sum[x] += values[from[q] * stride + x];
      const double count = double(start[k + 1] - start[k]);
      for (size_t x = 0; x < stride; ++x) values[vertex[k] * stride + x] = float(sum[x] / count);
    }
  }
};

BuriedFill planBuriedFill(const Baker::State& st, const std::vector<uint8_t>& buried) {
  BuriedFill plan;
  for (size_t j = 0; j < st.scene->instances.size(); ++j) {
    const Primitive& prim = st.scene->primitives[size_t(st.scene->instances[j].primitive)];
    const size_t first = st.firstVertex[j], nv = prim.positions.size();
    // layer[v]: 0 unburied, 1, 2, ... the buried ones' distance in edges from an unburied one, -1 not reached yet.
    std::vector<int> layer(nv);
    for (size_t v = 0; v < nv; ++v) layer[v] = buried[first + v] ? -1 : 0;
    if (std::count(layer.begin(), layer.end(), -1) == 0) continue;
    std::vector<std::vector<uint32_t>> around(nv);
    for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (a != b) around[prim.triangles[t + size_t(a)]].push_back(prim.triangles[t + size_t(b)]);
    for (std::vector<uint32_t>& n : around) {
      std::sort(n.begin(), n.end());
      n.erase(std::unique(n.begin(), n.end()), n.end());
    }
    std::vector<uint32_t> frontier;
    for (size_t v = 0; v < nv; ++v)
      if (layer[v] < 0 && std::any_of(around[v].begin(), around[v].end(), [&](uint32_t u) { return layer[u] == 0; })) {
        layer[v] = 1;
        frontier.push_back(uint32_t(v));
      }
    for (int depth = 1; !frontier.empty(); ++depth) {
      std::vector<uint32_t> next;
      for (uint32_t v : frontier) {  // in index order (each frontier is sorted): deterministic
        plan.vertex.push_back(first + v);
        for (uint32_t u : around[v]) {
          if (layer[u] >= 0 && layer[u] < depth) {
            plan.from.push_back(first + u);
          } else if (layer[u] < 0) {
            layer[u] = depth + 1;
            next.push_back(u);
          }
        }
        plan.start.push_back(plan.from.size());
      }
      std::sort(next.begin(), next.end());
      frontier.swap(next);
    }
  }
  return plan;
}

// The rotation taking world coordinates to instance j's mesh frame: Q^T (bake.h, Frames).
void worldToMesh(const Baker::State& st, size_t j, double out[3][3]) {
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) out[a][b] = st.frames[j].rotation[b][a];
}

}  // namespace

// The direct pass and the bounces in world coordinates over every vertex (the last pass over the shard
// only), summed, then put into the bake's frame.
void runWithBounces(const Baker::State& st, BakeResult* result, BakeProgress* progress, const VisibilityObserver* observer) {
  const int nc = shCount(st.settings.bands), bounces = st.settings.bounces;
  const int channels = albedoIsGrey(*st.scene, st.settings.albedo) ? 1 : 3;
  const size_t stride = size_t(channels) * nc;
  const VertexRange all{0, st.vertices};
  if (progress)
    progress->raysTotal =
        uint64_t(st.vertices) * (uint64_t(st.settings.samples) + uint64_t(bounces - 1) * uint64_t(st.settings.bounceSamples)) +
        uint64_t(st.range.count) * uint64_t(st.settings.bounceSamples);
  std::vector<float> prev(st.vertices * nc), next;
  std::vector<uint64_t> occluded(st.vertices * ((size_t(st.samples->count) + 63) / 64), 0);
  if (progress) progress->pass = 0;
  result->setUnbakeable(bakestate::directPass(st, all, true, prev.data(), progress, observer, &occluded));
  std::vector<float> total(st.range.count * stride);
  for (size_t v = 0; v < st.range.count; ++v)
    for (int c = 0; c < channels; ++c) std::copy_n(&prev[(st.range.first + v) * nc], nc, &total[v * stride + size_t(c) * nc]);
  // What the gathers read at buried vertices: their neighbours' values, not their own zero.
  const std::vector<uint8_t> burial = bakestate::buriedVertices(st, all, prev.data(), size_t(nc));
  const BuriedFill fill = planBuriedFill(st, burial);
  fill.apply(size_t(nc), prev.data());
  // Lightmaps and the least-squares fit gather passes 0..N-1 of every vertex at once (BakeResult::gatherSource).
  std::vector<float>& source = result->gatherSource;
  // The filled fit gathers it only for buried vertices of the shard; a caller may ask for it (Baker::keepGatherSource).
  const bool filled = st.settings.fit == Fit::Filled && std::any_of(burial.begin() + std::ptrdiff_t(st.range.first),
                                                                    burial.begin() + std::ptrdiff_t(st.range.first + st.range.count),
                                                                    [](uint8_t b) { return b == bakestate::kBuried; });
  if (st.settings.lightmap.width > 0 || st.settings.fit == Fit::LeastSquares || filled || st.keepGatherSource) {
    source.assign(st.vertices * stride, 0.0f);
    for (size_t v = 0; v < st.vertices; ++v)
      for (int c = 0; c < channels; ++c) std::copy_n(&prev[v * nc], nc, &source[v * stride + size_t(c) * nc]);
  }
  int prevChannels = 1;
  for (int k = 1; k <= bounces; ++k) {
    if (progress) progress->pass = k;
    const VertexRange range = k == bounces ? st.range : all;
    next.assign(range.count * stride, 0.0f);
    bouncePass(st, range, occluded, prev, prevChannels, channels, next.data(), progress);
    for (size_t v = 0; v < st.range.count; ++v)
      for (size_t x = 0; x < stride; ++x) total[v * stride + x] += next[(st.range.first + v - range.first) * stride + x];
    if (k < bounces) fill.apply(stride, next.data());
    if (k < bounces && !source.empty())
      for (size_t x = 0; x < source.size(); ++x) source[x] += next[x];
    if (k < bounces) prev.swap(next);
    prevChannels = channels;
  }
  // Into the bake's frame.
  result->channels = channels;
  result->coefficients.assign(total.size(), 0.0f);
  for (size_t v = 0; v < st.range.count; ++v) {
    const size_t gv = st.range.first + v;
    const size_t j = size_t(std::upper_bound(st.firstVertex.begin(), st.firstVertex.end(), gv) - st.firstVertex.begin()) - 1;
    double q[3][3];
    worldToMesh(st, j, q);
    for (int c = 0; c < channels; ++c) {
      double in[kMaxCoefficients], out[kMaxCoefficients];
      for (int x = 0; x < nc; ++x) in[x] = total[v * stride + size_t(c) * nc + x];
      if (st.settings.frame == Frame::Mesh)
        shRotate(st.settings.bands, q, in, out);
      else
        std::copy(in, in + nc, out);
      for (int x = 0; x < nc; ++x) result->coefficients[v * stride + size_t(c) * nc + x] = float(out[x]);
    }
  }
  if (filled) {  // the filled fit (buried.h): buried vertices gather the passes where their edges come out into the open
    BounceSource src;
    src.sum = &source;
    src.channels = channels;
    src.firstVertex = st.firstVertex;
    const std::vector<uint8_t> mine(burial.begin() + std::ptrdiff_t(st.range.first),
                                    burial.begin() + std::ptrdiff_t(st.range.first + st.range.count));
    result->setFilled(bakestate::fillBuried(st, st.range, mine, &src, channels, result->coefficients.data()));
  }
  if (st.settings.lightmap.width == 0 && st.settings.fit != Fit::LeastSquares && !st.keepGatherSource) source = std::vector<float>();
}

}  // namespace prt
