// bake.cpp - see bake.h.
#include "prt/bake/bake.h"
#include "prt/bake/baker_state.h"
#include "prt/bake/buried.h"
#include "prt/bake/bounce.h"
#include "prt/bake/lightmap.h"
#include "prt/math/vec.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "prt/math/hemisphere.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "prt/math/sum_tree.h"
#include "prt/bake/trace.h"
#include "prt/bake/vertex_fit.h"

namespace prt {

namespace {
constexpr size_t kStreamSize = 1024;              // rays per rtcOccluded1M call
constexpr double kFloatOffset = 1.0 / (1 << 20);  // 8 float ulps of the position's magnitude
}  // namespace

// The method (bake.h says what is baked). It is a pure function of scene, settings and seed, so the output is
// bit-identical for any thread count and any run.
//
// Step 1, the sample set and its table (HemisphereSamples, and the rows' sum tree in Baker::create). One
// set of `samples` directions d_k about +z, cosine-weighted: the first `samples` points of the 2D Sobol
// sequence, Owen-scrambled with the seed, mapped by the concentric map and Malley's method (sampling.h).
// With the density p(w) = cos(theta)/pi, the Monte Carlo estimate of the standard projection in that frame
// is  b_i = (pi / N) sum_k V(d_k) Y_i(d_k),  so the table (pi/N) Y_i(d_k) is computed once and each vertex
// only sums the rows of its visible rays. The rows are kept in the order of step 2 (traceOrder) with the
// partial sums of every aligned block of 2^l of them (sum_tree.h), so a vertex's visible set, which in that
// order comes in runs, is summed as a few blocks instead of row by row (or, when it is more than half, its
// complement is subtracted from the total; the blocks read a vertex on the bundled scenes: tools/bench.md).
HemisphereSamples::HemisphereSamples(int bandCount, int sampleCount, uint64_t seed, Sampler sampler)
    : bands(bandCount), count(sampleCount) {
  const int nc = shCount(bands);
  std::vector<double> uv;
  if (sampler == Sampler::Sobol) {
    uv = scrambledSobol2D(static_cast<uint32_t>(count), seed);
  } else {
    uv.resize(2 * size_t(count));
    for (size_t i = 0; i < uv.size(); ++i) uv[i] = hashToUnit(hashCombine(seed ^ 0x5eed5eedull, i));
  }
  directions.resize(3 * size_t(count));
  table.resize(size_t(count) * nc);
  const double w = kPi / count;
  double y[kMaxCoefficients];
  for (int k = 0; k < count; ++k) {
    double d[3];
    cosineHemisphere(uv[2 * size_t(k)], uv[2 * size_t(k) + 1], d);
    for (int i = 0; i < 3; ++i) directions[3 * size_t(k) + i] = float(d[i]);
    shEvaluate(bands, d[0], d[1], d[2], y);
    for (int i = 0; i < nc; ++i) table[size_t(k) * nc + i] = w * y[i];
  }

  // Morton order of the square's points, at 16 bits per axis.
  std::vector<std::pair<uint32_t, uint32_t>> keys(static_cast<size_t>(count));
  for (int k = 0; k < count; ++k) {
    const uint32_t u = uint32_t(std::min(65535.0, uv[2 * size_t(k)] * 65536.0));
    const uint32_t v = uint32_t(std::min(65535.0, uv[2 * size_t(k) + 1] * 65536.0));
    keys[size_t(k)] = {morton2(u, v), uint32_t(k)};
  }
  std::sort(keys.begin(), keys.end());
  traceOrder.resize(size_t(count));
  for (int k = 0; k < count; ++k) traceOrder[size_t(k)] = keys[size_t(k)].second;
}

namespace {

void matVec(const double m[3][3], const double v[3], double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
}

// For each vertex, the unit direction in its tangent plane towards the centroids of its triangles (mesh
// coordinates; zero where undefined). Ray origins move a little that way, off the planes of neighbouring
// faces that pass through the vertex (box corners, split-normal creases, faces resting on a floor), so rays
// along those planes are decided robustly instead of by rounding at t = 0.
std::vector<Vec3f> inwardDirections(const Primitive& prim) {
  std::vector<Vec3d> acc(prim.positions.size(), Vec3d{0, 0, 0});
  for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3) {
    Vec3d c{0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) c[i] += prim.positions[prim.triangles[t + k]][i] / 3.0;
    for (int k = 0; k < 3; ++k) {
      const Vec3f& p = prim.positions[prim.triangles[t + k]];
      double d[3] = {c[0] - p[0], c[1] - p[1], c[2] - p[2]};
      if (!normalizeInPlace(d)) continue;
      for (int i = 0; i < 3; ++i) acc[prim.triangles[t + k]][i] += d[i];
    }
  }
  std::vector<Vec3f> out(prim.positions.size(), Vec3f{0, 0, 0});
  for (size_t v = 0; v < acc.size(); ++v) {
    double d[3] = {acc[v][0], acc[v][1], acc[v][2]};
    if (v < prim.normals.size()) {
      const Vec3f& n = prim.normals[v];
      const double dn = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
      for (int i = 0; i < 3; ++i) d[i] -= dn * n[i];
    }
    if (normalizeInPlace(d)) out[v] = {float(d[0]), float(d[1]), float(d[2])};
  }
  return out;
}

// Morton code of a point quantised to 10 bits per axis inside [lo, hi].
uint32_t morton3(const Vec3f& p, const Bounds& b) {
  auto spread = [](uint32_t x) {
    x &= 0x3ffu;
    x = (x | (x << 16)) & 0x030000ffu;
    x = (x | (x << 8)) & 0x0300f00fu;
    x = (x | (x << 4)) & 0x030c30c3u;
    x = (x | (x << 2)) & 0x09249249u;
    return x;
  };
  uint32_t q[3];
  for (int i = 0; i < 3; ++i) {
    const double ext = b.hi[i] - b.lo[i];
    const double t = ext > 0 ? (p[i] - b.lo[i]) / ext : 0.0;
    q[i] = uint32_t(std::min(1023.0, std::max(0.0, t * 1024.0)));
  }
  return spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2);
}

