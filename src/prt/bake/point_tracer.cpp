// point_tracer.cpp - see point_tracer.h.
#include "prt/bake/point_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "prt/bake/albedo.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "prt/scene/normal_map.h"

namespace prt {

PointTracer::PointTracer(const Scene& sc, const BakeSettings& settings, const Tracer& t, const HemisphereSamples& samples, size_t i,
                         const std::vector<uint8_t>& mirrored)
    : scene(sc), s(settings), tracer(t), hs(samples), instance(i), mirror(mirrored) {
  const Instance& inst = scene.instances[i];
  const Primitive& prim = scene.primitives[size_t(inst.primitive)];
  ft = frameTransforms(inst.world);
  pw.resize(prim.positions.size());
  nw.resize(prim.positions.size());
  for (size_t v = 0; v < prim.positions.size(); ++v) {
    pw[v] = inst.world.transformPoint(Vec3d(prim.positions[v]));
    const Vec3d nm = v < prim.normals.size() ? Vec3d(prim.normals[v]) : Vec3d(0, 0, 0);
    for (int k = 0; k < 3; ++k) nw[v][k] = ft.normal[k][0] * nm[0] + ft.normal[k][1] * nm[1] + ft.normal[k][2] * nm[2];
  }
  diag = instanceBounds(scene, inst).diagonal();
}

bool PointTracer::setup(uint32_t tri, const std::array<double, 3>& w, uint64_t j, PointSetup* ps) const {
  const Primitive& prim = scene.primitives[size_t(scene.instances[instance].primitive)];
  const uint32_t* t3 = &prim.triangles[3 * size_t(tri)];
  const Vec3d p = w[0] * pw[t3[0]] + w[1] * pw[t3[1]] + w[2] * pw[t3[2]];
  for (int a = 0; a < 3; ++a) ps->nrm[a] = w[0] * nw[t3[0]][a] + w[1] * nw[t3[1]][a] + w[2] * nw[t3[2]][a];
  if (!normalizeInPlace(ps->nrm)) return false;
  for (int a = 0; a < 3; ++a) ps->surface[a] = ps->nrm[a];
  double local[3];
  ps->mapped = normalMaps && mappedNormal(scene, prim, tri, w, local);
  if (ps->mapped) {  // the normal map's normal, to world space as the vertex normals are
    for (int k = 0; k < 3; ++k) ps->nrm[k] = ft.normal[k][0] * local[0] + ft.normal[k][1] * local[1] + ft.normal[k][2] * local[2];
    if (!normalizeInPlace(ps->nrm)) return false;
  }
  const double* nrm = ps->nrm;
  double* nr = ps->nr;
  for (int k = 0; k < 3; ++k) nr[k] = ft.rotation[0][k] * nrm[0] + ft.rotation[1][k] * nrm[1] + ft.rotation[2][k] * nrm[2];
  if (!normalizeInPlace(nr)) return false;
  double t[3], b[3];
  tangentFrame(nr, t, b);
  const double phi = 2.0 * kPi * hashToUnit(hashCombine(s.seed, hashCombine(instance, 0x4000000000000000ull | j)));
  const double cp = std::cos(phi), sn = std::sin(phi);
  for (int k = 0; k < 3; ++k) {
    ps->g[k][0] = cp * t[k] + sn * b[k];
    ps->g[k][1] = -sn * t[k] + cp * b[k];
    ps->g[k][2] = nr[k];
  }
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c)
      ps->fw[a][c] = ft.rotation[a][0] * ps->g[0][c] + ft.rotation[a][1] * ps->g[1][c] + ft.rotation[a][2] * ps->g[2][c];
  const double pmax = std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
  const double offset = s.originOffset * diag + pmax / double(1 << 20);
  const double* up = ps->surface;
  for (int a = 0; a < 3; ++a) {
    ps->org[a] = float(p[a] + up[a] * offset);
    ps->orgBelow[a] = float(p[a] - up[a] * offset);
  }
  // In contact (bake.h, Contacts).
  const Ray toSurface = rayFrom(ps->org[0], ps->org[1], ps->org[2], -up[0], -up[1], -up[2], float(1.25 * offset));
  ps->contact = tracer.behindSurface(toSurface, int(instance), t3);
  return true;
}

Ray PointTracer::ray(const PointSetup& ps, size_t k) const {
  const float* d = &hs.directions[3 * k];
  float dir[3];
  for (int a = 0; a < 3; ++a) dir[a] = float(ps.fw[a][0] * d[0] + ps.fw[a][1] * d[1] + ps.fw[a][2] * d[2]);
  const float* o = ps.mapped && below(ps, dir) ? ps.orgBelow : ps.org;
  return rayFrom(o[0], o[1], o[2], dir[0], dir[1], dir[2], rayLength(s), unsigned(k));
}

bool PointTracer::below(const PointSetup& ps, const float* d) {
  return double(d[0]) * ps.surface[0] + double(d[1]) * ps.surface[1] + double(d[2]) * ps.surface[2] < 0.0;
}

