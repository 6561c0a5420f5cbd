// normal_map.cpp - see normal_map.h.
#include "prt/scene/normal_map.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "prt/math/sampling.h"

namespace prt {

namespace {

// v minus its component along the unit vector n, normalised; false when nothing is left.
bool projectOnPlane(const double n[3], const Vec3d& v, double out[3]) {
  const double d = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
  for (int a = 0; a < 3; ++a) out[a] = v[a] - d * n[a];
  return normalizeInPlace(out);
}

// The angle of triangle corner p0 between the edges to p1 and p2.
double cornerAngle(const Vec3d& p0, const Vec3d& p1, const Vec3d& p2) {
  const Vec3d a = p1 - p0, b = p2 - p0;
  const double la = std::sqrt(glm::dot(a, a)), lb = std::sqrt(glm::dot(b, b));
  if (!(la > 0) || !(lb > 0)) return 0.0;
  return std::acos(std::min(1.0, std::max(-1.0, glm::dot(a, b) / (la * lb))));
}

}  // namespace

void generateTangents(Primitive& prim, int uvSet) {
  const std::vector<Vec2f>& uv = prim.texcoords[uvSet];
  const size_t nv = prim.positions.size(), nt = prim.triangles.size() / 3;
  // Per vertex and UV orientation (0: positive, 1: negative), the angle-weighted sums of dP/du and dP/dv.
  std::vector<Vec3d> sumT(2 * nv, Vec3d(0, 0, 0)), sumB(2 * nv, Vec3d(0, 0, 0));
  std::vector<uint8_t> orientation(nt, 0);
  for (size_t t = 0; t < nt; ++t) {
    const uint32_t* v = &prim.triangles[3 * t];
    const Vec3d p0(prim.positions[v[0]]), p1(prim.positions[v[1]]), p2(prim.positions[v[2]]);
    const Vec3d e1 = p1 - p0, e2 = p2 - p0;
    const double du1 = double(uv[v[1]][0]) - uv[v[0]][0], dv1 = double(uv[v[1]][1]) - uv[v[0]][1];
    const double du2 = double(uv[v[2]][0]) - uv[v[0]][0], dv2 = double(uv[v[2]][1]) - uv[v[0]][1];
    const double d = du1 * dv2 - du2 * dv1;
    if (d == 0.0 || !std::isfinite(d)) continue;
    orientation[t] = d < 0 ? 1 : 0;
    const Vec3d dpdu = (dv2 * e1 - dv1 * e2) / d, dpdv = (du1 * e2 - du2 * e1) / d;
    const Vec3d corner[3] = {p0, p1, p2};
    for (int k = 0; k < 3; ++k) {
      const Vec3d n(prim.normals[v[k]]);
      double nn[3] = {n[0], n[1], n[2]}, pt[3], pb[3];
      if (!normalizeInPlace(nn) || !projectOnPlane(nn, dpdu, pt)) continue;
      const double angle = cornerAngle(corner[k], corner[(k + 1) % 3], corner[(k + 2) % 3]);
      const size_t g = 2 * size_t(v[k]) + orientation[t];
      sumT[g] += angle * Vec3d(pt[0], pt[1], pt[2]);
      if (projectOnPlane(nn, dpdv, pb)) sumB[g] += angle * Vec3d(pb[0], pb[1], pb[2]);
    }
  }
  prim.tangents.assign(3 * nt, Vec4f(0, 0, 0, 1));
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t vk = prim.triangles[3 * t + size_t(k)];
      const size_t g = 2 * size_t(vk) + orientation[t];
      double nn[3] = {prim.normals[vk][0], prim.normals[vk][1], prim.normals[vk][2]}, tt[3], bb[3];
      if (!normalizeInPlace(nn)) continue;                             // no normal: no frame (mappedNormal then declines)
      if (!projectOnPlane(nn, sumT[g], tt)) tangentFrame(nn, tt, bb);  // no UV gradient here: any tangent
      const Vec3d nxt = glm::cross(Vec3d(nn[0], nn[1], nn[2]), Vec3d(tt[0], tt[1], tt[2]));
      const float w = glm::dot(nxt, sumB[g]) >= 0.0 ? 1.0f : -1.0f;
      prim.tangents[3 * t + size_t(k)] = Vec4f(float(tt[0]), float(tt[1]), float(tt[2]), w);
    }
}

bool hasNormalMap(const Scene& scene, const Primitive& prim) {
  if (prim.material < 0 || size_t(prim.material) >= scene.materials.size()) return false;
  const TextureRef& ref = scene.materials[size_t(prim.material)].normalTexture;
  return ref.used() && ref.texCoord >= 0 && ref.texCoord < 2 && prim.tangents.size() == prim.triangles.size() &&
         prim.normals.size() == prim.positions.size() && prim.texcoords[ref.texCoord].size() == prim.positions.size();
}

bool mappedNormal(const Scene& scene, const Primitive& prim, uint32_t tri, const std::array<double, 3>& w, double out[3]) {
  if (!hasNormalMap(scene, prim)) return false;
  const Material& mat = scene.materials[size_t(prim.material)];
  const TextureRef& ref = mat.normalTexture;
  const uint32_t* v = &prim.triangles[3 * size_t(tri)];
  double n[3] = {0, 0, 0}, t[3] = {0, 0, 0}, handed = 0.0, u = 0.0, vv = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Vec4f& tk = prim.tangents[3 * size_t(tri) + size_t(k)];
    for (int a = 0; a < 3; ++a) {
      n[a] += w[size_t(k)] * prim.normals[v[k]][a];
      t[a] += w[size_t(k)] * tk[a];
    }
    handed += w[size_t(k)] * tk[3];
    u += w[size_t(k)] * prim.texcoords[ref.texCoord][v[k]][0];
    vv += w[size_t(k)] * prim.texcoords[ref.texCoord][v[k]][1];
  }
  double tn[3];
  if (!normalizeInPlace(n) || !projectOnPlane(n, Vec3d(t[0], t[1], t[2]), tn)) return false;
  const Vec3d nv(n[0], n[1], n[2]), tv(tn[0], tn[1], tn[2]);
  const Vec3d b = (handed < 0 ? -1.0 : 1.0) * glm::cross(nv, tv);
  float uo, vo, rgba[4];
  ref.apply(float(u), float(vv), &uo, &vo);
  sampleTexture(scene.images[size_t(ref.image)], ref.wrapS, ref.wrapT, uo, vo, rgba);
  const double x = (2.0 * rgba[0] - 1.0) * mat.normalScale, y = (2.0 * rgba[1] - 1.0) * mat.normalScale, z = 2.0 * rgba[2] - 1.0;
  const Vec3d m = x * tv + y * b + z * nv;
  double r[3] = {m[0], m[1], m[2]};
  if (!normalizeInPlace(r)) return false;
  for (int a = 0; a < 3; ++a) out[a] = r[a];
  return true;
}

}  // namespace prt