using bakestate::Group;
using bakestate::TraceOrder;
using bakestate::VertexSetup;

// The vertices of one group as forEachGroup hands them out: a coherent group, or one vertex.
struct GroupVertices {
  uint32_t instance;
  uint32_t count;
  const uint32_t* vertices;  // count indices within the instance
};

// Step 2, the rays (setupVertex, traceGroup, forEachGroup). Each vertex gets its tangent frame G = [t b n]
// from its normal (sampling.h, tangentFrame), turned about n by an angle hashed from (seed, instance,
// vertex), which decorrelates neighbouring vertices' errors. The frame is built from Q^T n_world (bake.h,
// Frames), so a rigidly moved instance traces exactly the moved rays of the unmoved one. The rays are G d_k
// in world space, traced vertex by vertex as incoherent rtcOccluded1M streams. A vertex's rays go into the
// stream in the Morton order of their sample points in the unit square (HemisphereSamples::traceOrder), so
// that each SIMD packet Embree forms from 16 consecutive rays leaves one origin within a small cone of
// directions (for 1024 samples a dyadic square of 1/64 of the square, by the net property of the Sobol set
// exactly 16 points). Visibility is stored by position in traceOrder whatever the order traced (sortRays
// off: sample index order), so the coefficients are bit-identical either way (the speed-up: tools/bench.md).
// Optionally (coherent = true) vertices are baked in groups instead: within each instance they are sorted
// along a Morton curve of their mesh-space positions and cut into groups of kCoherentGroup that share one
// angle (Baker::create), and a group's rays are traced sample-major ([sample][vertex]) as coherent streams,
// so consecutive rays leave nearby points in nearly the same direction. Each vertex's estimate is as good as
// with its own angle (neighbours' errors are correlated instead).
//
// Ray origins are p + n * (originOffset * D + 2^-20 * max_i |p_i|), with D the world bounding-box diagonal
// of the vertex's own instance: relative to the object's size (not the scene's, so a small object on a huge
// ground plane keeps a small offset), plus 8 float ulps of the position's magnitude far from the origin.
// The origin also moves by the same distance along the tangent direction towards the centroids of the
// vertex's triangles (inwardDirections), off the planes of neighbouring faces through the vertex (box
// corners, split-normal creases, objects resting on a floor): rays along those planes are then decided
// robustly, not by rounding. An origin that lands behind a surface the vertex touches marks it in contact
// (bake.h, Contacts), one occlusion query per vertex.
VertexSetup setupVertex(const Baker::State& st, size_t instanceIndex, size_t v, double phi) {
  VertexSetup vs;
  const Instance& inst = st.scene->instances[instanceIndex];
  const Primitive& prim = st.scene->primitives[inst.primitive];
  const FrameTransforms& ft = st.frames[instanceIndex];
  // A flattened instance (a zero scale) has no normal transform and no rotation to the mesh frame.
  if (!ft.invertible) return vs;
  // A vertex of no triangle (the loader keeps only non-degenerate ones) is drawn nowhere: not baked, even
  // with a normal of its own.
  if (prim.normals.size() != prim.positions.size() || !st.onTriangle[inst.primitive][v]) return vs;
  vs.onTriangle = true;
  const Vec3f& pm = prim.positions[v];
  const Vec3f& nm = prim.normals[v];
  const Vec3d pw = inst.world.transformPoint({pm[0], pm[1], pm[2]});
  double nw[3];
  const double nmd[3] = {nm[0], nm[1], nm[2]};
  matVec(ft.normal, nmd, nw);
  if (!normalizeInPlace(nw)) return vs;

  // Tangent frame built in the rotation frame of the instance (step 2), turned by phi.
  double qt[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) qt[i][j] = ft.rotation[j][i];
  double nr[3];
  matVec(qt, nw, nr);
  if (!normalizeInPlace(nr)) return vs;
  double t[3], b[3];
  tangentFrame(nr, t, b);
  const double cp = std::cos(phi), sp = std::sin(phi);
  for (int i = 0; i < 3; ++i) {
    vs.g[i][0] = cp * t[i] + sp * b[i];
    vs.g[i][1] = -sp * t[i] + cp * b[i];
    vs.g[i][2] = nr[i];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      vs.fw[i][j] = ft.rotation[i][0] * vs.g[0][j] + ft.rotation[i][1] * vs.g[1][j] + ft.rotation[i][2] * vs.g[2][j];

  const double pmax = std::max({std::abs(pw[0]), std::abs(pw[1]), std::abs(pw[2])});
  const double offset = st.settings.originOffset * st.diagonals[instanceIndex] + kFloatOffset * pmax;
  const Vec3f& im = st.inward[inst.primitive][v];
  const Vec3d iw = inst.world.transformVector({im[0], im[1], im[2]});
  double in[3] = {iw[0], iw[1], iw[2]};
  if (!normalizeInPlace(in)) in[0] = in[1] = in[2] = 0.0;
  for (int i = 0; i < 3; ++i) vs.org[i] = float(pw[i] + (nw[i] + in[i]) * offset);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) vs.f[i][j] = float(vs.fw[i][j]);
  // Contacts: back from the origin along -n to the plane of the surface, and a quarter of the offset past it
  // (float rounding of the origin is at most 1/16 of it).
  const Ray back = rayFrom(vs.org[0], vs.org[1], vs.org[2], -nw[0], -nw[1], -nw[2], float(1.25 * offset));
  const uint32_t own[3] = {uint32_t(v), uint32_t(v), uint32_t(v)};
  vs.contact = st.tracer->behindSurface(back, int(instanceIndex), own);
  vs.valid = !vs.contact;
  return vs;
}

