// The hemisphere Gram matrix and the optimal projection (de Boer).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "prt/math/hemisphere.h"
#include "prt/math/sampling.h"
#include "prt/math/sh.h"
#include "test_util.h"

using namespace prt;
using testutil::kPi;

TEST(Hemisphere, GramIsPositiveDefinite) {
  for (int bands = 1; bands <= kMaxBands; ++bands) {
    const DenseMatrix a = hemisphereGram(bands);  // (symmetric by construction: one triangle is computed)
    DenseMatrix l;
    EXPECT_TRUE(cholesky(a, &l)) << bands;
    const std::vector<double> ev = symmetricEigenvalues(a);
    EXPECT_GT(ev.front(), 0.0) << bands;
    EXPECT_LT(ev.back(), 1.0 + 1e-12) << bands;  // A_upper <= I since A_upper + A_lower = I
  }
  // Y_00 over half the sphere: 1/2.
  EXPECT_NEAR(hemisphereGram(1)(0, 0), 0.5, 1e-15);
}

TEST(Hemisphere, UpperPlusLowerIsIdentity) {
  for (int bands = 1; bands <= kMaxBands; ++bands) {
    const DenseMatrix up = sphereZoneGram(bands, 0.0, 1.0), lo = sphereZoneGram(bands, -1.0, 0.0);
    for (int i = 0; i < up.n; ++i)
      for (int j = 0; j < up.n; ++j) EXPECT_NEAR(up(i, j) + lo(i, j), i == j ? 1.0 : 0.0, 1e-13);
  }
}

TEST(Hemisphere, ConditionNumbersAsDocumented) {
  // The figures the README quotes; they show why A is built and solved in double precision.
  const double c3 = HemisphereProjector(3).condition, c5 = HemisphereProjector(5).condition, c8 = HemisphereProjector(8).condition;
  std::printf("cond(A) at 3, 5, 8 bands: %.4g %.4g %.4g\n", c3, c5, c8);
  EXPECT_GT(c3, 200);
  EXPECT_LT(c3, 300);
  EXPECT_GT(c5, 1.0e5);
  EXPECT_LT(c5, 2.0e5);
  EXPECT_GT(c8, 2.0e9);
  EXPECT_LT(c8, 5.0e9);
}

TEST(Hemisphere, InverseIsAnInverse) {
  for (int bands = 1; bands <= kMaxBands; ++bands) {
    const HemisphereProjector p(bands);
    const int n = p.gram.n;
    double worst = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int k = 0; k < n; ++k) s += p.gram(i, k) * p.gramInverse(k, j);
        worst = std::max(worst, std::abs(s - (i == j ? 1.0 : 0.0)));
      }
    // Residual grows with the condition number: cond * 1e-15 is the rounding scale.
    EXPECT_LT(worst, std::max(1e-12, p.condition * 1e-14)) << bands;
  }
}

namespace {
// Householder QR least squares: min || M c - r ||, M is rows x cols (row-major). Independent of the
// Cholesky / Gram route of hemisphere.cpp.
std::vector<double> leastSquaresQR(std::vector<double> m, std::vector<double> r, int rows, int cols) {
  for (int k = 0; k < cols; ++k) {
    double norm = 0;
    for (int i = k; i < rows; ++i) norm += m[i * cols + k] * m[i * cols + k];
    norm = std::sqrt(norm);
    const double alpha = m[k * cols + k] > 0 ? -norm : norm;
    std::vector<double> v(rows, 0.0);
    for (int i = k; i < rows; ++i) v[i] = m[i * cols + k];
    v[k] -= alpha;
    double vv = 0;
    for (int i = k; i < rows; ++i) vv += v[i] * v[i];
    if (vv == 0) continue;
    for (int j = k; j < cols; ++j) {
      double s = 0;
      for (int i = k; i < rows; ++i) s += v[i] * m[i * cols + j];
      for (int i = k; i < rows; ++i) m[i * cols + j] -= 2 * v[i] * s / vv;
    }
    double s = 0;
    for (int i = k; i < rows; ++i) s += v[i] * r[i];
    for (int i = k; i < rows; ++i) r[i] -= 2 * v[i] * s / vv;
  }
  std::vector<double> c(cols);
  for (int k = cols - 1; k >= 0; --k) {
    double s = r[k];
    for (int j = k + 1; j < cols; ++j) s -= m[k * cols + j] * c[j];
    c[k] = s / m[k * cols + k];
  }
  return c;
}

// A shadowed transfer on the upper hemisphere: a clamped cosine with a blocked wedge and a blocked cap.
double shadowedTransfer(double x, double y, double z) {
  if (z <= 0) return 0;
  if (x > 0.3 && y > -0.2) return 0;
  if (z > 0.9) return 0;
  return z;
}
}  // namespace

TEST(Hemisphere, OptimalProjectionIsTheLeastSquaresFit) {
  // On a quadrature of the upper hemisphere that is exact for products Y_i Y_j, the Gram matrix equals
  // A_z; then c = A^-1 b must equal the weighted least-squares fit computed by QR on the same points.
  SphereQuadrature q(48, 96, 0.0, 1.0);
  for (int bands = 1; bands <= 6; ++bands) {
    const int n = shCount(bands);
    const HemisphereProjector proj(bands);
    std::vector<double> b(n, 0.0), rows(size_t(q.size()) * n), rhs(q.size()), y(n);
    for (int k = 0; k < q.size(); ++k) {
      shEvaluate(bands, q.x[k], q.y[k], q.z[k], y.data());
      const double f = shadowedTransfer(q.x[k], q.y[k], q.z[k]), sw = std::sqrt(q.w[k]);
      for (int i = 0; i < n; ++i) {
        b[i] += q.w[k] * f * y[i];
        rows[size_t(k) * n + i] = sw * y[i];
      }
      rhs[k] = sw * f;
    }
    std::vector<double> c(n);
    proj.optimal(b.data(), c.data());
    const std::vector<double> ls = leastSquaresQR(rows, rhs, q.size(), n);
    double scale = 0;
    for (double v : ls) scale = std::max(scale, std::abs(v));
    for (int i = 0; i < n; ++i) EXPECT_NEAR(c[i], ls[i], 1e-13 * proj.condition * scale + 1e-12) << "bands " << bands << " i " << i;
  }
}

TEST(Hemisphere, OptimalReproducesTheClampedCosineFromTwoBands) {
  // f = max(0, z) is, on the upper hemisphere, exactly z = sqrt(4 pi / 3) Y_1,0. The optimal projection
  // recovers that exactly; the standard projection does not.
  for (int bands = 2; bands <= kMaxBands; ++bands) {
    const int n = shCount(bands);
    std::vector<double> b(n, 0.0), c(n);
    for (int l = 0; l < bands; ++l) b[shIndex(l, 0)] = clampedCosineZonal(l);
    HemisphereProjector(bands).optimal(b.data(), c.data());
    const double tol = bands <= 5 ? 1e-9 : 1e-5;  // cond(A) grows to 3.5e9 at 8 bands
    for (int i = 0; i < n; ++i) EXPECT_NEAR(c[i], i == shIndex(1, 0) ? std::sqrt(4 * kPi / 3) : 0.0, tol) << bands << " " << i;
  }
}
