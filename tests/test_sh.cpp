// Spherical harmonics: closed forms, an independent implementation, orthonormality, rotations.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "test_util.h"

using namespace prt;
using testutil::kPi;

TEST(Sh, ClosedFormsBands0To2) {
  std::mt19937_64 rng(1);
  for (int t = 0; t < 200; ++t) {
    const auto d = testutil::randomUnit(rng);
    const double x = d[0], y = d[1], z = d[2];
    double yd[9];
    float yf[9];
    shEvaluate(3, x, y, z, yd);
    shEvaluate(3, float(x), float(y), float(z), yf);
    // Sloan, "Stupid Spherical Harmonics Tricks", appendix (Condon-Shortley phase).
    const double expect[9] = {0.5 * std::sqrt(1 / kPi),
                              -std::sqrt(3 / (4 * kPi)) * y,
                              std::sqrt(3 / (4 * kPi)) * z,
                              -std::sqrt(3 / (4 * kPi)) * x,
                              0.5 * std::sqrt(15 / kPi) * x * y,
                              -0.5 * std::sqrt(15 / kPi) * y * z,
                              0.25 * std::sqrt(5 / kPi) * (3 * z * z - 1),
                              -0.5 * std::sqrt(15 / kPi) * x * z,
                              0.25 * std::sqrt(15 / kPi) * (x * x - y * y)};
    for (int i = 0; i < 9; ++i) {
      EXPECT_NEAR(yd[i], expect[i], 1e-14) << "i=" << i;
      EXPECT_NEAR(yf[i], expect[i], 2e-6) << "i=" << i;
    }
  }
  // The constants the README quotes.
  double y[4];
  shEvaluate(2, 0.0, 1.0, 0.0, y);
  EXPECT_NEAR(y[1], -0.488603, 1e-6);
  EXPECT_NEAR(y[0], 0.282095, 1e-6);
}

// An independent evaluation through the C++17 special functions (std::assoc_legendre has no
// Condon-Shortley phase, so it is applied here) and spherical angles.
TEST(Sh, MatchesIndependentImplementationToBand8) {
  std::mt19937_64 rng(2);
  std::vector<double> y(kMaxCoefficients);
  for (int t = 0; t < 100; ++t) {
    const auto d = testutil::randomUnit(rng);
    shEvaluate(kMaxBands, d[0], d[1], d[2], y.data());
    const double theta = std::acos(d[2]), phi = std::atan2(d[1], d[0]);
    for (int l = 0; l < kMaxBands; ++l)
      for (int m = -l; m <= l; ++m) {
        const int am = std::abs(m);
        double fact = 1;
        for (int k = l - am + 1; k <= l + am; ++k) fact *= k;
        const double k = std::sqrt((2 * l + 1) / (4 * kPi) / fact);
        const double p = ((am % 2) ? -1.0 : 1.0) * std::assoc_legendre(l, am, std::cos(theta));
        double e = m == 0 ? k * p : std::sqrt(2.0) * k * p * (m > 0 ? std::cos(am * phi) : std::sin(am * phi));
        EXPECT_NEAR(y[shIndex(l, m)], e, 1e-11) << "l=" << l << " m=" << m;
      }
  }
}

TEST(Sh, QuadratureIsExactOnMoments) {
  SphereQuadrature q(16, 32, -1.0, 1.0);
  double area = 0, z2 = 0, x4 = 0, x2y2z2 = 0;
  for (int k = 0; k < q.size(); ++k) {
    area += q.w[k];
    z2 += q.w[k] * q.z[k] * q.z[k];
    x4 += q.w[k] * std::pow(q.x[k], 4);
    x2y2z2 += q.w[k] * q.x[k] * q.x[k] * q.y[k] * q.y[k] * q.z[k] * q.z[k];
  }
  EXPECT_NEAR(area, 4 * kPi, 1e-12);
  EXPECT_NEAR(z2, 4 * kPi / 3, 1e-12);
  EXPECT_NEAR(x4, 4 * kPi / 5, 1e-12);
  EXPECT_NEAR(x2y2z2, 4 * kPi / 105, 1e-12);
}