// Traces the rays of one group: occluded[slot * N + k] for the group's slot-th vertex and sample k.
// Coherent groups are traced sample-major, incoherent ones vertex-major; streams of kStreamSize rays; the
// samples in the given order (State::traceOrder, or State::plainOrder for Baker::traceOnly(true)).
uint64_t traceGroup(const Baker::State& st, const TraceOrder& to, const VertexSetup* setups, size_t count, std::vector<Ray>& rays,
                    std::vector<uint8_t>& occluded) {
  const size_t n = size_t(st.samples->count);
  const uint32_t* slot = to.slot;
  const float* dirs = to.directions;
  const bool sampleMajor = st.settings.coherent;
  uint32_t valid[kCoherentGroup];
  size_t nv = 0;
  for (size_t i = 0; i < count; ++i) {
    // (A witness's bake, trace.h: a vertex none of whose rays, about its normal f's third column, can reach the change
    // is not traced; the witness would answer its rays unoccluded.)
    const float n[3] = {setups[i].f[0][2], setups[i].f[1][2], setups[i].f[2][2]};
    if (setups[i].valid && st.tracer->mayMeet(setups[i].org, n)) valid[nv++] = uint32_t(i);
  }
  const size_t total = nv * n;
  occluded.assign(count * n, 0);
  assert(rays.size() == kStreamSize);  // with the constant fields set (Scratch)
  Ray* const rs = rays.data();
  uint64_t hits = 0;
  // Only what changes is written: Embree writes nothing but tfar (-inf when occluded), the rest is constant.
  const float tfar = rayLength(st.settings);
  auto setRay = [tfar](Ray& ray, const float org[3], const float f[3][3], const float* d) {
    ray.orgX = org[0];
    ray.orgY = org[1];
    ray.orgZ = org[2];
    ray.dirX = f[0][0] * d[0] + f[0][1] * d[1] + f[0][2] * d[2];
    ray.dirY = f[1][0] * d[0] + f[1][1] * d[1] + f[1][2] * d[2];
    ray.dirZ = f[2][0] * d[0] + f[2][1] * d[1] + f[2][2] * d[2];
    ray.tfar = tfar;
  };
  // (vi, k): the valid vertex and the position in the order of the next ray, advanced without divisions.
  size_t vi = 0, k = 0;
  for (size_t start = 0; start < total; start += kStreamSize) {
    const size_t m = std::min(kStreamSize, total - start);
    const size_t vi0 = vi, k0 = k;
    if (sampleMajor) {
      for (size_t j = 0; j < m; ++j) {
        const VertexSetup& vs = setups[valid[vi]];
        setRay(rs[j], vs.org, vs.f, dirs + 3 * k);
        if (++vi == nv) vi = 0, ++k;
      }
    } else {
      // Vertex-major: runs of one vertex's consecutive rays, its frame held in locals.
      for (size_t j = 0; j < m;) {
        const VertexSetup& vs = setups[valid[vi]];
        float org[3], f[3][3];
        std::copy(vs.org, vs.org + 3, org);
        for (int r = 0; r < 3; ++r) std::copy(vs.f[r], vs.f[r] + 3, f[r]);
        const size_t len = std::min(n - k, m - j);
        const float* d = dirs + 3 * k;
        for (size_t q = 0; q < len; ++q) setRay(rs[j + q], org, f, d + 3 * q);
        j += len;
        k += len;
        if (k == n) k = 0, ++vi;
      }
    }
    st.tracer->occluded(rs, m, sampleMajor);
    // Results stored by slot (the sample's position in samples->traceOrder), so the projection never
    // depends on the order traced.
    size_t rv = vi0, rk = k0;
    if (sampleMajor) {
      for (size_t j = 0; j < m; ++j) {
        const uint8_t o = Tracer::isOccluded(rs[j]) ? 1 : 0;
        occluded[valid[rv] * n + slot[rk]] = o;
        hits += o;
        if (++rv == nv) rv = 0, ++rk;
      }
    } else {
      for (size_t j = 0; j < m;) {
        uint8_t* occ = occluded.data() + valid[rv] * n;
        const size_t len = std::min(n - rk, m - j);
        for (size_t q = 0; q < len; ++q) {
          const uint8_t o = Tracer::isOccluded(rs[j + q]) ? 1 : 0;
          occ[slot[rk + q]] = o;
          hits += o;
        }
        j += len;
        rk += len;
        if (rk == n) rk = 0, ++rv;
      }
    }
  }
  return hits;
}

