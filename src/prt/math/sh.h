// sh.h - real spherical harmonics: evaluation, rotation, and the clamped-cosine zonal harmonics.
//
// Convention (the only one in prtbake; the README repeats it):
//   * real, orthonormal over the unit sphere:  integral_S2 Y_i Y_j dw = delta_ij;
//   * Condon-Shortley phase included, as in D3DX, DirectXSH, google/spherical-harmonics and Filament:
//       Y_0,0  =  0.282095
//       Y_1,-1 = -0.488603 y      Y_1,0 = 0.488603 z      Y_1,1 = -0.488603 x
//       Y_2,-2 =  1.092548 xy     Y_2,-1 = -1.092548 yz   Y_2,0 = 0.315392 (3z^2 - 1)
//       Y_2,1  = -1.092548 xz     Y_2,2  = 0.546274 (x^2 - y^2)
//   * linear index i = l(l+1) + m; "N bands" means l = 0..N-1, N^2 coefficients;
//   * the formulas take a unit direction's plain Cartesian (x, y, z) in whatever frame the caller uses.
//     There is no axis swap for glTF's +Y up: z is simply the third coordinate.
//
// Definition (m > 0 / m = 0 / m < 0), with P_l^m the associated Legendre function including the
// Condon-Shortley factor (-1)^m and K_l^m = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!):
//   Y_l,m  = sqrt(2) K_l^m  cos(m phi)   P_l^m(cos theta)
//   Y_l,0  =         K_l^0               P_l^0(cos theta)
//   Y_l,-m = sqrt(2) K_l^m  sin(m phi)   P_l^m(cos theta)
// Evaluation avoids trigonometry: sin^m(theta) e^{i m phi} = (x + i y)^m for a unit vector, and
// P_l^m(z) = (1 - z^2)^{m/2} Q_l^m(z) with the polynomial Q_l^m from the standard three-term recurrence
//   Q_m^m = (-1)^m (2m-1)!!,  Q_{m+1}^m = (2m+1) z Q_m^m,
//   Q_l^m = ((2l-1) z Q_{l-1}^m - (l+m-1) Q_{l-2}^m) / (l-m).
// (Press et al., Numerical Recipes 3rd ed. section 6.7; Sloan, "Stupid Spherical Harmonics Tricks", 2008.)
#pragma once

#include <array>

namespace prt {

constexpr int kMaxBands = 8;                             // l = 0..7
constexpr int kMaxCoefficients = kMaxBands * kMaxBands;  // 64

constexpr int shIndex(int l, int m) { return l * (l + 1) + m; }
// Offset of band l's (2l+1)^2 block in a block-diagonal rotation: sum_{k<l} (2k+1)^2 = l (2l-1) (2l+1) / 3.
constexpr int shBlockOffset(int l) { return l * (2 * l - 1) * (2 * l + 1) / 3; }
constexpr int shCount(int bands) { return bands * bands; }

// Evaluates Y_0 .. Y_{bands^2-1} at the unit direction (x, y, z) into out[0 .. bands^2-1].
// Precondition: 1 <= bands <= kMaxBands, x^2 + y^2 + z^2 = 1 (not checked beyond an assert).
void shEvaluate(int bands, double x, double y, double z, double* out);
void shEvaluate(int bands, float x, float y, float z, float* out);

// The zonal coefficients z_l of the clamped cosine max(0, cos theta) about +z:
//   max(0, cos theta) = sum_l z_l Y_l,0,   z_l = 2 pi integral_0^1 Y_l,0(mu) mu dmu.
// z_0 = sqrt(pi)/2, z_1 = sqrt(pi/3), z_2 = sqrt(5 pi)/8, z_3 = 0, z_4 = -sqrt(pi)/16, ...
// (Ramamoorthi and Hanrahan, "An Efficient Representation for Irradiance Environment Maps", 2001.)
// Computed by exact Gauss-Legendre quadrature.
double clampedCosineZonal(int l);

// A rotation (or any orthogonal 3x3 matrix, including reflections) acting on SH coefficient vectors.
//
// For an orthogonal matrix R (row-major r[row][col]), the block-diagonal matrix M(R) satisfies
//   Y(R w) = M(R) Y(w)             for every direction w,
// so a function f(w) = c . Y(w) turned by R, g(w) = f(R^T w), has the coefficients M(R) c.
// Built band by band with the recurrence of Ivanic and Ruedenberg, "Rotation Matrices for Real
// Spherical Harmonics. Direct Determination by Recursion", J. Phys. Chem. 100 (1996) 6342 and the
// errata in J. Phys. Chem. A 102 (1998) 9099, in the basis without the Condon-Shortley phase, then
// conjugated by diag((-1)^m). A reflection (det R = -1) is handled as R = -R' with R' proper, since
// Y_l(-w) = (-1)^l Y_l(w).
class ShRotation {
 public:
  ShRotation(int bands, const double r[3][3]);
  int bands() const { return bands_; }
  // out = M(R) in (in and out: bands^2 coefficients; may not alias).
  void apply(const double* in, double* out) const;
  // Entry of M(R) in band l at (m, m'), -l <= m, m' <= l.
  double entry(int l, int m, int mp) const { return data_[shBlockOffset(l) + (m + l) * (2 * l + 1) + (mp + l)]; }

