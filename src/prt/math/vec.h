// vec.h - prtbake's small vectors, on GLM (the project's vector package): Vec3f for what glTF stores
// (positions and normals, float; Vec2f and Vec4f texture coordinates and colours), Vec3d for the math in double, and pi.
//
// GLM's own operations are used where they round as the bake's results are defined: +, -, * by a scalar,
// dot and cross compute the same products and sums in the same order as the code written out by hand
// (glm::cross(a, b).x = a.y * b.z - b.y * a.z). normalizeInPlace divides each component by the length;
// glm::normalize multiplies by inversesqrt(dot), which rounds differently and would change the bake's bits
// (the goldens and every byte-identity test hold the results to the bit).
#pragma once

#include <cmath>
#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace prt {

using Vec2f = glm::vec2;
using Vec3f = glm::vec3;
using Vec4f = glm::vec4;
using Vec3d = glm::dvec3;

// pi as a double: GLM's constant, the same double as the 21-digit literal it replaces everywhere.
constexpr double kPi = glm::pi<double>();

// v / |v| in place; false (v unchanged) when the length is zero, NaN or infinite.
inline bool normalizeInPlace(double v[3]) {
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(len > 0.0) || !std::isfinite(len)) return false;
  v[0] /= len;
  v[1] /= len;
  v[2] /= len;
  return true;
}
inline bool normalizeInPlace(Vec3d& v) { return normalizeInPlace(glm::value_ptr(v)); }

}  // namespace prt
