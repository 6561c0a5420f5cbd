// vertex_fit.h - least-squares vertex values (Kavan, Bargteil and Sloan, "Least Squares Vertex Baking", EGSR
// 2011): the spatial twin of the optimal projection. A renderer interpolates vertex values x linearly across
// each triangle, f^(p) = sum_i x_i phi_i(p) with phi_i the hat (barycentric) functions; point sampling sets x_i
// to the transfer at vertex i, which is wrong wherever the transfer varies faster than the mesh. The least-
// squares fit minimises over the surface S
//     integral_S |f - f^|^2 dA + lambda x^T R x   <=>   (M + lambda R) x = r,
//     M_ij = integral_S phi_i phi_j dA,   r_i = integral_S phi_i f dA,
// per coefficient and channel: x = M^-1 r is the projection into the dual of the hat basis, as c = A^-1 b is
// for the SH on the hemisphere (de Boer). R is the graph Laplacian of the mesh's edges (sum over edges of
// (x_i - x_j)^2), which keeps the solution smooth where samples are few; lambda = smoothness x the mean diagonal
// of M.
//
// How. Per instance, K x (its vertex count) points spread by area over its triangles (stratified in the
// cumulative area, hashed from the seed: deterministic), each with the interpolated normal, are traced with
// the bake's `samples` rays as closest hits (so the fit traces K times the rays of a point bake at the same
// samples) and projected with the standard projection in the bake's frame. Points whose rays see back faces
// (more than a quarter of their hits) are inside or under other geometry: they are left out, and M and r are
// both Monte Carlo sums over the kept points, M_ij ~ (A / n) sum_p phi_i(p) phi_j(p), r_i ~ (A / n) sum_p
// phi_i(p) f(p), so buried regions pull nothing towards zero. Vertices at the same position with normals within
// 8 degrees (split for a UV seam, or by rounding) are welded for the fit, so seams do not open; a hard crease
// (a box's edge) keeps one value per side, since each side has its own hemisphere. One sparse LDL^T (Eigen) per instance, all
// coefficients and channels as right-hand sides. An optimal bake stores, per vertex, the c whose A_n c is the
// fitted b (engine_transfer.h, storedFromEngine).
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "prt/bake/bake.h"

namespace prt {

// Bakes scene with settings.fit = Fit::LeastSquares (bake.h dispatches here). Returns false with *error.
// With bounces, passes is the point bake of the same settings (Baker::run), whose gatherSource, the sum of the
// vertex passes 0..N-1 (bounce.h), each surface point gathers over its own rays as the lightmap texels do
// (point_tracer.h, BounceSource): the fit is then of the whole interreflected transfer, per channel.
// only (may be null): the instances to bake (bake()'s `instances`); the others keep zeros. tracer (may be null: one
// built from the scene): traces the points' rays (BakeTracing, bake.h).
bool bakeLeastSquares(const Scene& scene, const BakeSettings& settings, BakeResult* result, std::string* error, BakeProgress* progress,
                      BakeResult* passes = nullptr, const std::vector<uint8_t>* only = nullptr, const Tracer* tracer = nullptr);

// A point of an instance's triangle: the triangle and its barycentrics (of its three vertices, in order).
using SurfacePointOf = std::pair<uint32_t, std::array<double, 3>>;
// count points spread by area over instance's triangles, as the fit places them (deterministic in seed).
std::vector<SurfacePointOf> surfacePoints(const Scene& scene, size_t instance, size_t count, uint64_t seed);
// Whether two vertex normals at one position are one surface for the fits: both usable and within 8 degrees
// (the vertices' welding above; the lightmaps' seams, lightmap.h).
bool weldedNormals(const Vec3f& a, const Vec3f& b);

// The instance's world-space area.
double instanceArea(const Scene& scene, size_t instance);
// The transfer at those points, traced as the fit traces its own (standard projection, the bake's frame,
// settings.samples rays with another scramble): out[point][coefficient]; kept[point] = 0 for buried points.
// For measuring a bake's surface error (tests, bench).
bool surfaceTransfer(const Scene& scene, const BakeSettings& settings, size_t instance, const std::vector<SurfacePointOf>& points,
                     std::vector<float>* out, std::vector<uint8_t>* kept, std::string* error);

}  // namespace prt