 private:
  int bands_;
  std::array<double, shBlockOffset(kMaxBands)> data_;  // fixed storage: no allocation per rotation
};

// Whether entry (m, m') of band l of M(Rx(90 degrees)), the quarter turn about x that shRotate uses, can be
// nonzero. Each Y_l,m is even or odd in x, in y and in z (by l, the sign of m and the parity of m), and
// Rx(90) maps (x, y, z) to (x, -z, y), which keeps the parity in x and swaps those in y and z, so it only
// connects Y_l,m and Y_l,m' of matching classes. Class of m: c = 2 [m < 0] + (|m| mod 2), i.e.
// cos-type even, cos-type odd, sin-type even, sin-type odd; then entry (m, m') can be nonzero only when
// c(m') = p_l(c(m)), with the involution p_l = (0 2 1 3) for even l and (3 1 2 0) for odd l. That leaves 44 of
// the 164 entries of bands 1-4 and 175 of 680 for bands 1-7 (checked against ShRotation in the tests).
constexpr bool shQuarterTurnNonzero(int l, int m, int mp) {
  const int c = 2 * (m < 0) + ((m < 0 ? -m : m) % 2), cp = 2 * (mp < 0) + ((mp < 0 ? -mp : mp) % 2);
  constexpr int evenL[4] = {0, 2, 1, 3}, oddL[4] = {3, 1, 2, 0};
  return cp == (l % 2 == 0 ? evenL[c] : oddL[c]);
}

// out = M(R) in for the same M(R) as ShRotation, computed faster for a single vector (without building the
// matrix): R = Rz(alpha) Ry(beta) Rz(gamma) (zyz Euler angles), Ry(beta) = Rx(-90) Rz(beta) Rx(90), so
// M(R) = M(Rz a) M(Rx 90)^T M(Rz b) M(Rx 90) M(Rz g), where rotations about z act on each (m, -m) pair as a
// 2x2 rotation by m * angle and M(Rx 90) is a fixed matrix computed once with ShRotation, applied over its
// possibly nonzero entries only (shQuarterTurnNonzero: about a quarter of each band's block, so some
// (2l+1)^2 / 2 multiply-adds per band for both quarter turns). The cosines and sines of the angles are read
// off R (no trigonometric call), those of m * angle follow by the angle-sum formulas. (Kautz, Sloan and
// Snyder, "Fast, Arbitrary BRDF Shading for Low-Frequency Lighting Using Spherical Harmonics", EGWR 2002,
// section 4.) in and out may not alias.
void shRotate(int bands, const double r[3][3], const double* in, double* out);

}  // namespace prt