TEST(Sh, OrthonormalOverTheSphereToBand8) {
  const int n = shCount(kMaxBands);
  SphereQuadrature q(16, 32, -1.0, 1.0);
  std::vector<double> g(n * n, 0.0), y(n);
  for (int k = 0; k < q.size(); ++k) {
    shEvaluate(kMaxBands, q.x[k], q.y[k], q.z[k], y.data());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) g[i * n + j] += q.w[k] * y[i] * y[j];
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) EXPECT_NEAR(g[i * n + j], i == j ? 1.0 : 0.0, 1e-12) << i << "," << j;
}

TEST(Sh, ClampedCosineZonalClosedForms) {
  EXPECT_NEAR(clampedCosineZonal(0), std::sqrt(kPi) / 2, 1e-14);
  EXPECT_NEAR(clampedCosineZonal(1), std::sqrt(kPi / 3), 1e-14);
  EXPECT_NEAR(clampedCosineZonal(2), std::sqrt(5 * kPi) / 8, 1e-14);
  EXPECT_NEAR(clampedCosineZonal(3), 0.0, 1e-14);
  EXPECT_NEAR(clampedCosineZonal(4), -std::sqrt(kPi) / 16, 1e-14);
  EXPECT_NEAR(clampedCosineZonal(5), 0.0, 1e-14);
}

namespace {
void checkRotation(const double r[3][3], std::mt19937_64& rng) {
  ShRotation rot(kMaxBands, r);
  std::vector<double> yw(kMaxCoefficients), yrw(kMaxCoefficients), my(kMaxCoefficients);
  for (int t = 0; t < 20; ++t) {
    const auto w = testutil::randomUnit(rng);
    const double rw[3] = {r[0][0] * w[0] + r[0][1] * w[1] + r[0][2] * w[2], r[1][0] * w[0] + r[1][1] * w[1] + r[1][2] * w[2],
                          r[2][0] * w[0] + r[2][1] * w[1] + r[2][2] * w[2]};
    shEvaluate(kMaxBands, w[0], w[1], w[2], yw.data());
    shEvaluate(kMaxBands, rw[0], rw[1], rw[2], yrw.data());
    rot.apply(yw.data(), my.data());
    for (int i = 0; i < kMaxCoefficients; ++i) ASSERT_NEAR(my[i], yrw[i], 1e-11) << "i=" << i;
  }
}
}  // namespace

TEST(Sh, RotationMatchesDirectEvaluation) {
  std::mt19937_64 rng(3);
  for (int t = 0; t < 50; ++t) {
    double r[3][3];
    testutil::randomRotation(rng, r);
    checkRotation(r, rng);
  }
  const double identity[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  checkRotation(identity, rng);
  // Exact quarter turns and half turns (the recurrence's special cases at |m'| = l).
  const double zq[3][3] = {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}}, xh[3][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, -1}};
  checkRotation(zq, rng);
  checkRotation(xh, rng);
}

TEST(Sh, ReflectionMatchesDirectEvaluation) {
  std::mt19937_64 rng(4);
  for (int t = 0; t < 20; ++t) {
    double r[3][3];
    testutil::randomRotation(rng, r);
    for (int j = 0; j < 3; ++j) r[0][j] = -r[0][j];  // a mirror: det = -1
    checkRotation(r, rng);
  }
}

TEST(Sh, RotationIsOrthogonalAndComposes) {
  std::mt19937_64 rng(5);
  double a[3][3], b[3][3], ab[3][3];
  testutil::randomRotation(rng, a);
  testutil::randomRotation(rng, b);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) ab[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
  ShRotation ra(kMaxBands, a), rb(kMaxBands, b), rab(kMaxBands, ab);
  for (int l = 0; l < kMaxBands; ++l)
    for (int m = -l; m <= l; ++m)
      for (int mp = -l; mp <= l; ++mp) {
        double prod = 0, gram = 0;
        for (int k = -l; k <= l; ++k) {
          prod += ra.entry(l, m, k) * rb.entry(l, k, mp);
          gram += ra.entry(l, k, m) * ra.entry(l, k, mp);
        }
        EXPECT_NEAR(prod, rab.entry(l, m, mp), 1e-12);
        EXPECT_NEAR(gram, m == mp ? 1.0 : 0.0, 1e-12);
      }
}

