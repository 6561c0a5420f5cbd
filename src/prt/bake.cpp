// bake.cpp - see bake.h.
#include "prt/bake.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "prt/hemisphere.h"
#include "prt/sampling.h"
#include "prt/sh.h"
#include "prt/trace.h"

namespace prt {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr size_t kStreamSize = 1024;   // rays per rtcOccluded1M call
constexpr size_t kVertexBlock = 32;    // vertices per parallel task
constexpr double kFloatOffset = 1.0 / (1 << 20);  // 8 float ulps of the position's magnitude
}  // namespace

const char* toString(Projection p) { return p == Projection::Optimal ? "optimal" : "standard"; }
const char* toString(Frame f) { return f == Frame::Mesh ? "mesh" : "world"; }

std::string validateSettings(const BakeSettings& s) {
  if (s.bands < 1 || s.bands > kMaxBands) return "bands must be between 1 and " + std::to_string(kMaxBands);
  if (s.samples < 1 || s.samples > kMaxSamples) return "samples must be between 1 and " + std::to_string(kMaxSamples);
  if (s.threads < 0) return "threads must be 0 (all cores) or more";
  if (!(s.originOffset >= 0.0) || !std::isfinite(s.originOffset)) return "origin offset must be finite and >= 0";
  if (s.shards < 1 || s.shard < 0 || s.shard >= s.shards) return "shard must be I/N with 0 <= I < N";
  return {};
}

HemisphereSamples::HemisphereSamples(int bandCount, int sampleCount, uint64_t seed)
    : bands(bandCount), count(sampleCount) {
  const int nc = shCount(bands);
  const std::vector<double> uv = scrambledSobol2D(static_cast<uint32_t>(count), seed);
  directions.resize(3 * size_t(count));
  table.resize(size_t(count) * nc);
  total.assign(nc, 0.0);
  const double w = kPi / count;
  double y[kMaxCoefficients];
  for (int k = 0; k < count; ++k) {
    double d[3];
    cosineHemisphere(uv[2 * size_t(k)], uv[2 * size_t(k) + 1], d);
    for (int i = 0; i < 3; ++i) directions[3 * size_t(k) + i] = float(d[i]);
    shEvaluate(bands, d[0], d[1], d[2], y);
    for (int i = 0; i < nc; ++i) table[size_t(k) * nc + i] = w * y[i];
  }
  // The total in sample order, so it is the same sum a vertex with no occluded ray would compute.
  for (int k = 0; k < count; ++k)
    for (int i = 0; i < nc; ++i) total[i] += table[size_t(k) * nc + i];
}

namespace {

void matVec(const double m[3][3], const double v[3], double out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
}

bool normalize(double v[3]) {
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(len > 0.0) || !std::isfinite(len)) return false;
  v[0] /= len;
  v[1] /= len;
  v[2] /= len;
  return true;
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
      if (!normalize(d)) continue;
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
    if (normalize(d)) out[v] = {float(d[0]), float(d[1]), float(d[2])};
  }
  return out;
}

// Everything one vertex needs, and the scratch space one task reuses.
struct Worker {
  const Scene& scene;
  const BakeSettings& s;
  const HemisphereSamples& samples;
  const HemisphereProjector* projector;  // null for the standard projection
  const Tracer& tracer;
  const std::vector<double>& instanceDiagonal;
  const std::vector<std::vector<Vec3f>>& inward;  // per primitive
  std::vector<Ray> rays;
  std::vector<uint8_t> occluded;

