// sampling.cpp - see sampling.h.
#include "prt/math/sampling.h"
#include "prt/math/vec.h"

#include <cassert>
#include <cmath>

namespace prt {

namespace {

uint32_t reverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  return (x >> 16) | (x << 16);
}
}  // namespace

uint32_t sobolDim0(uint32_t index) { return reverseBits(index); }

uint32_t sobolDim1(uint32_t index) {
  uint32_t r = 0;
  for (uint32_t v = 1u << 31; index != 0; index >>= 1, v ^= v >> 1)
    if (index & 1u) r ^= v;
  return r;
}

uint32_t owenScramble(uint32_t x, uint32_t seed) {
  // The Laine-Karras permutation applied to the bit-reversed value: additions and multiplications by even
  // constants only carry from low to high bits, so after the reversal every output digit depends only on
  // the input digits above it, which is a nested uniform (Owen) scramble. Constants from Burley 2020.
  x = reverseBits(x);
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return reverseBits(x);
}

std::vector<double> scrambledSobol2D(uint32_t count, uint64_t seed) {
  std::vector<double> out(2 * size_t(count));
  const uint32_t s0 = static_cast<uint32_t>(hashCombine(seed, 0x51u));
  const uint32_t s1 = static_cast<uint32_t>(hashCombine(seed, 0x52u));
  for (uint32_t i = 0; i < count; ++i) {
    // 2^-32 scaling keeps u, v strictly below 1.
    out[2 * size_t(i)] = owenScramble(sobolDim0(i), s0) * (1.0 / 4294967296.0);
    out[2 * size_t(i) + 1] = owenScramble(sobolDim1(i), s1) * (1.0 / 4294967296.0);
  }
  return out;
}

void concentricDisk(double u, double v, double* dx, double* dy) {
  const double a = 2.0 * u - 1.0, b = 2.0 * v - 1.0;
  if (a == 0.0 && b == 0.0) {
    *dx = 0.0;
    *dy = 0.0;
    return;
  }
  double r, phi;
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = (kPi / 4.0) * (b / a);
  } else {
    r = b;
    phi = (kPi / 2.0) - (kPi / 4.0) * (a / b);
  }
  *dx = r * std::cos(phi);
  *dy = r * std::sin(phi);
}

void cosineHemisphere(double u, double v, double dir[3]) {
  double x, y;
  concentricDisk(u, v, &x, &y);
  const double r2 = x * x + y * y;
  const double z = std::sqrt(std::max(0.0, 1.0 - r2));
  // Renormalise: the lift is exact in real arithmetic, this removes the rounding of cos/sin.
  const double len = std::sqrt(r2 + z * z);
  dir[0] = x / len;
  dir[1] = y / len;
  dir[2] = z / len;
}

void orthonormalBasis(const double n[3], double t[3], double b[3]) {
  const double sign = std::copysign(1.0, n[2]);
  const double a = -1.0 / (sign + n[2]);
  const double c = n[0] * n[1] * a;
  t[0] = 1.0 + sign * n[0] * n[0] * a;
  t[1] = sign * c;
  t[2] = -sign * n[0];
  b[0] = c;
  b[1] = sign + n[1] * n[1] * a;
  b[2] = -n[1];
}

void tangentFrame(const double n[3], double t[3], double b[3]) {
  // R0 is the rotation of the quaternion (1, 2, 3, 5) / sqrt(39): an integer matrix over 39, so every
  // entry is one correctly rounded division and R0 is orthonormal to rounding. Its singular direction
  // R0^T (0, 0, -1) is (14, -22, -29) / 39.
  static constexpr double r0[3][3] = {
      {13.0 / 39.0, -26.0 / 39.0, 26.0 / 39.0},
      {34.0 / 39.0, 19.0 / 39.0, 2.0 / 39.0},
      {-14.0 / 39.0, 22.0 / 39.0, 29.0 / 39.0},
  };
  double np[3];
  for (int i = 0; i < 3; ++i) np[i] = r0[i][0] * n[0] + r0[i][1] * n[1] + r0[i][2] * n[2];
  if (1.0 + np[2] < 5e-9) {  // within ~1e-4 rad of the singular direction
    orthonormalBasis(n, t, b);
    return;
  }
  const double a = -1.0 / (1.0 + np[2]);
  const double c = np[0] * np[1] * a;
  const double tp[3] = {1.0 + np[0] * np[0] * a, c, -np[0]};
  const double bp[3] = {c, 1.0 + np[1] * np[1] * a, -np[1]};
  for (int i = 0; i < 3; ++i) {  // back with R0^T
    t[i] = r0[0][i] * tp[0] + r0[1][i] * tp[1] + r0[2][i] * tp[2];
    b[i] = r0[0][i] * bp[0] + r0[1][i] * bp[1] + r0[2][i] * bp[2];
  }
}

GaussLegendre::GaussLegendre(int n, double a, double b) : nodes_(n), weights_(n) {
  assert(n >= 1);
  const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
  for (int i = 0; i < (n + 1) / 2; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 0.0;
    for (int iter = 0; iter < 100; ++iter) {
      // P_n(x) and its derivative by the three-term recurrence.
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      double pn = n == 1 ? x : p1;
      double pnm1 = n == 1 ? 1.0 : p0;
      dp = n * (x * pn - pnm1) / (x * x - 1.0);
      double dx = pn / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    // Recompute the derivative at the converged node for the weight.
    double p0 = 1.0, p1 = x;
    for (int k = 2; k <= n; ++k) {
      double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
      p0 = p1;
      p1 = p2;
    }
    double pn = n == 1 ? x : p1, pnm1 = n == 1 ? 1.0 : p0;
    dp = n * (x * pn - pnm1) / (x * x - 1.0);
    const double w = 2.0 / ((1.0 - x * x) * dp * dp);
    nodes_[i] = mid - half * x;
    nodes_[n - 1 - i] = mid + half * x;
    weights_[i] = weights_[n - 1 - i] = half * w;
  }
}

SphereQuadrature::SphereQuadrature(int zCount, int phiCount, double z0, double z1) {
  GaussLegendre gl(zCount, z0, z1);
  const double dphi = 2.0 * kPi / phiCount;
  for (int i = 0; i < gl.size(); ++i) {
    const double zz = gl.node(i);
    const double s = std::sqrt(std::max(0.0, 1.0 - zz * zz));
    for (int j = 0; j < phiCount; ++j) {
      const double phi = (j + 0.5) * dphi;
      x.push_back(s * std::cos(phi));
      y.push_back(s * std::sin(phi));
      z.push_back(zz);
      w.push_back(gl.weight(i) * dphi);
    }
  }
}

}  // namespace prt