// The visible set as bits: bit (k & 63) of word k >> 6 is 1 - occ[k] (each occ[k] 0 or 1).
void visibleBits(const uint8_t* occ, size_t n, std::vector<uint64_t>& bits) {
  bits.resize((n + 63) / 64);
  for (size_t w = 0; w < bits.size(); ++w) {
    const size_t base = w * 64, end = std::min(n, base + 64);
    uint64_t m = 0;
    if (end - base == 64) {
      for (int b = 0; b < 8; ++b) {
        uint64_t x;  // 8 bytes of 0 or 1: the multiply moves byte i's bit to bit 56 + i, no carries
        std::memcpy(&x, occ + base + 8 * b, 8);
        m |= ((x * 0x0102040810204080ull) >> 56) << (8 * b);
      }
    } else {
      for (size_t k = base; k < end; ++k) m |= uint64_t(occ[k]) << (k - base);
    }
    bits[w] = ~m;  // the bits past n are ignored by SumTree::sum
  }
}

// Step 3, the projection (projectVertex; the table's transform in Baker::create). b_local -> optimal
// c_local = A_z^-1 b_local (double precision, A_z exact). The solve is linear, so it is folded into the
// table: for the optimal projection the rows are A_z^-1 (pi/N) Y(d_k), computed once, and the sum of step 1
// gives c_local directly (no solve per vertex; equal to solving each vertex's b_local up to rounding:
// tools/bench.md). Then the SH rotation M(G) takes the coefficients from the tangent frame to the output
// frame (sh.h, shRotate).
//
// Projects one vertex's visibility (by slot) into out[0 .. bands^2).
void projectVertex(const Baker::State& st, const VertexSetup& vs, const uint8_t* occ, std::vector<uint64_t>& bits, SumTree::Work& work,
                   float* out, bool world) {
  const int nc = shCount(st.settings.bands);
  visibleBits(occ, size_t(st.samples->count), bits);
  // c_local: the sum of the rows of the visible rays (sum_tree.h: a fully occluded vertex gives exact zeros
  // and an unoccluded one the exact total).
  double cl[kMaxCoefficients];
  st.sums.sum(bits.data(), cl, work);
  // Rotate from the tangent frame to the output frame.
  double co[kMaxCoefficients];
  shRotate(st.settings.bands, world ? vs.fw : vs.g, cl, co);
  for (int i = 0; i < nc; ++i) out[i] = float(co[i]);
}

// Per-thread buffers, reused from group to group. The stream's rays get their constant fields once.
struct Scratch {
  std::vector<Ray> rays;
  std::vector<uint8_t> occluded;
  std::vector<uint64_t> bits;
  SumTree::Work work;
  std::vector<uint8_t> bySample;  // one vertex's visibility by sample index, for the observer
  Scratch() : rays(kStreamSize) {
    for (size_t j = 0; j < rays.size(); ++j) {
      Ray& r = rays[j];
      r.tnear = 0.0f;
      r.time = 0.0f;
      r.mask = 0xffffffffu;
      r.id = static_cast<unsigned>(j);
      r.flags = 0;
    }
  }
};