  // Bakes one vertex into out[0 .. bands^2). Returns false if the vertex cannot be baked.
  bool vertex(size_t instanceIndex, const FrameTransforms& ft, size_t v, float* out) {
    const int nc = shCount(s.bands);
    const Instance& inst = scene.instances[instanceIndex];
    const Primitive& prim = scene.primitives[inst.primitive];
    std::fill(out, out + nc, 0.0f);
    if (prim.normals.size() != prim.positions.size()) return false;
    const Vec3f& pm = prim.positions[v];
    const Vec3f& nm = prim.normals[v];
    const Vec3d pw = inst.world.transformPoint({pm[0], pm[1], pm[2]});
    double nw[3];
    const double nmd[3] = {nm[0], nm[1], nm[2]};
    matVec(ft.normal, nmd, nw);
    if (!normalize(nw)) return false;

    // Tangent frame built in the rotation frame of the instance (bake.h), turned by the hashed angle.
    double qt[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) qt[i][j] = ft.rotation[j][i];
    double nr[3];
    matVec(qt, nw, nr);
    if (!normalize(nr)) return false;
    double t[3], b[3];
    tangentFrame(nr, t, b);
    const double phi = 2.0 * kPi * hashToUnit(hashCombine(s.seed, hashCombine(instanceIndex, v)));
    const double cp = std::cos(phi), sp = std::sin(phi);
    double g[3][3];  // columns t', b', n in mesh-rotation coordinates
    for (int i = 0; i < 3; ++i) {
      g[i][0] = cp * t[i] + sp * b[i];
      g[i][1] = -sp * t[i] + cp * b[i];
      g[i][2] = nr[i];
    }
    double fw[3][3];  // world frame: Q G
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        fw[i][j] = ft.rotation[i][0] * g[0][j] + ft.rotation[i][1] * g[1][j] + ft.rotation[i][2] * g[2][j];

    const double pmax = std::max({std::abs(pw[0]), std::abs(pw[1]), std::abs(pw[2])});
    const double offset = s.originOffset * instanceDiagonal[instanceIndex] + kFloatOffset * pmax;
    const Vec3f& im = inward[inst.primitive][v];
    const Vec3d iw = inst.world.transformVector({im[0], im[1], im[2]});
    double in[3] = {iw[0], iw[1], iw[2]};
    if (!normalize(in)) in[0] = in[1] = in[2] = 0.0;
    const float ox = float(pw[0] + (nw[0] + in[0]) * offset), oy = float(pw[1] + (nw[1] + in[1]) * offset),
                oz = float(pw[2] + (nw[2] + in[2]) * offset);
    float f[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) f[i][j] = float(fw[i][j]);

    // Trace in streams; remember which rays were occluded.
    const size_t n = size_t(samples.count);
    occluded.resize(n);
    size_t occludedCount = 0;
    for (size_t start = 0; start < n; start += kStreamSize) {
      const size_t m = std::min(kStreamSize, n - start);
      rays.resize(m);
      for (size_t k = 0; k < m; ++k) {
        const float* d = &samples.directions[3 * (start + k)];
        Ray& r = rays[k];
        r.orgX = ox;
        r.orgY = oy;
        r.orgZ = oz;
        r.tnear = 0.0f;
        r.dirX = f[0][0] * d[0] + f[0][1] * d[1] + f[0][2] * d[2];
        r.dirY = f[1][0] * d[0] + f[1][1] * d[1] + f[1][2] * d[2];
        r.dirZ = f[2][0] * d[0] + f[2][1] * d[1] + f[2][2] * d[2];
        r.time = 0.0f;
        r.tfar = std::numeric_limits<float>::infinity();
        r.mask = 0xffffffffu;
        r.id = static_cast<unsigned>(k);
        r.flags = 0;
      }
      tracer.occluded(rays.data(), m);
      for (size_t k = 0; k < m; ++k) {
        const uint8_t o = Tracer::isOccluded(rays[k]) ? 1 : 0;
        occluded[start + k] = o;
        occludedCount += o;
      }
    }

    // b_local: sum the table rows of the visible rays, or subtract the occluded ones from the total,
    // whichever is fewer. Either way a fully occluded vertex gives exact zeros and an unoccluded one the
    // exact total.
    double bl[kMaxCoefficients] = {};
    const double* table = samples.table.data();
    if (occludedCount * 2 <= n) {
      for (int i = 0; i < nc; ++i) bl[i] = samples.total[i];
      for (size_t k = 0; k < n; ++k)
        if (occluded[k])
          for (int i = 0; i < nc; ++i) bl[i] -= table[k * nc + i];
    } else {
      for (size_t k = 0; k < n; ++k)
        if (!occluded[k])
          for (int i = 0; i < nc; ++i) bl[i] += table[k * nc + i];
    }

    double cl[kMaxCoefficients];
    if (projector)
      projector->optimal(bl, cl);
    else
      std::copy(bl, bl + nc, cl);

    // Rotate from the tangent frame to the output frame.
    double rot[3][3];
    if (s.frame == Frame::World) {
      std::copy(&fw[0][0], &fw[0][0] + 9, &rot[0][0]);
    } else {
      std::copy(&g[0][0], &g[0][0] + 9, &rot[0][0]);
    }
    const ShRotation m(s.bands, rot);
    double co[kMaxCoefficients];
    m.apply(cl, co);
    for (int i = 0; i < nc; ++i) out[i] = float(co[i]);
    return true;
  }
};

}  // namespace