TEST(Sh, QuarterTurnSparsityPattern) {
  // shRotate applies M(Rx(90)) only where shQuarterTurnNonzero says an entry can be nonzero: check that the
  // entries outside the pattern are zero and those inside are not, band by band, on the matrix ShRotation
  // builds by the Ivanic-Ruedenberg recurrence.
  const double rx[3][3] = {{1, 0, 0}, {0, 0, -1}, {0, 1, 0}};
  const ShRotation q(kMaxBands, rx);
  int inside = 0;
  for (int l = 0; l < kMaxBands; ++l)
    for (int m = -l; m <= l; ++m)
      for (int mp = -l; mp <= l; ++mp) {
        const double e = std::abs(q.entry(l, m, mp));
        if (shQuarterTurnNonzero(l, m, mp)) {
          ++inside;
          EXPECT_GT(e, 1e-3) << "l " << l << " m " << m << " m' " << mp;
        } else {
          EXPECT_LT(e, 1e-14) << "l " << l << " m " << m << " m' " << mp;
        }
      }
  EXPECT_EQ(inside, 1 + 175);  // band 0's single entry, and 175 of the 680 entries of bands 1-7
}

TEST(Sh, FastRotationMatchesTheMatrix) {
  std::mt19937_64 rng(6);
  std::vector<double> in(kMaxCoefficients), a(kMaxCoefficients), b(kMaxCoefficients);
  for (int t = 0; t < 200; ++t) {
    double r[3][3];
    testutil::randomRotation(rng, r);
    if (t % 3 == 1)
      for (int j = 0; j < 3; ++j) r[1][j] = -r[1][j];  // mirrors too
    if (t == 2) {                                      // beta = 0 and beta = pi: the Euler angles' degenerate cases
      const double zr[3][3] = {{0.6, -0.8, 0}, {0.8, 0.6, 0}, {0, 0, 1}};
      std::copy(&zr[0][0], &zr[0][0] + 9, &r[0][0]);
    }
    if (t == 5) {
      const double flip[3][3] = {{-0.6, 0.8, 0}, {0.8, 0.6, 0}, {0, 0, -1}};
      std::copy(&flip[0][0], &flip[0][0] + 9, &r[0][0]);
    }
    if (t == 8 || t == 11) {  // beta within 1e-9 of 0 or pi: alpha and gamma nearly degenerate
      const double eps = 1e-9, beta = t == 8 ? eps : kPi - eps;
      const double al = 0.7, ga = -2.1;
      const double rz1[3][3] = {{std::cos(al), -std::sin(al), 0}, {std::sin(al), std::cos(al), 0}, {0, 0, 1}};
      const double ry[3][3] = {{std::cos(beta), 0, std::sin(beta)}, {0, 1, 0}, {-std::sin(beta), 0, std::cos(beta)}};
      const double rz2[3][3] = {{std::cos(ga), -std::sin(ga), 0}, {std::sin(ga), std::cos(ga), 0}, {0, 0, 1}};
      double m[3][3] = {};
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          for (int k = 0; k < 3; ++k) m[i][j] += rz1[i][k] * ry[k][j];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          r[i][j] = 0;
          for (int k = 0; k < 3; ++k) r[i][j] += m[i][k] * rz2[k][j];
        }
    }
    for (double& c : in) c = std::normal_distribution<double>()(rng);
    for (int bands = 1; bands <= kMaxBands; ++bands) {
      ShRotation(bands, r).apply(in.data(), a.data());
      shRotate(bands, r, in.data(), b.data());
      for (int i = 0; i < bands * bands; ++i) ASSERT_NEAR(a[i], b[i], 1e-11) << "t " << t << " bands " << bands << " i " << i;
    }
  }
}

