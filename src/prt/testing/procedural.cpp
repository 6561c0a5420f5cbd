// procedural.cpp - see procedural.h.
#include "prt/testing/procedural.h"
#include "prt/math/vec.h"

#include <cmath>

namespace prt {

namespace {
Vec3d add(const Vec3d& a, const Vec3d& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
Vec3d sub(const Vec3d& a, const Vec3d& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3d mul(const Vec3d& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
Vec3d unit(const Vec3d& a) {
  const double l = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return l > 0 ? mul(a, 1.0 / l) : a;
}
Vec3f f3(const Vec3d& a) { return {float(a[0]), float(a[1]), float(a[2])}; }
}  // namespace

void appendPrimitive(GltfPrimitiveData& a, const GltfPrimitiveData& b) {
  const uint32_t base = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  for (uint32_t i : b.indices) a.indices.push_back(base + i);
}

GltfPrimitiveData uvSphere(const Vec3d& c, double radius, int rings, int segments) {
  GltfPrimitiveData p;
  // Vertex (i, j) at theta = pi i / rings, phi = 2 pi j / segments. The rings between the poles have
  // segments + 1 vertices (the seam column twice); each pole has segments, one apex for each column's
  // triangle, so that every vertex is on a triangle.
  auto vertex = [&](int i, int j) {
    const double theta = kPi * i / rings, phi = 2.0 * kPi * j / segments;
    // glTF is +Y up: poles on the y axis.
    const Vec3d n{std::sin(theta) * std::cos(phi), std::cos(theta), -std::sin(theta) * std::sin(phi)};
    p.positions.push_back(f3(add(c, mul(n, radius))));
    p.normals.push_back(f3(n));
  };
  const int row = segments + 1;
  for (int j = 0; j < segments; ++j) vertex(0, j);
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j <= segments; ++j) vertex(i, j);
  for (int j = 0; j < segments; ++j) vertex(rings, j);
  // Index of ring vertex (i, j), 1 <= i < rings, and of the poles' apexes.
  auto ring = [&](int i, int j) { return uint32_t(segments + (i - 1) * row + j); };
  const uint32_t south = uint32_t(segments + (rings - 1) * row);
  for (int j = 0; j < segments; ++j) {
    p.indices.insert(p.indices.end(), {uint32_t(j), ring(1, j), ring(1, j + 1)});
    for (int i = 1; i + 1 < rings; ++i) {
      const uint32_t a = ring(i, j), b = ring(i, j + 1), d = ring(i + 1, j), e = ring(i + 1, j + 1);
      p.indices.insert(p.indices.end(), {a, d, b, b, d, e});
    }
    p.indices.insert(p.indices.end(), {ring(rings - 1, j), south + uint32_t(j), ring(rings - 1, j + 1)});
  }
  return p;
}

GltfPrimitiveData grid(const Vec3d& origin, const Vec3d& u, const Vec3d& v, int nu, int nv) {
  GltfPrimitiveData p;
  const Vec3f n = f3(unit(glm::cross(u, v)));
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      p.positions.push_back(f3(add(origin, add(mul(u, double(i) / nu), mul(v, double(j) / nv)))));
      p.normals.push_back(n);
    }
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const uint32_t a = uint32_t(j * (nu + 1) + i), b = a + 1, c = a + uint32_t(nu + 1), d = c + 1;
      p.indices.insert(p.indices.end(), {a, b, d, a, d, c});
    }
  return p;
}

GltfPrimitiveData box(const Vec3d& lo, const Vec3d& hi, int n, bool inward, int openFace) {
  GltfPrimitiveData out;
  const Vec3d size = sub(hi, lo);
  // Each face: origin and two edge vectors whose cross product points outward.
  struct Face {
    Vec3d o, u, v;
  };
  const Face faces[6] = {
      {{hi[0], lo[1], lo[2]}, {0, size[1], 0}, {0, 0, size[2]}},  // +x
      {{lo[0], lo[1], lo[2]}, {0, 0, size[2]}, {0, size[1], 0}},  // -x
      {{lo[0], hi[1], lo[2]}, {0, 0, size[2]}, {size[0], 0, 0}},  // +y
      {{lo[0], lo[1], lo[2]}, {size[0], 0, 0}, {0, 0, size[2]}},  // -y
      {{lo[0], lo[1], hi[2]}, {size[0], 0, 0}, {0, size[1], 0}},  // +z
      {{lo[0], lo[1], lo[2]}, {0, size[1], 0}, {size[0], 0, 0}},  // -z
  };
  for (int f = 0; f < 6; ++f) {
    if (f == openFace) continue;
    const Face& fc = faces[f];
    appendPrimitive(out, inward ? grid(fc.o, fc.v, fc.u, n, n) : grid(fc.o, fc.u, fc.v, n, n));
  }
  return out;
}

GltfPrimitiveData torusKnot(int p, int q, double R, double r, double tube, int segments, int sides) {
  auto curve = [&](double t) {
    const double rr = R + r * std::cos(q * t);
    return Vec3d{rr * std::cos(p * t), r * std::sin(q * t), rr * std::sin(p * t)};
  };
  GltfPrimitiveData out;
  for (int i = 0; i <= segments; ++i) {
    const double t = 2.0 * kPi * i / segments, dt = 1e-4;
    const Vec3d c = curve(t);
    const Vec3d tangent = unit(sub(curve(t + dt), curve(t - dt)));
    const Vec3d accel = sub(add(curve(t + dt), curve(t - dt)), mul(c, 2.0));
    Vec3d normal = unit(sub(accel, mul(tangent, accel[0] * tangent[0] + accel[1] * tangent[1] + accel[2] * tangent[2])));
    const Vec3d binormal = unit(glm::cross(tangent, normal));
    for (int j = 0; j <= sides; ++j) {
      const double a = 2.0 * kPi * j / sides;
      const Vec3d n = add(mul(normal, std::cos(a)), mul(binormal, std::sin(a)));
      out.positions.push_back(f3(add(c, mul(n, tube))));
      out.normals.push_back(f3(n));
    }
  }
  const int row = sides + 1;
  for (int i = 0; i < segments; ++i)
    for (int j = 0; j < sides; ++j) {
      const uint32_t a = uint32_t(i * row + j), b = a + 1, c = uint32_t((i + 1) * row + j), d = c + 1;
      out.indices.insert(out.indices.end(), {a, b, c, b, d, c});  // counter-clockwise seen from outside
    }
  return out;
}

}  // namespace prt