bool bake(const Scene& scene, const BakeSettings& settings, BakeResult* result, std::string* error,
          BakeProgress* progress) {
  const std::string bad = validateSettings(settings);
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int nc = shCount(settings.bands);

  *result = BakeResult();
  result->bands = settings.bands;
  result->coefficientCount = nc;
  std::vector<size_t> firstVertex(scene.instances.size());
  size_t total = 0;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Instance& inst = scene.instances[i];
    const Primitive& prim = scene.primitives[inst.primitive];
    firstVertex[i] = total;
    result->instances.push_back({inst.node, prim.mesh, prim.primitive, total, prim.positions.size()});
    total += prim.positions.size();
  }
  const VertexRange range = shardRange(total, settings.shard, settings.shards);
  result->shard = range;
  result->vertices = range.count;
  result->coefficients.assign(range.count * nc, 0.0f);
  result->rays = uint64_t(range.count) * uint64_t(settings.samples);
  if (progress) {
    progress->raysDone = 0;
    progress->raysTotal = result->rays;
  }

  std::unique_ptr<Tracer> tracer = Tracer::build(scene, settings.threads, error);
  if (!tracer) return false;
  result->traceMemoryBytes = tracer->memoryBytes();

  const HemisphereSamples samples(settings.bands, settings.samples, settings.seed);
  std::unique_ptr<HemisphereProjector> projector;
  projector = std::make_unique<HemisphereProjector>(settings.bands);
  result->gramCondition = projector->condition;
  if (settings.projection == Projection::Standard) projector.reset();

  std::vector<FrameTransforms> frames;
  for (const Instance& inst : scene.instances) frames.push_back(frameTransforms(inst.world));
  std::vector<double> diagonals;
  for (const Instance& inst : scene.instances) {
    diagonals.push_back(instanceBounds(scene, inst).diagonal());
  }

  std::vector<std::vector<Vec3f>> inward;
  for (const Primitive& prim : scene.primitives) inward.push_back(inwardDirections(prim));

  // Flat list of (instance, vertex) work in output order, processed in blocks.
  std::vector<size_t> instanceOfVertex(total);
  for (size_t i = 0; i < scene.instances.size(); ++i)
    std::fill(instanceOfVertex.begin() + firstVertex[i], instanceOfVertex.begin() + firstVertex[i] + result->instances[i].vertexCount, i);

  std::atomic<size_t> unbakeable{0};
  auto work = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(range.first, range.first + range.count, kVertexBlock),
                      [&](const tbb::blocked_range<size_t>& r) {
      Worker w{scene, settings, samples, projector.get(), *tracer, diagonals, inward, {}, {}};
      size_t failed = 0;
      for (size_t gv = r.begin(); gv != r.end(); ++gv) {
        const size_t inst = instanceOfVertex[gv];
        if (!w.vertex(inst, frames[inst], gv - firstVertex[inst], &result->coefficients[(gv - range.first) * nc])) ++failed;
      }
      unbakeable += failed;
      if (progress) progress->raysDone += uint64_t(r.size()) * uint64_t(settings.samples);
    });
  };
  if (settings.threads > 0) {
    tbb::task_arena arena(settings.threads);
    arena.execute(work);
  } else {
    work();
  }
  result->unbakeableVertices = unbakeable;
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace prt
