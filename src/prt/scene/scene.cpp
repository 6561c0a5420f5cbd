// scene.cpp - see scene.h.
#include "prt/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "prt/math/fnv.h"
#include "prt/scene/paths.h"

namespace prt {

Mat4 Mat4::translation(double x, double y, double z) {
  Mat4 r;
  r(0, 3) = x;
  r(1, 3) = y;
  r(2, 3) = z;
  return r;
}

Mat4 Mat4::scale(double x, double y, double z) {
  Mat4 r;
  r(0, 0) = x;
  r(1, 1) = y;
  r(2, 2) = z;
  return r;
}

Mat4 Mat4::rotation(double x, double y, double z, double w) {
  // Normalise: exporters write quaternions with float rounding.
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  if (len > 0.0) {
    x /= len;
    y /= len;
    z /= len;
    w /= len;
  }
  Mat4 r;
  r(0, 0) = 1 - 2 * (y * y + z * z);
  r(0, 1) = 2 * (x * y - z * w);
  r(0, 2) = 2 * (x * z + y * w);
  r(1, 0) = 2 * (x * y + z * w);
  r(1, 1) = 1 - 2 * (x * x + z * z);
  r(1, 2) = 2 * (y * z - x * w);
  r(2, 0) = 2 * (x * z - y * w);
  r(2, 1) = 2 * (y * z + x * w);
  r(2, 2) = 1 - 2 * (x * x + y * y);
  return r;
}

Mat4 Mat4::operator*(const Mat4& b) const {
  Mat4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double s = 0.0;
      for (int k = 0; k < 4; ++k) s += (*this)(i, k) * b(k, j);
      r(i, j) = s;
    }
  return r;
}

Vec3d Mat4::transformPoint(const Vec3d& p) const {
  Vec3d r;
  for (int i = 0; i < 3; ++i) r[i] = (*this)(i, 0) * p[0] + (*this)(i, 1) * p[1] + (*this)(i, 2) * p[2] + (*this)(i, 3);
  return r;
}

Vec3d Mat4::transformVector(const Vec3d& v) const {
  Vec3d r;
  for (int i = 0; i < 3; ++i) r[i] = (*this)(i, 0) * v[0] + (*this)(i, 1) * v[1] + (*this)(i, 2) * v[2];
  return r;
}

void Mat4::linear(double out[3][3]) const {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[i][j] = (*this)(i, j);
}

size_t Scene::vertexCount() const {
  size_t n = 0;
  for (const Instance& inst : instances) n += primitives[inst.primitive].positions.size();
  return n;
}

size_t Scene::triangleCount() const {
  size_t n = 0;
  for (const Instance& inst : instances) n += primitives[inst.primitive].triangles.size() / 3;
  return n;
}

void computeVertexNormals(Primitive& prim) {
  std::vector<Vec3d> acc(prim.positions.size(), Vec3d{0, 0, 0});
  for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3) {
    const Vec3f& a = prim.positions[prim.triangles[t]];
    const Vec3f& b = prim.positions[prim.triangles[t + 1]];
    const Vec3f& c = prim.positions[prim.triangles[t + 2]];
    // The cross product of two edges: twice the area times the unit normal.
    const Vec3d n = glm::cross(Vec3d(b) - Vec3d(a), Vec3d(c) - Vec3d(a));
    for (int k = 0; k < 3; ++k) acc[prim.triangles[t + k]] += n;
  }
  prim.normals.resize(prim.positions.size());
  for (size_t v = 0; v < acc.size(); ++v) {
    const double len = std::sqrt(acc[v][0] * acc[v][0] + acc[v][1] * acc[v][1] + acc[v][2] * acc[v][2]);
    if (len > 0.0 && std::isfinite(len))
      prim.normals[v] = {float(acc[v][0] / len), float(acc[v][1] / len), float(acc[v][2] / len)};
    else
      prim.normals[v] = {0.f, 0.f, 0.f};
  }
  prim.normalsGenerated = true;
}

namespace {
double det3(const double a[3][3]) {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}
// Inverse transpose = cofactor matrix / det.
bool inverseTranspose(const double a[3][3], double out[3][3]) {
  const double d = det3(a);
  if (!(std::abs(d) > 0.0) || !std::isfinite(d)) return false;
  out[0][0] = (a[1][1] * a[2][2] - a[1][2] * a[2][1]) / d;
  out[0][1] = (a[1][2] * a[2][0] - a[1][0] * a[2][2]) / d;
  out[0][2] = (a[1][0] * a[2][1] - a[1][1] * a[2][0]) / d;
  out[1][0] = (a[0][2] * a[2][1] - a[0][1] * a[2][2]) / d;
  out[1][1] = (a[0][0] * a[2][2] - a[0][2] * a[2][0]) / d;
  out[1][2] = (a[0][1] * a[2][0] - a[0][0] * a[2][1]) / d;
  out[2][0] = (a[0][1] * a[1][2] - a[0][2] * a[1][1]) / d;
  out[2][1] = (a[0][2] * a[1][0] - a[0][0] * a[1][2]) / d;
  out[2][2] = (a[0][0] * a[1][1] - a[0][1] * a[1][0]) / d;
  return true;
}
}  // namespace

