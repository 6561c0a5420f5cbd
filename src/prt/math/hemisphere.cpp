// hemisphere.cpp - see hemisphere.h.
#include "prt/math/hemisphere.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "prt/math/sampling.h"
#include "prt/math/sh.h"

namespace prt {

DenseMatrix sphereZoneGram(int bands, double z0, double z1) {
  assert(bands >= 1 && bands <= kMaxBands);
  const int n = shCount(bands);
  // Products Y_i Y_j are polynomials of degree <= 2 (kMaxBands - 1) = 14 in (x, y, z): 16 Gauss points in
  // z and 32 trapezoid points in phi integrate them exactly (see SphereQuadrature).
  SphereQuadrature q(2 * kMaxBands, 4 * kMaxBands, z0, z1);
  DenseMatrix g(n);
  std::vector<double> y(n);
  for (int k = 0; k < q.size(); ++k) {
    shEvaluate(bands, q.x[k], q.y[k], q.z[k], y.data());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= i; ++j) g(i, j) += q.w[k] * y[i] * y[j];
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j) g(j, i) = g(i, j);
  return g;
}

bool cholesky(const DenseMatrix& a, DenseMatrix* l) {
  const int n = a.n;
  *l = DenseMatrix(n);
  for (int j = 0; j < n; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= (*l)(j, k) * (*l)(j, k);
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    (*l)(j, j) = ljj;
    for (int i = j + 1; i < n; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k) s -= (*l)(i, k) * (*l)(j, k);
      (*l)(i, j) = s / ljj;
    }
  }
  return true;
}

void choleskySolve(const DenseMatrix& l, const double* b, double* x) {
  const int n = l.n;
  std::vector<double> y(n);
  for (int i = 0; i < n; ++i) {
    double s = b[i];
    for (int k = 0; k < i; ++k) s -= l(i, k) * y[k];
    y[i] = s / l(i, i);
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = y[i];
    for (int k = i + 1; k < n; ++k) s -= l(k, i) * x[k];
    x[i] = s / l(i, i);
  }
}

std::vector<double> symmetricEigenvalues(const DenseMatrix& input) {
  DenseMatrix a = input;
  const int n = a.n;
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0.0;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) off += a(i, j) * a(i, j);
    if (off < 1e-300) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        if (a(p, q) == 0.0) continue;
        const double theta = (a(q, q) - a(p, p)) / (2.0 * a(p, q));
        const double t = std::copysign(1.0, theta) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; ++k) {  // columns p, q
          const double akp = a(k, p), akq = a(k, q);
          a(k, p) = c * akp - s * akq;
          a(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {  // rows p, q
          const double apk = a(p, k), aqk = a(q, k);
          a(p, k) = c * apk - s * aqk;
          a(q, k) = s * apk + c * aqk;
        }
      }
  }
  std::vector<double> ev(n);
  for (int i = 0; i < n; ++i) ev[i] = a(i, i);
  std::sort(ev.begin(), ev.end());
  return ev;
}

HemisphereProjector::HemisphereProjector(int bandCount, double lambda)
    : bands(bandCount), regularization(lambda), gram(hemisphereGram(bandCount)) {
  const int n = gram.n;
  DenseMatrix l, shifted = gram;
  for (int i = 0; i < n; ++i) shifted(i, i) += lambda;
  if (!cholesky(shifted, &l)) throw std::logic_error("hemisphere Gram matrix is not positive definite");
  gramInverse = DenseMatrix(n);
  std::vector<double> e(n), col(n);
  for (int j = 0; j < n; ++j) {
    std::fill(e.begin(), e.end(), 0.0);
    e[j] = 1.0;
    choleskySolve(l, e.data(), col.data());
    for (int i = 0; i < n; ++i) gramInverse(i, j) = col[i];
  }
  // Symmetrise the rounding away so A^-1 is exactly symmetric.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < i; ++j) gramInverse(i, j) = gramInverse(j, i) = 0.5 * (gramInverse(i, j) + gramInverse(j, i));
  const std::vector<double> ev = symmetricEigenvalues(gram);
  condition = ev.back() / ev.front();
}

void HemisphereProjector::optimal(const double* bLocal, double* cLocal) const {
  assert(bLocal != cLocal);
  const int n = gramInverse.n;
  for (int i = 0; i < n; ++i) {
    double s = 0.0;
    const double* row = &gramInverse.a[size_t(i) * n];
    for (int j = 0; j < n; ++j) s += row[j] * bLocal[j];
    cLocal[i] = s;
  }
}

}  // namespace prt
