// projection_error.h - how well the SH coefficients reproduce the traced transfer, per vertex.
//
// For each vertex the bake's own rays are traced again (same settings and seed: the bake is a pure
// function of them, bake.h) and the hemisphere L2 error of the reconstruction r(w) = c . Y(w) against the
// traced transfer T(w) = V(w) max(0, n.w) is estimated from the same cosine-distributed samples d_k
// (density cos(theta)/pi, so integral_H g dw ~ (pi/N) sum_k g(d_k) / cos(theta_k)):
//     E(c)^2 = (pi/N) sum_k (T(d_k) - c . Y(d_k))^2 / cos(theta_k),   |T|^2 = (pi/N) sum_k V(d_k) cos(theta_k),
// and the relative error is E / |T| (0 for a vertex that sees nothing, where T = 0 and c = 0).
// It is computed for three projections of the same samples: standard (c = b), optimal (c = A^-1 b, the
// least-squares minimiser of exactly this kind of error) and regularised optimal (c = (A + lambda I)^-1 b).
// Summaries aggregate over vertices: relative error = sqrt(sum E^2 / sum |T|^2), and the RMS coefficient
// norm |c|_2, which shows how optimal coefficients grow with the band count.
#pragma once

#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/scene/scene.h"

namespace prt {

struct ErrorSummary {
  size_t vertices = 0;
  double standard = 0, optimal = 0, regularized = 0;              // relative hemisphere L2 error
  double normStandard = 0, normOptimal = 0, normRegularized = 0;  // RMS |c|_2
};

struct ProjectionErrorResult {
  int bands = 0;
  double lambda = 0.0;                                // of the regularised column
  std::vector<float> standard, optimal, regularized;  // per global vertex: relative error
  std::vector<ErrorSummary> instances;
  ErrorSummary overall;
  BakeResult bake;  // the re-run bake (its coefficients)
};

// Re-traces scene with settings (the bake's projection and frame only matter for result->bake) and
// measures the three projections; lambda > 0 for the regularised one (else it equals the optimal one).
bool computeProjectionError(const Scene& scene, const BakeSettings& settings, double lambda, ProjectionErrorResult* result,
                            std::string* error);

}  // namespace prt
