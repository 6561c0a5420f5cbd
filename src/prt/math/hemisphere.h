// hemisphere.h - the two projections of a function on the hemisphere into spherical harmonics.
//
// A transfer function f lives on the hemisphere H around the normal (it is zero below the surface by
// construction). Two ways to turn it into coefficients of the basis of sh.h:
//
//  * standard projection: b_i = integral_H f Y_i dw. These are the full-sphere coefficients of the function
//    that is f on H and 0 on the other half. A dot product with full-sphere lighting coefficients l gives the
//    exact integral of (lighting x transfer) up to band truncation: integral_S2 L f = l . b. This is what a
//    renderer's sum_i l_i t_i needs.
//
//  * optimal projection (W. de Boer, "Optimal Spherical Harmonics Projection"): over H the Y_i are not
//    orthonormal, their Gram matrix is A_ij = integral_H Y_i Y_j dw. Projecting into the dual basis,
//    c = A^-1 b, gives the least-squares fit of f on H: it minimises integral_H (f - c.Y)^2 dw (the normal
//    equations of that least-squares problem are exactly A c = b). The reconstruction c.Y is far more
//    accurate on H (the unshadowed clamped cosine is reproduced exactly from 2 bands on), but it is
//    meaningless below the surface, and the lighting integral must be taken over H: l^T A c (= l . b).
//    A is badly conditioned at high bands (about 250 at 3 bands, 1.5e5 at 5, 3.5e9 at 8) so optimal
//    coefficients grow with the band count; A is built and solved in double precision.
//
// Frames: prtbake computes A once, for the canonical hemisphere z >= 0, and works in each vertex's tangent
// frame. With M(R) the SH rotation of sh.h, the Gram matrix of the hemisphere around n = R e_z is
// A_n = M(R) A_z M(R)^T, so the optimal coefficients in any frame are c = M(R) A_z^-1 b_local.
// A_z is exact (product Gauss-Legendre x trapezoid quadrature, exact for these polynomials), not sampled.
#pragma once

#include <cstddef>
#include <vector>

namespace prt {

// Dense symmetric matrices in row-major order, n x n.
struct DenseMatrix {
  int n = 0;
  std::vector<double> a;
  DenseMatrix() = default;
  explicit DenseMatrix(int size) : n(size), a(std::size_t(size) * size, 0.0) {}
  double& operator()(int i, int j) { return a[std::size_t(i) * n + j]; }
  double operator()(int i, int j) const { return a[std::size_t(i) * n + j]; }
};

// The Gram matrix of the first bands^2 SH over the zone z in [z0, z1] of the unit sphere.
// hemisphereGram(b) = sphereZoneGram(b, 0, 1) is A_z; sphereZoneGram(b, -1, 0) is the lower half.
DenseMatrix sphereZoneGram(int bands, double z0, double z1);
inline DenseMatrix hemisphereGram(int bands) { return sphereZoneGram(bands, 0.0, 1.0); }

// Cholesky factor L (lower triangular, A = L L^T). Returns false if A is not positive definite.
bool cholesky(const DenseMatrix& a, DenseMatrix* l);
// Solves A x = b given the Cholesky factor of A.
void choleskySolve(const DenseMatrix& l, const double* b, double* x);
// Eigenvalues of a symmetric matrix (cyclic Jacobi), ascending.
std::vector<double> symmetricEigenvalues(const DenseMatrix& a);

// Everything a bake needs about the canonical hemisphere at a given band count, computed once.
//
// Regularised optimal projection: with lambda > 0, c = (A_z + lambda I)^-1 b, the minimiser of
// integral_H (f - c.Y)^2 dw + lambda |c|^2 (ridge regression): it trades hemisphere error for smaller
// coefficients. Since M(R) is orthogonal, M(R) (A_z + lambda I) M(R)^T = A_n + lambda I, so the rotated
// coefficients are the regularised projection around n as well. lambda = 0 is the plain optimal projection.
struct HemisphereProjector {
  int bands = 0;
  double regularization = 0.0;  // lambda
  DenseMatrix gram;             // A_z
  DenseMatrix gramInverse;      // (A_z + lambda I)^-1 (from the Cholesky factor, in double precision)
  double condition = 0.0;       // lambda_max / lambda_min of A_z

  explicit HemisphereProjector(int bandCount, double lambda = 0.0);
  // c_local = (A_z + lambda I)^-1 b_local (bands^2 values each; may not alias).
  void optimal(const double* bLocal, double* cLocal) const;
};

}  // namespace prt
