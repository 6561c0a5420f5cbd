// sh.cpp - see sh.h for the convention and the references.
#include "prt/math/sh.h"
#include "prt/math/vec.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include "prt/math/sampling.h"

namespace prt {

namespace {

// K_l^m = sqrt((2l+1)/(4 pi) * (l-m)!/(l+m)!), times sqrt(2) for m != 0.
double shNormalization(int l, int m) {
  double ratio = 1.0;  // (l-m)!/(l+m)!
  for (int k = l - m + 1; k <= l + m; ++k) ratio /= k;
  double k = std::sqrt((2.0 * l + 1.0) / (4.0 * kPi) * ratio);
  return m == 0 ? k : std::sqrt(2.0) * k;
}

struct NormalizationTable {
  double k[kMaxBands][kMaxBands];  // [l][m], m >= 0
  NormalizationTable() {
    for (int l = 0; l < kMaxBands; ++l)
      for (int m = 0; m <= l; ++m) k[l][m] = shNormalization(l, m);
  }
};

const NormalizationTable& normalization() {
  static const NormalizationTable table;  // immutable after construction (thread-safe init)
  return table;
}

template <class T>
void evaluate(int bands, T x, T y, T z, T* out) {
  assert(bands >= 1 && bands <= kMaxBands);
  const NormalizationTable& nt = normalization();
  // c_m + i s_m = (x + i y)^m
  T c = 1, s = 0;
  T qmm = 1;  // Q_m^m = (-1)^m (2m-1)!!
  for (int m = 0; m < bands; ++m) {
    if (m > 0) {
      T cn = c * x - s * y;
      T sn = c * y + s * x;
      c = cn;
      s = sn;
      qmm *= -static_cast<T>(2 * m - 1);
    }
    T q2 = qmm;                                  // Q_{l-2}
    T q1 = static_cast<T>(2 * m + 1) * z * qmm;  // Q_{l-1}
    for (int l = m; l < bands; ++l) {
      T q;
      if (l == m) {
        q = qmm;
      } else if (l == m + 1) {
        q = q1;
      } else {
        q = (static_cast<T>(2 * l - 1) * z * q1 - static_cast<T>(l + m - 1) * q2) / static_cast<T>(l - m);
        q2 = q1;
        q1 = q;
      }
      T k = static_cast<T>(nt.k[l][m]);
      if (m == 0) {
        out[shIndex(l, 0)] = k * q;
      } else {
        out[shIndex(l, m)] = k * q * c;
        out[shIndex(l, -m)] = k * q * s;
      }
    }
  }
}

}  // namespace

void shEvaluate(int bands, double x, double y, double z, double* out) { evaluate<double>(bands, x, y, z, out); }
void shEvaluate(int bands, float x, float y, float z, float* out) { evaluate<float>(bands, x, y, z, out); }

double clampedCosineZonal(int l) {
  // z_l = 2 pi integral_0^1 Y_l,0(mu) mu dmu; the integrand is a polynomial of degree l+1, so an
  // n-point Gauss-Legendre rule with 2n-1 >= l+1 is exact.
  GaussLegendre gl(kMaxBands + 2, 0.0, 1.0);
  double sum = 0.0;
  double y[kMaxCoefficients];
  for (int k = 0; k < gl.size(); ++k) {
    double mu = gl.node(k);
    double st = std::sqrt(std::max(0.0, 1.0 - mu * mu));
    shEvaluate(l + 1, st, 0.0, mu, y);
    sum += gl.weight(k) * y[shIndex(l, 0)] * mu;
  }
  return 2.0 * kPi * sum;
}

// ---------------------------------------------------------------------------------------------------
// Ivanic-Ruedenberg recurrence (1996, errata 1998), in the real basis without the Condon-Shortley phase.

namespace {

struct Band {
  int l;
  const double* data;  // (2l+1)^2, row-major, index (m+l, m'+l)
  double operator()(int m, int mp) const { return data[(m + l) * (2 * l + 1) + (mp + l)]; }
};

// The helper function P of Ivanic-Ruedenberg, Table 2.
double irP(int i, int a, int b, int l, const Band& r1, const Band& prev) {
  if (b == l) return r1(i, 1) * prev(a, l - 1) - r1(i, -1) * prev(a, -l + 1);
  if (b == -l) return r1(i, 1) * prev(a, -l + 1) + r1(i, -1) * prev(a, l - 1);
  return r1(i, 0) * prev(a, b);
}

// The coefficients u, v, w of Ivanic-Ruedenberg, Table 1, depend only on (l, m, m'): computed once.
struct IrCoefficients {
  // [shBlockOffset(l) + (m + l)(2l+1) + (m' + l)] for l >= 1
  std::array<double, shBlockOffset(kMaxBands)> u{}, v{}, w{};
  IrCoefficients() {
    for (int l = 1; l < kMaxBands; ++l)
      for (int m = -l; m <= l; ++m)
        for (int mp = -l; mp <= l; ++mp) {
          const int am = std::abs(m);
          const double d = m == 0 ? 1.0 : 0.0;
          const double denom = std::abs(mp) == l ? (2.0 * l) * (2.0 * l - 1.0) : double(l + mp) * double(l - mp);
          const int k = shBlockOffset(l) + (m + l) * (2 * l + 1) + (mp + l);
          u[k] = std::sqrt(double(l + m) * double(l - m) / denom);
          v[k] = 0.5 * std::sqrt((1.0 + d) * double(l + am - 1) * double(l + am) / denom) * (1.0 - 2.0 * d);
          w[k] = -0.5 * std::sqrt(double(l - am - 1) * double(l - am) / denom) * (1.0 - d);
        }
  }
};

const IrCoefficients& irCoefficients() {
  static const IrCoefficients table;  // immutable after construction (thread-safe init)
  return table;
}

double irEntry(int l, int m, int mp, const Band& r1, const Band& prev) {
  const IrCoefficients& c = irCoefficients();
  const int k = shBlockOffset(l) + (m + l) * (2 * l + 1) + (mp + l);
  const double u = c.u[k], v = c.v[k], w = c.w[k];
  double result = 0.0;
  if (u != 0.0) result += u * irP(0, m, mp, l, r1, prev);
  if (v != 0.0) {
    double vv;
    if (m == 0) {
      vv = irP(1, 1, mp, l, r1, prev) + irP(-1, -1, mp, l, r1, prev);
    } else if (m > 0) {
      const double d1 = m == 1 ? 1.0 : 0.0;
      vv = irP(1, m - 1, mp, l, r1, prev) * std::sqrt(1.0 + d1) - irP(-1, -m + 1, mp, l, r1, prev) * (1.0 - d1);
    } else {
      const double d1 = m == -1 ? 1.0 : 0.0;
      vv = irP(1, m + 1, mp, l, r1, prev) * (1.0 - d1) + irP(-1, -m - 1, mp, l, r1, prev) * std::sqrt(1.0 + d1);
    }
    result += v * vv;
  }
  if (w != 0.0) {
    double ww = m > 0 ? irP(1, m + 1, mp, l, r1, prev) + irP(-1, -m - 1, mp, l, r1, prev)
                      : irP(1, m - 1, mp, l, r1, prev) - irP(-1, -m + 1, mp, l, r1, prev);
    result += w * ww;
  }
  return result;
}

}  // namespace

ShRotation::ShRotation(int bands, const double r[3][3]) : bands_(bands) {
  assert(bands >= 1 && bands <= kMaxBands);
  const double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                     r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
  const double sign = det < 0.0 ? -1.0 : 1.0;  // reflection: rotate by -R, then apply the parity

  data_[0] = 1.0;
  if (bands == 1) return;

  // Band 1 in the phase-free basis is (y, z, x) up to a common factor, so M1(m, m') = R[p(m)][p(m')].
  const int p[3] = {1, 2, 0};
  double* b1 = &data_[shBlockOffset(1)];
  for (int m = -1; m <= 1; ++m)
    for (int mp = -1; mp <= 1; ++mp) b1[(m + 1) * 3 + (mp + 1)] = sign * r[p[m + 1]][p[mp + 1]];
  const Band r1{1, b1};

  for (int l = 2; l < bands; ++l) {
    const Band prev{l - 1, &data_[shBlockOffset(l - 1)]};
    double* bl = &data_[shBlockOffset(l)];
    const int n = 2 * l + 1;
    for (int m = -l; m <= l; ++m)
      for (int mp = -l; mp <= l; ++mp) bl[(m + l) * n + (mp + l)] = irEntry(l, m, mp, r1, prev);
  }

  // Condon-Shortley phase: Y_cs = S Y_free with S = diag((-1)^m), so M_cs = S M_free S.
  // Then the parity of a reflection: M(-R') = (-1)^l M(R').
  for (int l = 1; l < bands; ++l) {
    const int n = 2 * l + 1;
    const double parity = (sign < 0.0 && (l % 2) == 1) ? -1.0 : 1.0;
    double* bl = &data_[shBlockOffset(l)];
    for (int m = -l; m <= l; ++m)
      for (int mp = -l; mp <= l; ++mp) {
        const double s = ((m + mp) % 2 == 0) ? 1.0 : -1.0;
        bl[(m + l) * n + (mp + l)] *= s * parity;
      }
  }
}

namespace {

// In place: the SH rotation of Rz(angle), given c1 = cos(angle), s1 = sin(angle), for bands 1 .. B-1:
// (Y_m, Y_-m) turn by m * angle.
template <int B>
void rotateZ(double c1, double s1, double* v) {
  double c = 1.0, s = 0.0;
  for (int m = 1; m < B; ++m) {
    const double cn = c * c1 - s * s1, sn = s * c1 + c * s1;  // cos(m a), sin(m a) by the angle sum
    c = cn;
    s = sn;
    for (int l = m; l < B; ++l) {
      double& p = v[shIndex(l, m)];
      double& q = v[shIndex(l, -m)];
      const double pm = p, qm = q;
      p = c * pm - s * qm;
      q = s * pm + c * qm;
    }
  }
}

// M(Rx(90 degrees)) for every band, and its transpose, each block row-major, built once.
struct QuarterTurnX {
  double forward[shBlockOffset(kMaxBands)];
  double transposed[shBlockOffset(kMaxBands)];
  QuarterTurnX() {
    static const double rx[3][3] = {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}};
    const ShRotation q(kMaxBands, rx);
    for (int l = 0; l < kMaxBands; ++l) {
      const int n = 2 * l + 1;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          forward[shBlockOffset(l) + i * n + j] = q.entry(l, i - l, j - l);
          transposed[shBlockOffset(l) + i * n + j] = q.entry(l, j - l, i - l);
        }
    }
  }
};

