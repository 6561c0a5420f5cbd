// projection_error.cpp - see projection_error.h.
#include "prt/bake/projection_error.h"
#include "prt/math/vec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "prt/math/hemisphere.h"
#include "prt/math/sh.h"

namespace prt {

namespace {

struct Accum {
  double e2[3] = {0, 0, 0}, t2 = 0, n2[3] = {0, 0, 0};
  size_t count = 0;
};

ErrorSummary summarize(const Accum& a) {
  ErrorSummary s;
  s.vertices = a.count;
  const double t = a.t2 > 0 ? a.t2 : 1.0;
  s.standard = std::sqrt(a.e2[0] / t);
  s.optimal = std::sqrt(a.e2[1] / t);
  s.regularized = std::sqrt(a.e2[2] / t);
  const double n = a.count ? double(a.count) : 1.0;
  s.normStandard = std::sqrt(a.n2[0] / n);
  s.normOptimal = std::sqrt(a.n2[1] / n);
  s.normRegularized = std::sqrt(a.n2[2] / n);
  return s;
}
}  // namespace

bool computeProjectionError(const Scene& scene, const BakeSettings& settings, double lambda, ProjectionErrorResult* result,
                            std::string* error) {
  *result = ProjectionErrorResult();
  const std::string bad = settingsProblem(settings);
  if (!bad.empty()) {
    *error = bad;
    return false;
  }
  if (!(lambda >= 0.0) || !std::isfinite(lambda)) {
    *error = "--lambda must be finite and >= 0";
    return false;
  }
  const int bands = settings.bands, nc = shCount(bands), n = settings.samples;
  const HemisphereSamples samples(bands, n, settings.seed, settings.sampler);
  const HemisphereProjector optimal(bands), regularized(bands, lambda);
  // Y_i(d_k) and cos(theta_k).
  std::vector<double> y(samples.table.size());
  for (size_t i = 0; i < y.size(); ++i) y[i] = samples.table[i] * n / kPi;
  std::vector<double> cosTheta(n);
  for (int k = 0; k < n; ++k) cosTheta[k] = samples.directions[3 * size_t(k) + 2];

  const size_t total = scene.vertexCount();
  std::vector<float> perVertex[3];
  for (auto& v : perVertex) v.assign(total, 0.0f);
  std::vector<double> e2(total * 3, 0.0), t2(total, 0.0), n2(total * 3, 0.0);

  const VisibilityObserver observer = [&](size_t v, const double(*)[3], const uint8_t* occluded) {
    double b[kMaxCoefficients] = {}, c[3][kMaxCoefficients];
    double norm = 0.0;
    for (int k = 0; k < n; ++k) {
      if (occluded[k]) continue;
      norm += cosTheta[k];
      for (int i = 0; i < nc; ++i) b[i] += samples.table[size_t(k) * nc + i];
    }
    norm *= kPi / n;
    std::copy(b, b + nc, c[0]);
    optimal.optimal(b, c[1]);
    regularized.optimal(b, c[2]);
    double err[3] = {0, 0, 0};
    for (int k = 0; k < n; ++k) {
      const double t = occluded[k] ? 0.0 : cosTheta[k];
      const double* yk = &y[size_t(k) * nc];
      for (int p = 0; p < 3; ++p) {
        double r = 0.0;
        for (int i = 0; i < nc; ++i) r += c[p][i] * yk[i];
        err[p] += (t - r) * (t - r) / cosTheta[k];
      }
    }
    t2[v] = norm;
    for (int p = 0; p < 3; ++p) {
      err[p] *= kPi / n;
      e2[v * 3 + p] = err[p];
      double cn = 0.0;
      for (int i = 0; i < nc; ++i) cn += c[p][i] * c[p][i];
      n2[v * 3 + p] = cn;
      perVertex[p][v] = norm > 0 ? float(std::sqrt(err[p] / norm)) : 0.0f;
    }
  };
  if (!bake(scene, settings, &result->bake, error, nullptr, &observer)) return false;

  result->bands = bands;
  result->lambda = lambda;
  result->standard = std::move(perVertex[0]);
  result->optimal = std::move(perVertex[1]);
  result->regularized = std::move(perVertex[2]);
  Accum all;
  for (const InstanceRange& r : result->bake.instances) {
    Accum a;
    for (size_t v = r.firstVertex; v < r.firstVertex + r.vertexCount; ++v) {
      for (int p = 0; p < 3; ++p) {
        a.e2[p] += e2[v * 3 + p];
        a.n2[p] += n2[v * 3 + p];
      }
      a.t2 += t2[v];
      ++a.count;
    }
    result->instances.push_back(summarize(a));
    for (int p = 0; p < 3; ++p) {
      all.e2[p] += a.e2[p];
      all.n2[p] += a.n2[p];
    }
    all.t2 += a.t2;
    all.count += a.count;
  }
  result->overall = summarize(all);
  return true;
}

}  // namespace prt