bool PointTracer::mostlyBackFaces(const PointSetup& ps, const std::vector<Ray>& rays, const std::vector<Tracer::Hit>& hits) const {
  size_t back = 0, counted = 0;
  for (size_t k = 0; k < hits.size(); ++k) {
    const float d[3] = {rays[k].dirX, rays[k].dirY, rays[k].dirZ};
    if (ps.mapped && below(ps, d)) continue;  // through the point's own surface: its inside, if it has one
    ++counted;
    if (hits[k].instance >= 0 && backFace(hits[k].ng, d, mirror[size_t(hits[k].instance)])) ++back;
  }
  return back * 4 > counted;
}

bool PointTracer::buried(uint32_t tri, const std::array<double, 3>& w, uint64_t j) const {
  if (tracer.settled()) return false;  // (a witness's bake that has met the change: trace.h)
  PointSetup ps;
  if (!setup(tri, w, j, &ps)) return false;
  if (ps.contact) return true;
  const size_t n = std::min(size_t(hs.count), kProbeRays);
  std::vector<Ray> rays(n);
  for (size_t k = 0; k < n; ++k) rays[k] = ray(ps, k);
  std::vector<Tracer::Hit> hits(n);
  tracer.intersect(rays.data(), n, hits.data());
  return mostlyBackFaces(ps, rays, hits);
}

bool PointTracer::trace(uint32_t tri, const std::array<double, 3>& w, uint64_t j, float* out, double* normal) const {
  const size_t n = size_t(hs.count);
  const int nc = shCount(s.bands);
  PointSetup ps;
  if (tracer.settled() || !setup(tri, w, j, &ps) || ps.contact) return false;
  const double* nrm = ps.nrm;
  const double* nr = ps.nr;
  std::vector<Ray> rays(n);
  for (size_t k = 0; k < n; ++k) rays[k] = ray(ps, k);
  std::vector<Tracer::Hit> hits(n);
  tracer.intersect(rays.data(), n, hits.data());
  if (mostlyBackFaces(ps, rays, hits)) return false;
  double local[kMaxCoefficients] = {};
  for (size_t k = 0; k < n; ++k)
    if (hits[k].instance < 0)
      for (int i = 0; i < nc; ++i) local[i] += hs.table[k * size_t(nc) + size_t(i)];
  double o[kMaxCoefficients];
  shRotate(s.bands, s.frame == Frame::World ? ps.fw : ps.g, local, o);
  for (int i = 0; i < nc; ++i) out[i] = float(o[i]);
  if (bounce) {
    std::vector<double> acc(size_t(bounce->channels) * size_t(nc), 0.0);
    gather(rays, hits, acc.data());
    double q[3][3];  // world to the bake's frame: Q^T for the mesh frame (bake.h, Frames)
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) q[a][c] = s.frame == Frame::World ? (a == c ? 1.0 : 0.0) : ft.rotation[c][a];
    for (int ch = bounce->channels - 1; ch >= 0; --ch) {
      double in[kMaxCoefficients], gb[kMaxCoefficients];
      for (int i = 0; i < nc; ++i) in[i] = acc[size_t(ch) * size_t(nc) + size_t(i)] / double(n);
      shRotate(s.bands, q, in, gb);
      for (int i = 0; i < nc; ++i) out[size_t(ch) * size_t(nc) + size_t(i)] = float(o[i] + gb[i]);
    }
  }
  if (normal)
    for (int k = 0; k < 3; ++k) normal[k] = s.frame == Frame::World ? nrm[k] : nr[k];
  return true;
}

void PointTracer::gather(const std::vector<Ray>& rays, const std::vector<Tracer::Hit>& hits, double* acc) const {
  const int nc = shCount(s.bands), channels = bounce->channels;
  for (size_t k = 0; k < hits.size(); ++k) {
    const Tracer::Hit& h = hits[k];
    if (h.instance < 0) continue;
    const float d[3] = {rays[k].dirX, rays[k].dirY, rays[k].dirZ};
    if (frontFace(h.ng, d, mirror[size_t(h.instance)])) {
      const Primitive& prim = scene.primitives[size_t(scene.instances[size_t(h.instance)].primitive)];
      float rho[3];
      albedoAt(scene, s.albedo, prim, surfacePoint(prim, h.triangle, h.u, h.v), rho);
      const uint32_t* tri = &prim.triangles[3 * size_t(h.triangle)];
      const double bw[3] = {1.0 - double(h.u) - double(h.v), h.u, h.v};
      const size_t first = bounce->firstVertex[size_t(h.instance)], stride = size_t(channels) * size_t(nc);
      for (int ch = 0; ch < channels; ++ch)
        for (int i = 0; i < nc; ++i) {
          double at = 0.0;
          for (int v = 0; v < 3; ++v) at += bw[v] * (*bounce->sum)[(first + tri[v]) * stride + size_t(ch) * size_t(nc) + size_t(i)];
          acc[size_t(ch) * size_t(nc) + size_t(i)] += rho[channels == 3 ? ch : 0] * at;
        }
    }
  }
}

// Per instance, whether its node mirrors (FrameTransforms::mirrored).
std::vector<uint8_t> mirroredInstances(const Scene& scene) {
  std::vector<uint8_t> out;
  for (const Instance& inst : scene.instances) out.push_back(frameTransforms(inst.world).mirrored ? 1 : 0);
  return out;
}

}  // namespace prt