const QuarterTurnX& quarterTurnX() {
  static const QuarterTurnX table;  // immutable after construction (thread-safe init)
  return table;
}

// One product term of quarterTurnBand: acc += b[J n + I] x[J] where entry (I, J) of the band's block can be
// nonzero (shQuarterTurnNonzero), nothing where it is zero.
template <int L, int I, int J>
void quarterTurnTerm(const double* b, const double* x, double& acc) {
  if constexpr (shQuarterTurnNonzero(L, I - L, J - L)) acc += b[J * (2 * L + 1) + I] * x[J];
}
template <int L, int I, int... J>
double quarterTurnRow(const double* b, const double* x, std::integer_sequence<int, J...>) {
  double acc = 0.0;
  (quarterTurnTerm<L, I, J>(b, x, acc), ...);  // in column order
  return acc;
}
template <int L, int... I>
void quarterTurnRows(const double* b, const double* x, double* y, std::integer_sequence<int, I...>) {
  ((y[I] = quarterTurnRow<L, I>(b, x, std::make_integer_sequence<int, 2 * L + 1>())), ...);
}

// y = B^T x for one band's (2L+1)-square block b (row-major), i.e. y_i = sum_j b[j n + i] x_j, over the terms
// that can be nonzero only: about a quarter of the block (shQuarterTurnNonzero), unrolled at compile time.
template <int L>
void quarterTurnBand(const double* b, const double* x, double* y) {
  quarterTurnRows<L>(b, x, y, std::make_integer_sequence<int, 2 * L + 1>());
}

