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

GltfPrimitiveData sphericalCavity(const Vec3d& center, double radius, double capAngle, int rings, int segments) {
  GltfPrimitiveData d;
  auto add = [&](double theta, double phi, double u) {
    const Vec3d dir(std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi));
    const Vec3d p = center + radius * dir;
    d.positions.push_back({float(p[0]), float(p[1]), float(p[2])});
    d.normals.push_back({float(-dir[0]), float(-dir[1]), float(-dir[2])});
    d.texcoords.push_back({float(u), float(theta / kPi)});
    return uint32_t(d.positions.size() - 1);
  };
  std::vector<std::vector<uint32_t>> ring(static_cast<size_t>(rings));
  for (int i = 0; i < rings; ++i) {
    const double theta = capAngle + (kPi - capAngle) * i / rings;
    for (int j = 0; j <= segments; ++j) ring[size_t(i)].push_back(add(theta, 2 * kPi * j / segments, double(j) / segments));
  }
  std::vector<uint32_t> pole;
  for (int j = 0; j < segments; ++j) pole.push_back(add(kPi, 2 * kPi * (j + 0.5) / segments, (j + 0.5) / segments));
  // Each triangle wound so that its counter-clockwise normal faces the centre (the vertex normals' side).
  auto tri = [&](uint32_t a, uint32_t b, uint32_t c) {
    const Vec3d pa(d.positions[a]), pb(d.positions[b]), pc(d.positions[c]);
    const Vec3d n = glm::cross(pb - pa, pc - pa);
    const Vec3d in = center - (pa + pb + pc) / 3.0;
    if (glm::dot(n, in) < 0) std::swap(b, c);
    d.indices.insert(d.indices.end(), {a, b, c});
  };
  for (int i = 0; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const uint32_t a = ring[size_t(i)][size_t(j)], b = ring[size_t(i)][size_t(j) + 1];
      const uint32_t c = ring[size_t(i) + 1][size_t(j)], e = ring[size_t(i) + 1][size_t(j) + 1];
      tri(a, b, e);
      tri(a, e, c);
    }
  for (int j = 0; j < segments; ++j) tri(ring[size_t(rings) - 1][size_t(j)], ring[size_t(rings) - 1][size_t(j) + 1], pole[size_t(j)]);
  return d;
}

void appendPrimitive(GltfPrimitiveData& a, const GltfPrimitiveData& b) {
  const uint32_t base = uint32_t(a.positions.size());
  a.positions.insert(a.positions.end(), b.positions.begin(), b.positions.end());
  a.normals.insert(a.normals.end(), b.normals.begin(), b.normals.end());
  for (uint32_t i : b.indices) a.indices.push_back(base + i);
  // Texture coordinates and colours where either has them (zeros, white where one has none).
  const auto optional = [&](auto& to, const auto& from, const auto& fill) {
    if (to.empty() && from.empty()) return;
    to.resize(base, fill);
    if (from.empty())
      to.resize(a.positions.size(), fill);
    else
      to.insert(to.end(), from.begin(), from.end());
  };
  optional(a.texcoords, b.texcoords, Vec2f(0, 0));
  optional(a.texcoords1, b.texcoords1, Vec2f(0, 0));
  optional(a.colors, b.colors, Vec4f(1, 1, 1, 1));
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

void gridChartUvs(GltfPrimitiveData& p, int charts, int nu, int nv, int size, double margin) {
  const int cells = int(std::ceil(std::sqrt(double(charts))));
  const double cell = 1.0 / cells, inset = margin / size;
  p.texcoords1.clear();
  for (int k = 0; k < charts; ++k) {
    const double u0 = (k % cells) * cell + inset, v0 = (k / cells) * cell + inset, w = cell - 2 * inset;
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) p.texcoords1.push_back(Vec2f(float(u0 + w * i / nu), float(v0 + w * j / nv)));
  }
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

GltfDocument benchLevel(bool moved) {
  GltfDocument d;
  d.meshes.push_back({grid({-24, 0, 20}, {48, 0, 0}, {0, 0, -40}, 24, 20)});
  d.meshes.push_back({uvSphere({0, 0.6, 0}, 0.6, 16, 32)});
  d.meshes.push_back({box({-0.5, 0, -0.5}, {0.5, 1.5, 0.5}, 4, false)});
  d.nodes.push_back({"floor", 0, {}, {}, {}, {}, {}});
  std::vector<int> roots = {0};
  for (int z = 0; z < 10; ++z)
    for (int x = 0; x < 12; ++x) {
      const double dx = moved && x == 0 && z == 0 ? 0.3 : 0.0;
      d.nodes.push_back({"prop", 1 + (x + z) % 2, {}, {}, std::array<double, 3>{-22.0 + 4.0 * x + dx, 0, -18.0 + 4.0 * z}, {}, {}});
      roots.push_back(int(d.nodes.size()) - 1);
    }
  d.scenes.push_back(roots);
  return d;
}

}  // namespace prt