FrameTransforms frameTransforms(const Mat4& world) {
  FrameTransforms f;
  double a[3][3];
  world.linear(a);
  f.mirrored = det3(a) < 0.0;
  if (!inverseTranspose(a, f.normal)) {
    f.invertible = false;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) f.normal[i][j] = f.rotation[i][j] = (i == j) ? 1.0 : 0.0;
    return f;
  }
  // Polar decomposition by Newton's iteration Q <- (Q + Q^-T) / 2 (Higham, "Computing the Polar
  // Decomposition - with Applications", 1986). Converges quadratically for any non-singular start; the
  // scale-normalised start keeps it well behaved for matrices with large or tiny scale.
  double q[3][3];
  const double scale = std::cbrt(std::abs(det3(a)));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) q[i][j] = a[i][j] / scale;
  for (int iter = 0; iter < 100; ++iter) {
    double qit[3][3];
    if (!inverseTranspose(q, qit)) break;
    double change = 0.0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double nq = 0.5 * (q[i][j] + qit[i][j]);
        change = std::max(change, std::abs(nq - q[i][j]));
        q[i][j] = nq;
      }
    if (change < 1e-15) break;
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) f.rotation[i][j] = q[i][j];
  return f;
}

double Bounds::diagonal() const {
  if (empty()) return 0.0;
  const double dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

Bounds instanceBounds(const Scene& scene, const Instance& inst) {
  Bounds b;
  for (const Vec3f& p : scene.primitives[inst.primitive].positions) {
    const Vec3d w = inst.world.transformPoint({p[0], p[1], p[2]});
    for (int i = 0; i < 3; ++i) {
      b.lo[i] = std::min(b.lo[i], w[i]);
      b.hi[i] = std::max(b.hi[i], w[i]);
    }
  }
  return b;
}

Bounds worldBounds(const Scene& scene) {
  Bounds b;
  for (const Instance& inst : scene.instances) {
    const Bounds ib = instanceBounds(scene, inst);
    for (int i = 0; i < 3; ++i) {
      b.lo[i] = std::min(b.lo[i], ib.lo[i]);
      b.hi[i] = std::max(b.hi[i], ib.hi[i]);
    }
  }
  return b;
}

std::string sceneDigest(const Scene& scene) {
  Fnv1a f;
  f.value(uint64_t(scene.primitives.size()));
  for (const Primitive& p : scene.primitives) {
    f.value(int64_t(p.mesh));
    f.value(int64_t(p.primitive));
    f.value(uint64_t(p.positions.size()));
    f.bytes(p.positions.data(), p.positions.size() * sizeof(Vec3f));
    f.value(uint64_t(p.normals.size()));
    f.bytes(p.normals.data(), p.normals.size() * sizeof(Vec3f));
    f.value(uint64_t(p.triangles.size()));
    f.bytes(p.triangles.data(), p.triangles.size() * sizeof(uint32_t));
  }
  f.value(uint64_t(scene.instances.size()));
  for (const Instance& in : scene.instances) {
    f.value(int64_t(in.node));
    f.value(int64_t(in.primitive));
    f.bytes(in.world.m.data(), sizeof(double) * 16);
  }
  return formatted("%016llx", static_cast<unsigned long long>(f.h));
}

namespace {
// Triangles of prim wound against their vertex normals (scene.h, meshWarnings).
size_t windingAgainstNormals(const Primitive& prim) {
  if (prim.normalsGenerated || prim.normals.size() != prim.positions.size()) return 0;
  size_t against = 0;
  for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3) {
    const uint32_t a = prim.triangles[t], b = prim.triangles[t + 1], c = prim.triangles[t + 2];
    const Vec3d pa(prim.positions[a]), e1 = Vec3d(prim.positions[b]) - pa, e2 = Vec3d(prim.positions[c]) - pa;
    const Vec3d sum = Vec3d(prim.normals[a]) + Vec3d(prim.normals[b]) + Vec3d(prim.normals[c]);
    if (glm::dot(glm::cross(e1, e2), sum) < 0.0) ++against;
  }
  return against;
}

// Triangles of prim on the same three positions as an earlier one (scene.h, meshWarnings).
size_t duplicateTriangles(const Primitive& prim) {
  using Key = std::array<std::array<float, 3>, 3>;
  std::vector<Key> keys;
  for (size_t t = 0; t + 2 < prim.triangles.size(); t += 3) {
    Key k;
    for (int i = 0; i < 3; ++i) {
      const Vec3f& p = prim.positions[prim.triangles[t + size_t(i)]];
      k[size_t(i)] = {p[0], p[1], p[2]};
    }
    std::sort(k.begin(), k.end());
    keys.push_back(k);
  }
  std::sort(keys.begin(), keys.end());
  size_t duplicates = 0;
  for (size_t i = 1; i < keys.size(); ++i) duplicates += keys[i] == keys[i - 1] ? 1 : 0;
  return duplicates;
}
}  // namespace

std::vector<std::string> meshWarnings(const Scene& scene) {
  std::vector<std::string> out;
  std::set<int> used;
  for (const Instance& inst : scene.instances) used.insert(inst.primitive);
  for (int pi : used) {
    const Primitive& prim = scene.primitives[size_t(pi)];
    const std::string name = "mesh " + std::to_string(prim.mesh) + " primitive " + std::to_string(prim.primitive);
    const size_t triangles = prim.triangles.size() / 3;
    // At least 1% of the triangles: a few folds at sharp features are usual (2 of the Khronos Duck's 4,212).
    auto many = [&](size_t n) { return n > 0 && n * 100 >= triangles; };
    if (const size_t n = windingAgainstNormals(prim); many(n))
      out.push_back(name + ": " + std::to_string(n) + " of " + std::to_string(triangles) +
                    " triangles are wound against their vertex normals (glTF's front is counter-clockwise): the bake treats them as back "
                    "faces, which reflect no light in the bounces");
    if (const size_t n = duplicateTriangles(prim); many(n))
      out.push_back(name + ": " + std::to_string(n) + " of " + std::to_string(triangles) +
                    " triangles duplicate another on the same three positions: they occlude each other's surface");
  }
  return out;
}

}  // namespace prt