// Runs fn(group vertices, setups, scratch) for every group, in parallel, with the settings' thread count:
// the coherent groups, or each vertex of `range` (the shard's, unless a bounce pass needs others).
template <class Fn>
void forEachGroup(const Baker::State& st, const VertexRange& range, Fn fn) {
  const size_t groupCount = st.settings.coherent ? st.groupCount : range.count;
  auto work = [&] {
    tbb::enumerable_thread_specific<Scratch> scratches;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, groupCount, 2), [&](const tbb::blocked_range<size_t>& r) {
      Scratch& scratch = scratches.local();
      VertexSetup setups[kCoherentGroup];
      for (size_t gi = r.begin(); gi != r.end(); ++gi) {
        if (st.tracer->settled()) break;  // (a witness's bake that has met the change: trace.h)
        GroupVertices g;
        uint32_t single, local = 0;
        if (st.settings.coherent) {
          const Group& cg = st.groups[gi];
          g = {cg.instance, cg.count, &st.order[cg.first]};
          local = cg.local;
        } else {
          // Vertex range.first + gi: its instance is the last whose first vertex is not past it (instances
          // without vertices share their first vertex with the next one).
          const size_t gv = range.first + gi;
          const size_t inst = size_t(std::upper_bound(st.firstVertex.begin(), st.firstVertex.end(), gv) - st.firstVertex.begin()) - 1;
          single = uint32_t(gv - st.firstVertex[inst]);
          g = {uint32_t(inst), 1, &single};
        }
        if (!st.bakes(g.instance)) continue;  // (not selected: none of its vertices is in range, fn has nothing to do)
        for (uint32_t i = 0; i < g.count; ++i) {
          const uint32_t v = g.vertices[i];
          // One angle per coherent group, one per vertex otherwise.
          const uint64_t key = st.settings.coherent ? hashCombine(g.instance, 0x8000000000000000ull | local) : hashCombine(g.instance, v);
          const double phi = 2.0 * kPi * hashToUnit(hashCombine(st.settings.seed, key));
          const size_t gv = st.firstVertex[g.instance] + v;
          if (gv >= range.first && gv < range.first + range.count && st.bakes(g.instance)) {
            setups[i] = setupVertex(st, g.instance, v, phi);
            setups[i].inRange = true;
          } else {
            setups[i] = VertexSetup();
          }
        }
        fn(g, setups, scratch);
      }
    });
  };
  if (st.settings.threads > 0) {
    tbb::task_arena arena(st.settings.threads);
    arena.execute(work);
  } else {
    work();
  }
}

}  // namespace