// out = M in (transpose: M^T in) with the fixed quarter turn, bands L .. B-1 (out[0] = in[0] for band 0).
template <int L, int B>
void applyQuarterTurnX(bool transpose, const double* in, double* out) {
  if constexpr (L == 0) {
    out[0] = in[0];
    applyQuarterTurnX<1, B>(transpose, in, out);
  } else if constexpr (L < B) {
    const QuarterTurnX& q = quarterTurnX();
    // M in = (M^T)^T in: the block applied is stored transposed.
    const double* blocks = transpose ? q.forward : q.transposed;
    quarterTurnBand<L>(blocks + shBlockOffset(L), in + L * L, out + L * L);
    applyQuarterTurnX<L + 1, B>(transpose, in, out);
  }
}

// The rotation of shRotate for B bands, given the cosines and sines of its zyz angles and the sign of det R.
template <int B>
void rotateZyz(const double cs[3][2], double sign, const double* in, double* out) {
  constexpr int n = B * B;
  double t0[n], t1[n];
  for (int i = 0; i < n; ++i) t0[i] = in[i];
  rotateZ<B>(cs[2][0], cs[2][1], t0);  // gamma
  applyQuarterTurnX<0, B>(false, t0, t1);
  rotateZ<B>(cs[1][0], cs[1][1], t1);  // beta
  applyQuarterTurnX<0, B>(true, t1, out);
  rotateZ<B>(cs[0][0], cs[0][1], out);  // alpha
  if (sign < 0.0)
    for (int l = 1; l < B; l += 2)
      for (int i = l * l; i < (l + 1) * (l + 1); ++i) out[i] = -out[i];
}