TEST(Sampling, SobolFirstPointsFormANet) {
  // The first 2^k points of the scrambled 2D Sobol sequence put exactly one point in each of the 2^k
  // elementary intervals of every shape [i/2^a, (i+1)/2^a) x [j/2^b, (j+1)/2^b), a + b = k.
  const int k = 8, n = 1 << k;
  const std::vector<double> p = scrambledSobol2D(n, 1234);
  for (int a = 0; a <= k; ++a) {
    const int b = k - a;
    std::vector<int> count(n, 0);
    for (int i = 0; i < n; ++i) {
      const int cx = int(p[2 * i] * (1 << a)), cy = int(p[2 * i + 1] * (1 << b));
      ++count[cx * (1 << b) + cy];
    }
    for (int c : count) ASSERT_EQ(c, 1) << "a=" << a;
  }
  // Different seeds give different points.
  EXPECT_NE(scrambledSobol2D(4, 1), scrambledSobol2D(4, 2));
}

TEST(Sampling, CosineHemisphereHasCosineDensity) {
  // E[z] = 2/3 and E[z^2] = 1/2 under p = cos(theta)/pi.
  const int n = 1 << 14;
  const std::vector<double> p = scrambledSobol2D(n, 7);
  double ez = 0, ez2 = 0;
  for (int i = 0; i < n; ++i) {
    double d[3];
    cosineHemisphere(p[2 * i], p[2 * i + 1], d);
    ASSERT_NEAR(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], 1.0, 1e-12);
    ASSERT_GE(d[2], 0.0);
    ez += d[2];
    ez2 += d[2] * d[2];
  }
  EXPECT_NEAR(ez / n, 2.0 / 3.0, 1e-4);
  EXPECT_NEAR(ez2 / n, 0.5, 1e-4);
}

TEST(Sampling, OrthonormalBases) {
  std::mt19937_64 rng(8);
  for (int t = 0; t < 2000; ++t) {
    auto n = testutil::randomUnit(rng);
    if (t == 0) n = {14.0 / 39, -22.0 / 39, -29.0 / 39};  // tangentFrame's singular direction: the fallback
    double t3[3], b3[3];
    if (t % 2)
      orthonormalBasis(n.data(), t3, b3);
    else
      tangentFrame(n.data(), t3, b3);
    auto dot = [](const double* a, const double* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    EXPECT_NEAR(dot(t3, t3), 1, 1e-12);
    EXPECT_NEAR(dot(b3, b3), 1, 1e-12);
    EXPECT_NEAR(dot(t3, b3), 0, 1e-12);
    EXPECT_NEAR(dot(t3, n.data()), 0, 1e-12);
    // right-handed: t x b = n
    const double c[3] = {t3[1] * b3[2] - t3[2] * b3[1], t3[2] * b3[0] - t3[0] * b3[2], t3[0] * b3[1] - t3[1] * b3[0]};
    EXPECT_NEAR(dot(c, n.data()), 1, 1e-12);
  }
}

TEST(Sampling, TangentFrameIsContinuousAtAxisNormals) {
  // Rounding-level perturbations of axis-aligned normals (n.z = 0 in particular, where Duff's basis jumps)
  // must give rounding-level changes of the frame.
  const double axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const auto& a : axes) {
    double t0[3], b0[3], t1[3], b1[3];
    tangentFrame(a, t0, b0);
    for (double eps : {1e-15, -1e-15}) {
      double p[3] = {a[0] + eps, a[1] - eps, a[2] + eps};
      const double l = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
      for (double& c : p) c /= l;
      tangentFrame(p, t1, b1);
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(t0[i], t1[i], 1e-12);
        EXPECT_NEAR(b0[i], b1[i], 1e-12);
      }
    }
  }
}