std::unique_ptr<Baker> Baker::create(const Scene& scene, const BakeSettings& given, std::string* error,
                                     const std::vector<uint8_t>* instances, const BakeTracing* tracing) {
  const BakeSettings settings = resolved(given);
  const std::string bad = settingsProblem(settings);
  if (!bad.empty()) {
    *error = bad;
    return nullptr;
  }
  std::unique_ptr<Baker> b(new Baker());
  b->state_ = std::make_unique<State>();
  State& st = *b->state_;
  st.scene = &scene;
  st.settings = settings;
  if (instances) st.only = *instances;
  if (tracing && tracing->tracer) {
    st.tracer = tracing->tracer;
  } else {
    st.ownTracer = Tracer::build(scene, settings.threads, error);
    if (!st.ownTracer) return nullptr;
    st.tracer = st.ownTracer.get();
  }
  st.probes = tracing && tracing->probes ? tracing->probes : st.tracer;
  st.burial = tracing ? tracing->burial : nullptr;
  st.samples = std::make_unique<HemisphereSamples>(settings.bands, settings.samples, settings.seed, settings.sampler);
  {
    const HemisphereSamples& hs = *st.samples;
    st.identity.resize(size_t(hs.count));
    st.positions.resize(size_t(hs.count));
    for (size_t k = 0; k < st.identity.size(); ++k) {
      st.identity[k] = uint32_t(k);
      st.positions[hs.traceOrder[k]] = uint32_t(k);
    }
    st.plainOrder = {st.positions.data(), hs.directions.data()};
    st.traceOrder = st.plainOrder;
    if (settings.sortRays) {
      st.sortedDirections.resize(hs.directions.size());
      for (size_t k = 0; k < hs.traceOrder.size(); ++k)
        for (int i = 0; i < 3; ++i) st.sortedDirections[3 * k + i] = hs.directions[3 * size_t(hs.traceOrder[k]) + i];
      st.traceOrder = {st.identity.data(), st.sortedDirections.data()};
    }
  }
  {
    const HemisphereProjector projector(settings.bands, settings.regularization);
    st.gramCondition = projector.condition;
    // The samples' table becomes the tree's rows: permuted in place into trace order (row p is sample
    // traceOrder[p]'s, by following the permutation's cycles), for the optimal projection transformed in
    // place, then taken over without a copy.
    HemisphereSamples& hs = *st.samples;
    const size_t nc = size_t(shCount(settings.bands)), n = size_t(hs.count);
    std::vector<double> rows = std::move(hs.table);
    hs.table.clear();
    {
      std::vector<bool> done(n, false);
      double first[kMaxCoefficients];
      for (size_t start = 0; start < n; ++start) {
        if (done[start]) continue;
        std::copy(&rows[start * nc], &rows[start * nc] + nc, first);
        size_t p = start;
        while (true) {
          done[p] = true;
          const size_t from = hs.traceOrder[p];
          if (from == start) {
            std::copy(first, first + nc, &rows[p * nc]);
            break;
          }
          std::copy(&rows[from * nc], &rows[from * nc] + nc, &rows[p * nc]);
          p = from;
        }
      }
    }
    if (settings.projection == Projection::Optimal) {
      double row[kMaxCoefficients];
      for (size_t p = 0; p < n; ++p) {
        std::copy(&rows[p * nc], &rows[p * nc] + nc, row);
        projector.optimal(row, &rows[p * nc]);
      }
    }
    st.sums = SumTree(std::move(rows), n, int(nc));
  }
  for (const Primitive& prim : scene.primitives) {
    // The albedo of the bounces, once per primitive where it is constant (albedo.h).
    const Material* m = prim.material >= 0 ? &scene.materials[size_t(prim.material)] : nullptr;
    const bool varies = settings.albedo.source != AlbedoSource::Constant &&
                        (!prim.colors.empty() || (m && (m->baseColorTexture.used() || m->metallicRoughnessTexture.used())));
    std::array<float, 3> rho{0, 0, 0};
    albedoAt(scene, settings.albedo, prim, SurfacePoint(), rho.data());
    st.albedo.push_back(rho);
    st.albedoVaries.push_back(varies ? 1 : 0);
    st.inward.push_back(inwardDirections(prim));
    std::vector<uint8_t> on(prim.positions.size(), 0);
    for (uint32_t v : prim.triangles) on[v] = 1;
    st.onTriangle.push_back(std::move(on));
  }

  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Primitive& prim = scene.primitives[inst.primitive];
    st.frames.push_back(frameTransforms(inst.world));
    st.diagonals.push_back(instanceBounds(scene, inst).diagonal());
    st.firstVertex.push_back(st.vertices);
    st.vertices += prim.positions.size();
    if (!settings.coherent) continue;
    // Coherent groups: the vertices in the Morton order of their mesh-space positions (so a rigidly moved
    // instance groups alike), ties broken by index, cut into groups of kCoherentGroup.
    const size_t base = st.order.size();
    const uint32_t nv = uint32_t(prim.positions.size());
    Bounds mb;
    for (const Vec3f& p : prim.positions)
      for (int c = 0; c < 3; ++c) {
        mb.lo[c] = std::min(mb.lo[c], double(p[c]));
        mb.hi[c] = std::max(mb.hi[c], double(p[c]));
      }
    std::vector<std::pair<uint32_t, uint32_t>> keys(nv);
    for (uint32_t v = 0; v < nv; ++v) keys[v] = {morton3(prim.positions[v], mb), v};
    std::sort(keys.begin(), keys.end());
    for (uint32_t v = 0; v < nv; ++v) st.order.push_back(keys[v].second);
    for (uint32_t start = 0; start < nv; start += uint32_t(kCoherentGroup))
      st.groups.push_back(
          {uint32_t(i), uint32_t(base + start), uint32_t(std::min<size_t>(kCoherentGroup, nv - start)), uint32_t(start / kCoherentGroup)});
  }
  st.range = shardRange(st.vertices, settings.shard, settings.shards);
  // Groups with no vertex in the shard are dropped; a group's vertices are never split by it, so a vertex's
  // rays (and coefficients) do not depend on the shard.
  std::vector<Group> kept;
  for (const Group& g : st.groups)
    for (uint32_t i = 0; i < g.count; ++i) {
      const size_t gv = st.firstVertex[g.instance] + st.order[g.first + i];
      if (gv >= st.range.first && gv < st.range.first + st.range.count) {
        kept.push_back(g);
        break;
      }
    }
  st.groups.swap(kept);
  st.groupCount = settings.coherent ? st.groups.size() : st.range.count;
  return b;
}

Baker::~Baker() = default;