// (c, s) / |(c, s)|: the cosine and sine of the angle of the vector (c, s); (1, 0) for the zero vector.
void unitAngle(double& c, double& s) {
  const double r = std::sqrt(c * c + s * s);
  if (r > 0.0) {
    const double inv = 1.0 / r;
    c *= inv;
    s *= inv;
  } else {
    c = 1.0;
    s = 0.0;
  }
}

}  // namespace

void shRotate(int bands, const double r[3][3], const double* in, double* out) {
  assert(bands >= 1 && bands <= kMaxBands && in != out);
  double a[3][3];
  const double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                     r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
  const double sign = det < 0.0 ? -1.0 : 1.0;  // a reflection: rotate by -R, then the parity (-1)^l
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) a[i][j] = sign * r[i][j];
  // zyz Euler angles of a = Rz(alpha) Ry(beta) Rz(gamma), with beta in [0, pi]: a[0][2] = cos(alpha) sin(beta),
  // a[1][2] = sin(alpha) sin(beta), a[2][2] = cos(beta). Only their cosines and sines are needed, and they
  // are read off the matrix (no trigonometric call). gamma is then read off Ry(-beta) Rz(-alpha) a, which
  // keeps the product exact even where alpha is ill-determined (sin(beta) near 0).
  double ca = a[0][2], sa = a[1][2];
  const double sbRaw = std::sqrt(ca * ca + sa * sa);
  unitAngle(ca, sa);  // alpha = 0 at the poles
  double cb = a[2][2], sb = sbRaw;
  unitAngle(cb, sb);
  // Column 0 of Ry(-beta) Rz(-alpha) a = Rz(gamma) is (cos gamma, sin gamma, 0).
  const double z0 = ca * a[0][0] + sa * a[1][0], z1 = -sa * a[0][0] + ca * a[1][0];
  double cg = cb * z0 - sb * a[2][0], sg = z1;
  unitAngle(cg, sg);

  const double cs[3][2] = {{ca, sa}, {cb, sb}, {cg, sg}};
  switch (bands) {
    case 1:
      rotateZyz<1>(cs, sign, in, out);
      break;
    case 2:
      rotateZyz<2>(cs, sign, in, out);
      break;
    case 3:
      rotateZyz<3>(cs, sign, in, out);
      break;
    case 4:
      rotateZyz<4>(cs, sign, in, out);
      break;
    case 5:
      rotateZyz<5>(cs, sign, in, out);
      break;
    case 6:
      rotateZyz<6>(cs, sign, in, out);
      break;
    case 7:
      rotateZyz<7>(cs, sign, in, out);
      break;
    default:
      rotateZyz<8>(cs, sign, in, out);
      break;
  }
  static_assert(kMaxBands == 8, "one rotateZyz instance per band count");
}

void ShRotation::apply(const double* in, double* out) const {
  assert(in != out);
  out[0] = in[0];
  for (int l = 1; l < bands_; ++l) {
    const int n = 2 * l + 1;
    const int base = l * l;
    const double* b = &data_[shBlockOffset(l)];
    for (int i = 0; i < n; ++i) {
      double s = 0.0;
      for (int j = 0; j < n; ++j) s += b[i * n + j] * in[base + j];
      out[base + i] = s;
    }
  }
}

}  // namespace prt
