// sampling.h - deterministic sample points, hemisphere mappings, tangent frames and quadrature rules.
//
// Everything here is a pure function of its arguments (no global state), so a bake is a pure function of
// its input, its settings and its seed.
#pragma once

#include <cstdint>
#include <vector>

namespace prt {

// ---- hashing -----------------------------------------------------------------------------------------
// A 64-bit finalizer (splitmix64 / Stafford's "Mix13"): a bijection with full avalanche.
inline uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}
inline uint64_t hashCombine(uint64_t a, uint64_t b) { return mix64(a ^ mix64(b + 0x9e3779b97f4a7c15ull)); }
// A double in [0, 1) from the top 53 bits of a hash.
inline double hashToUnit(uint64_t h) { return double(h >> 11) * (1.0 / 9007199254740992.0); }

// Morton (Z-order) code of two 16-bit coordinates: their bits interleaved, x in the even bits. Sorting by it
// visits the cells of any aligned 2^k x 2^k grid one after the other, each cell's points in one run.
inline uint32_t morton2(uint32_t x, uint32_t y) {
  auto spread = [](uint32_t v) {
    v &= 0xffffu;
    v = (v | (v << 8)) & 0x00ff00ffu;
    v = (v | (v << 4)) & 0x0f0f0f0fu;
    v = (v | (v << 2)) & 0x33333333u;
    return (v | (v << 1)) & 0x55555555u;
  };
  return spread(x) | (spread(y) << 1);
}

// ---- low-discrepancy points ----------------------------------------------------------------------------
// The first two dimensions of the Sobol sequence: dimension 0 is the van der Corput radical inverse in
// base 2, dimension 1 uses the generator matrix of the primitive polynomial x + 1. The first 2^k points form
// a (0, k, 2)-net: every elementary box of area 2^-k holds exactly one point. (Sobol 1967; the compact
// form of dimension 1 is from Kollig and Keller, "Efficient Multidimensional Sampling", 2002.)
uint32_t sobolDim0(uint32_t index);
uint32_t sobolDim1(uint32_t index);

// Owen scrambling by hashing (Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020): a random
// nested uniform permutation of the binary digits, which keeps the net property and randomises the points.
uint32_t owenScramble(uint32_t x, uint32_t seed);

// count points of the Owen-scrambled 2D Sobol sequence in [0,1)^2, as (u, v) pairs: out[2k], out[2k+1].
std::vector<double> scrambledSobol2D(uint32_t count, uint64_t seed);

// ---- hemisphere mappings ------------------------------------------------------------------------------
// Shirley and Chiu's concentric map from the unit square to the unit disk ("A Low Distortion Map Between
// Disk and Square", 1997), then Malley's method: lifting a uniform disk point to the hemisphere,
// z = sqrt(1 - r^2), gives directions with density cos(theta) / pi about +z. The map is area preserving
// and low-distortion, so a stratified square gives a stratified hemisphere.
void concentricDisk(double u, double v, double* dx, double* dy);
void cosineHemisphere(double u, double v, double dir[3]);

// ---- frames --------------------------------------------------------------------------------------------
// An orthonormal right-handed basis (t, b, n) with n the given unit vector, continuous except at n.z = -1
// (Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017).
// Note: discontinuous across the whole plane n.z = 0 (the branch on sign(n.z)), so axis-aligned normals in
// that plane get one of two very different bases depending on the sign of a rounding error.
void orthonormalBasis(const double n[3], double t[3], double b[3]);

// An orthonormal right-handed basis (t, b, n) that is continuous in n everywhere except near one fixed,
// generic direction (no axis, no simple diagonal), so that normals perturbed by rounding get bases
// perturbed by rounding. It is the branch-free form of Frisvad's basis ("Building an Orthonormal Basis
// from a 3D Unit Vector Without Normalization", JGT 16(3), 2012), singular only at n' = -z, applied to
// n' = R0 n for a fixed rotation R0, and rotated back. Within 1e-4 rad of the singular direction it falls
// back to orthonormalBasis.
void tangentFrame(const double n[3], double t[3], double b[3]);

// ---- quadrature ----------------------------------------------------------------------------------------
// n-point Gauss-Legendre rule on [a, b]: exact for polynomials of degree <= 2n - 1. Nodes from Newton's
// iteration on P_n with the Chebyshev-like initial guess (Press et al., Numerical Recipes, 4.6).
class GaussLegendre {
 public:
  GaussLegendre(int n, double a, double b);
  int size() const { return static_cast<int>(nodes_.size()); }
  double node(int i) const { return nodes_[i]; }
  double weight(int i) const { return weights_[i]; }

 private:
  std::vector<double> nodes_, weights_;
};

// A product rule for integrals over a spherical zone {z in [z0, z1]}: Gauss-Legendre in z = cos(theta) and
// the trapezoid rule in phi (exact for trigonometric polynomials of degree < phiCount). It integrates any
// polynomial in (x, y, z) of total degree <= min(2 zCount - 1, phiCount - 1) exactly, which covers products
// of two spherical harmonics of band < kMaxBands with zCount >= kMaxBands and phiCount >= 2 kMaxBands.
struct SphereQuadrature {
  std::vector<double> x, y, z, w;
  SphereQuadrature(int zCount, int phiCount, double z0, double z1);
  int size() const { return static_cast<int>(w.size()); }
};

}  // namespace prt