void bakestate::forEachVertex(const Baker::State& st, const VertexRange& range,
                              const std::function<void(size_t v, const VertexSetup& setup)>& fn) {
  assert(!st.settings.coherent || (range.first == st.range.first && range.count == st.range.count));
  forEachGroup(st, range, [&](const GroupVertices& g, const VertexSetup* setups, Scratch&) {
    for (uint32_t i = 0; i < g.count; ++i)
      if (setups[i].inRange) fn(st.firstVertex[g.instance] + g.vertices[i], setups[i]);
  });
}

std::vector<size_t> bakestate::directPass(const Baker::State& st, const VertexRange& range, bool world, float* out, BakeProgress* progress,
                                          const VisibilityObserver* observer, std::vector<uint64_t>* occludedBits, uint8_t* flags) {
  const int nc = shCount(st.settings.bands);
  const size_t n = size_t(st.samples->count);
  std::vector<std::atomic<size_t>> unbakeable(st.scene->instances.size());
  forEachGroup(st, range, [&](const GroupVertices& g, const VertexSetup* setups, Scratch& sc) {
    traceGroup(st, st.traceOrder, setups, g.count, sc.rays, sc.occluded);
    size_t failed = 0;
    size_t done = 0;
    for (uint32_t i = 0; i < g.count; ++i) {
      if (!setups[i].inRange) continue;
      ++done;
      const size_t v = g.vertices[i];
      float* dst = out + (st.firstVertex[g.instance] + v - range.first) * nc;
      const size_t gv = st.firstVertex[g.instance] + v;
      const bool inShard = gv >= st.range.first && gv < st.range.first + st.range.count;  // (a bounce bake's direct pass: all)
      if (!setups[i].valid) {
        std::fill(dst, dst + nc, 0.0f);
        if (inShard && !setups[i].contact) {
          ++failed;
          if (flags) flags[gv - st.range.first] |= kVertexUnbakeable;
        }
        continue;
      }
      const uint8_t* occ = &sc.occluded[i * n];
      projectVertex(st, setups[i], occ, sc.bits, sc.work, dst, world);
      if (occludedBits) {  // by slot, for the bounce passes (the complement of the visible bits)
        uint64_t* w = occludedBits->data() + (gv - range.first) * ((n + 63) / 64);
        for (size_t k = 0; k < n; ++k)
          if (occ[k]) w[k >> 6] |= uint64_t(1) << (k & 63);
      }
      if (observer && inShard) {
        sc.bySample.resize(n);
        for (size_t k = 0; k < n; ++k) sc.bySample[k] = occ[st.positions[k]];
        (*observer)(gv, st.settings.frame == Frame::World ? setups[i].fw : setups[i].g, sc.bySample.data());
      }
    }
    if (failed) unbakeable[g.instance] += failed;
    if (progress) progress->raysDone += uint64_t(done) * n;
  });
  return std::vector<size_t>(unbakeable.begin(), unbakeable.end());
}

void Baker::run(BakeResult* result, BakeProgress* progress, const VisibilityObserver* observer) const {
  const State& st = *state_;
  const int nc = shCount(st.settings.bands);
  *result = BakeResult();
  result->bands = st.settings.bands;
  result->coefficientCount = nc;
  for (size_t i = 0; i < st.scene->instances.size(); ++i) {
    const Instance& inst = st.scene->instances[i];
    const Primitive& prim = st.scene->primitives[inst.primitive];
    result->instances.push_back({inst.node, prim.mesh, prim.primitive, st.firstVertex[i], prim.positions.size()});
  }
  result->shard = st.range;
  result->vertices = st.range.count;
  result->rays = uint64_t(st.range.count) * raysPerVertex(st.settings);
  result->traceMemoryBytes = st.tracer->memoryBytes();
  result->gramCondition = st.gramCondition;
  if (progress) {
    size_t traced = st.range.count;  // the vertices traced: the range's, of the selected instances
    if (!st.only.empty())
      for (size_t i = 0; i < st.scene->instances.size(); ++i)
        if (!st.only[i]) traced -= result->instances[i].vertexCount;  // (selections come with whole-scene ranges)
    progress->raysDone = 0;
    progress->raysTotal = uint64_t(traced) * uint64_t(st.settings.samples);
    progress->pass = 0;
    progress->passes = 1 + st.settings.bounces;
  }
  if (st.settings.bounces > 0) {
    runWithBounces(st, result, progress, observer);
    return;
  }
  result->coefficients.assign(st.range.count * nc, 0.0f);
  float* values = result->coefficients.data();
  result->vertexFlags.assign(st.range.count, 0);
  result->setUnbakeable(bakestate::directPass(st, st.range, st.settings.frame == Frame::World, values, progress, observer, nullptr,
                                              result->vertexFlags.data()));
  if (st.settings.fit == Fit::Filled) {
    if (st.burial)
      result->burial.assign(st.burial->begin() + std::ptrdiff_t(st.range.first),
                            st.burial->begin() + std::ptrdiff_t(st.range.first + st.range.count));
    else
      result->burial = bakestate::buriedVertices(st, st.range, values, size_t(nc));
    result->setFilled(bakestate::fillBuried(st, st.range, result->burial, nullptr, 1, values, result->vertexFlags.data()));
  }
}

void Baker::keepGatherSource() { state_->keepGatherSource = true; }

uint64_t Baker::traceOnly(bool plainOrder) const {
  const State& st = *state_;
  const TraceOrder& order = plainOrder ? st.plainOrder : st.traceOrder;
  std::atomic<uint64_t> hits{0};
  forEachGroup(st, st.range, [&](const GroupVertices& g, const VertexSetup* setups, Scratch& sc) {
    hits += traceGroup(st, order, setups, g.count, sc.rays, sc.occluded);
  });
  return hits;
}

void BakeResult::setUnbakeable(const std::vector<size_t>& perInstance) {
  instanceUnbakeable = perInstance;
  unbakeableVertices = 0;
  for (size_t n : perInstance) unbakeableVertices += n;
}

void BakeResult::setFilled(const std::vector<size_t>& perInstance) {
  instanceFilled = perInstance;
  filledVertices = 0;
  for (size_t n : perInstance) filledVertices += n;
}

bool bake(const Scene& scene, const BakeSettings& given, BakeResult* result, std::string* error, BakeProgress* progress,
          const VisibilityObserver* observer, const std::vector<uint8_t>* instances, const BakeTracing* tracing) {
  const BakeSettings settings = resolved(given);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> warnings;
  std::string bad = settingsProblem(settings);
  if (bad.empty()) bad = lightmapSceneProblem(scene, settings, &warnings);  // before the vertices' bake
  if (bad.empty() && instances && instances->size() != scene.instances.size()) bad = "the instance selection does not match the scene";
  if (bad.empty() && instances && settings.shards > 1) bad = "an instance selection bakes the whole scene, not a shard";
  if (bad.empty() && instances && settings.bounces > 0 && std::count(instances->begin(), instances->end(), 0) > 0)
    bad = "a bake with bounces bakes every instance";
  if (bad.empty() && tracing && tracing->burial && tracing->burial->size() != scene.vertexCount())
    bad = "the given burial does not match the scene";
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  // One tracer for the vertices, the fit's points and the lightmaps' texels (the caller's, or one built here).
  BakeTracing traced = tracing ? *tracing : BakeTracing();
  std::unique_ptr<Tracer> own;
  if (!traced.tracer) {
    own = Tracer::build(scene, settings.threads, error);
    if (!own) return false;
    traced.tracer = own.get();
  }
  if (settings.fit == Fit::LeastSquares && !observer) {
    BakeResult passes;  // with bounces: the vertex passes the fit's points gather from (vertex_fit.h)
    if (settings.bounces > 0) {
      const BakeTracing plain{traced.tracer, nullptr, nullptr};
      std::unique_ptr<Baker> baker = Baker::create(scene, settings, error, nullptr, &plain);
      if (!baker) return false;
      baker->run(&passes, progress, nullptr);
    }
    if (!bakeLeastSquares(scene, settings, result, error, progress, settings.bounces > 0 ? &passes : nullptr, instances, traced.tracer))
      return false;
  } else {
    std::unique_ptr<Baker> baker = Baker::create(scene, settings, error, instances, &traced);
    if (!baker) return false;
    baker->run(result, progress, observer);
  }
  if (settings.lightmap.width > 0) {
    if (!bakeLightmaps(scene, settings, &result->lightmaps, &result->texelRays, error, progress, result->channels, &result->gatherSource,
                       instances, traced.tracer)) {
      *result = BakeResult();
      return false;
    }
    result->rays += result->texelRays;
  }
  result->gatherSource = std::vector<float>();  // (only the lightmaps' gather and a probe bake use it)
  result->warnings = warnings;
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

void appendBakeWarnings(const BakeResult& result, std::vector<std::string>* warnings) {
  warnings->insert(warnings->end(), result.warnings.begin(), result.warnings.end());
  if (result.unbakeableVertices)
    warnings->push_back(std::to_string(result.unbakeableVertices) +
                        " vertex(es) on no non-degenerate triangle, without a usable normal or under a singular transform: zero transfer");
}

VertexRange shardRange(size_t vertices, int shard, int shards) {
  if (shards < 1 || shard < 0 || shard >= shards) return {0, 0};
  // floor(i V / n) = i q + floor(i r / n) with V = q n + r: no overflow.
  const size_t n = size_t(shards), q = vertices / n, r = vertices % n;
  auto cut = [&](int i) { return size_t(i) * q + (size_t(i) * r) / n; };
  const size_t lo = cut(shard), hi = cut(shard + 1);
  return {lo, hi - lo};
}

}  // namespace prt
