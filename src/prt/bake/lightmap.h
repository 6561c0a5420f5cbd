// lightmap.h - per-texel transfer: SH lightmaps in a lightmap UV set, point-sampled or fitted in the dual of
// the bilinear basis.
//
// Layout. Each baked instance gets its own width x height texture in its primitive's UV set uvSet
// (TEXCOORD_1 by default, glTF's convention for lightmaps). Texel (x, y) is the square [x, x + 1) x [y, y + 1)
// of texel coordinates (U, V) = (u width, v height); row 0 is at v = 0, the top row of the image, as glTF
// maps texture coordinates to images. A GPU reconstructs the texture bilinearly with clamp-to-edge
// addressing: with U' = U - 1/2, x0 = floor(U'), fx = U' - x0 (and so for V),
//     f(u, v) = sum over the 2 x 2 texels (x0 + a, y0 + b) of (a ? fx : 1 - fx) (b ? fy : 1 - fy) t_(x0+a, y0+b),
// i.e. f = sum_t t phi_t(u, v) with phi_t the bilinear hat function centred on texel t (bilinearStencil).
// A texel holds what a vertex holds (bake.h): the stored coefficients of the bake's projection and frame
// (optimal: c about the texel's normal, whose engine coefficients are A_n c, engine_transfer.h), plus that
// normal, so a renderer turns texels into engine coefficients as it does vertices and then filters them.
//
// Which texels (coverTexels). Conservatively, as lightmappers rasterise (ands/lightmapper): a texel touched
// by a triangle in UV space (their intersection has positive area) belongs to the triangle that covers most
// of it (ties: the lower triangle index), and is baked at the centroid of that intersection, a point inside
// the triangle even when the texel's centre lies outside it. UV triangles that overlap would share texels,
// so uvProblem refuses them, with the overlap measured (slivers of at most kUvOverlapTolerance texels in all,
// which unwrappers leave where charts touch, only get a warning); so are UVs outside [0, 1] and a missing UV set.
//
// Filled fit (the default): each covered texel is traced at its point (point_tracer.h: the vertex bake's
// sampler, frames, origin offset; the projection applied as for vertices). A buried point (inside other
// geometry, e.g. under a box resting on the floor) gives no value: the texel is filled from its neighbours
// like a gutter, so it does not darken them. Point fit: the same, but a buried texel keeps its zero (plain
// point sampling, for comparisons).
//
// Least-squares fit (de Boer's closing proposal: the texel values are the projection of the transfer into
// the dual of the bilinear basis). Minimise over the instance's surface S
//     integral_S |f - sum_t x_t phi_t|^2 dA + lambda sum_(t,t') (x_t - x_t')^2 + mu sum_seams |f_A - f_B|^2
//  <=> (M + lambda R + mu G) x = r,   M_tt' = integral_S phi_t phi_t' dA,   r_t = integral_S phi_t f dA,
// f the standard coefficients (the engine's, b), per coefficient and channel, as for vertices (vertex_fit.h).
// M and r are Monte Carlo sums over surfaceSamples points in each texel, stratified (texelStratifiedPoints),
// each traced like a point fit's point; buried points are left out of both sums. R is the
// Laplacian of the texel grid's 4-neighbour pairs that share some point's 2 x 2 footprint (so the smoothness
// never couples distinct charts); lambda = smoothness x the mean diagonal of M. Seams (Iwanicki, "Lighting Technology of
// The Last of Us", 2013; ands/seamoptimizer): a mesh edge that two triangles share in space (same positions,
// normals within 8 degrees, as vertex welding) but not in UV space is sampled at 5 points per texel of its
// length, and each sample adds mu (phi_A - phi_B)(phi_A - phi_B)^T, phi_A and phi_B its two bilinear
// footprints, so that both sides filter to the same value; mu = kSeamWeight x the mean diagonal. Every texel
// some footprint reads is an unknown; one sparse LDL^T per texture (sparse_solve.h) with all coefficients and
// channels as right-hand sides. A texel's normal is the footprint-weighted mean of its points' normals; an
// optimal bake then stores, per texel, the c whose A_n c is the fitted b (engine_transfer.h). A signal that is
// itself bilinear in the texture is reproduced exactly (up to the smoothness term).
//
// Normal maps (normal_map.h; off with LightmapSettings::ignoreNormalMaps): a texel of a normal-mapped primitive is
// traced, projected and stored (its normal) for the mapped normal at its point (point_tracer.h; for least squares,
// at each of its points), so a renderer that reads the texels' normals shades with the normal map's normals.
//
// Bounces (bounce.h): the vertex bake runs its passes as ever; each texel's point (or each point of
// the least-squares fit) then gathers, over its own rays, rho(q) times the vertices' t^0 + ... + t^(N-1) at the
// hits (point_tracer.h, BounceSource), which is exactly passes 1..N at that point: one final gather, with no
// pass over the texels. Texels get the bake's channels (3 with coloured albedo).
//
// Gutters (fillGutters): texels no triangle covers are filled, up to `padding` texels around the charts, with
// the mean of their baked or filled 8-neighbours, ring by ring; buried texels first, whatever the padding. So
// every bilinear lookup at a point of the surface reads baked or filled texels (padding >= 1; tested), and the
// first mip levels (about log2(padding) of them) average gutter values, not empty texels, into a chart.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "prt/bake/bake.h"

namespace prt {

constexpr double kSeamWeight = 10.0;  // mu of the seam constraints, relative to the mean diagonal of M
// UV overlaps of at most this many texels in all (of the lightmap's size) are baked with a warning, larger ones refused.
constexpr double kUvOverlapTolerance = 0.25;

// A covered texel's bake point: the triangle claiming it (-1: none), barycentrics of the point in it, and the
// fraction of the texel the triangle covers.
struct TexelPoint {
  int32_t triangle = -1;
  std::array<double, 3> w{0, 0, 0};
  double coverage = 0.0;
};
// [y][x] TexelPoints of a primitive's UV set at width x height (conservative, see above); triangles with no
// area in UV space claim nothing (counted in zeroAreaTriangles).
struct TexelCoverage {
  int width = 0, height = 0;
  std::vector<TexelPoint> texels;
  size_t covered = 0, zeroAreaTriangles = 0;
};
TexelCoverage coverTexels(const Primitive& prim, int uvSet, int width, int height);

// Empty, or why prim's UV set uvSet cannot hold a lightmap: no such set (read with LoadOptions::texcoords),
// a coordinate outside [0, 1], or triangles that overlap in UV space (the overlap's area in texels of a
// width x height map and as a share of the UV area, and one pair of overlapping triangles) by more than
// kUvOverlapTolerance texels; a smaller overlap sets *warning (if not null). who names the primitive.
std::string uvProblem(const Primitive& prim, int uvSet, int width, int height, const std::string& who, std::string* warning = nullptr);
// The total area (in UV units) in which triangles overlap, and one overlapping pair (-1 if none). Once the total
// passes stopAbove, or after 2^28 pair tests (UVs piled on each other), it stops with what it found and sets
// *partial (if not null).
double uvOverlapArea(const Primitive& prim, int uvSet, int* triangleA, int* triangleB, bool* partial = nullptr, double stopAbove = 1e300);

// The 2 x 2 texels (y * width + x) and weights a bilinear lookup at (u, v) reads (clamp to edge; see above).
struct BilinearStencil {
  uint32_t texel[4];
  double weight[4];
};
BilinearStencil bilinearStencil(double u, double v, int width, int height);
// The lightmap's values at (u, v), bilinearly: out[channel * coefficients + coefficient].
void sampleLightmap(const Lightmap& map, double u, double v, double* out);
// The UV (set uvSet) of a point at barycentrics w of triangle tri.
std::array<double, 2> uvAt(const Primitive& prim, int uvSet, uint32_t tri, const std::array<double, 3>& w);

// A seam sample: two bilinear footprints that must filter to the same value.
struct SeamSample {
  BilinearStencil a, b;
};
// The seams of a primitive's UV set (see above): edges shared in space, with normals within 8 degrees at both
// ends, but not in UV space; 5 samples per texel of the longer side.
std::vector<SeamSample> seamSamples(const Primitive& prim, int uvSet, int width, int height);

// The points of a least-squares fit, stratified by texel: each texel's square is cut into a gx x gy grid of
// perTexel cells (gy the largest divisor of perTexel up to its square root), each cell gets one point, jittered
// (hashed from seed, texel and cell), and a point counts where it falls inside a triangle (triangles do not overlap: in at most one). Its
// Monte Carlo weight is its share of the surface: the cell's UV area times the triangle's world-space area over
// its UV area. Every texel so gets its own points (random points spread by area would leave some texels with
// one and others with seven), in triangle order.
struct SurfaceSample {
  uint32_t triangle;
  std::array<double, 3> w;
  double weight;
};
std::vector<SurfaceSample> texelStratifiedPoints(const Scene& scene, size_t instance, int uvSet, int width, int height, int perTexel,
                                                 uint64_t seed);

// The points of a least-squares fit: their footprints, whether they count (not buried), their values
// ([point][channel][coefficient], b in the bake's frame), normals ([point][3]) and Monte Carlo weights.
struct TexelSamples {
  std::vector<BilinearStencil> stencil;
  std::vector<uint8_t> kept;
  std::vector<float> values;
  std::vector<double> normal;
  std::vector<double> weight;
};
// The least-squares solve (see above) of the texels the samples' and seams' footprints read, into *map's
// coefficients (b; map->channels x map->coefficientCount per texel), normals and state (Baked); covered texels
// (cov) that no point's footprint reads are marked in *mustFill. False if the system cannot be factorised.
bool fitTexels(const TexelSamples& samples, const std::vector<SeamSample>& seams, double smoothness, const TexelCoverage& cov,
               Lightmap* map, std::vector<uint8_t>* mustFill);

// Fills the Empty texels of map: first those of `mustFill` (buried texels), then `padding` rings around
// the charts (see above). Jacobi passes, so the result does not depend on the order of texels.
void fillGutters(Lightmap* map, const std::vector<uint8_t>& mustFill, int padding);

// The names of a lightmap's channels in its EXR file: per colour channel and coefficient "t<i>" (one
// channel) or "R.t<i>", "G.t<i>", "B.t<i>"; then "N.X", "N.Y", "N.Z" (the normal) and "state" (TexelState).
std::vector<std::string> lightmapChannelNames(int coefficients, int channels);

// Empty, or what is wrong with the lightmap settings (naming the --lightmap option); with
// settings.lightmap.width == 0 always empty.
std::string lightmapSettingsProblem(const BakeSettings& settings);
// Empty, or the first instance whose UVs cannot hold a lightmap (uvProblem), naming its mesh, primitive
// and node, or a bake whose lightmaps would not fit in memory; the overlaps within the tolerance into *warnings.
std::string lightmapSceneProblem(const Scene& scene, const BakeSettings& settings, std::vector<std::string>* warnings = nullptr);

// Sharded (settings.shards > 1), shard i bakes the lightmaps of the instances shardRange(instances, i, n): whole
// textures, each the same as in a bake without shards.
// Bakes one lightmap per instance of the scene (of the shard's instances) into *out (instance order), with settings.lightmap, the
// bake's bands, samples, projection, frame, seed and origin offset. *rays: the rays traced. Returns false with
// *error (bad settings, a system that cannot be solved); the scene's UVs must have passed lightmapSceneProblem
// (bake() checks them before the vertices' bake). progress (may be null) counts the rays
// (samples x covered texels, x surfaceSamples for least squares), adding them to raysTotal.
// With bounces, gatherSource is the vertex bake's BakeResult::gatherSource and channels its channel count: each
// texel's point gathers them (point_tracer.h, BounceSource) and the lightmaps get those channels.
// only (may be null): the instances to bake (bake()'s `instances`); the others get empty lightmaps (no texels baked).
// tracer (may be null: one built from the scene): traces the texels' rays (BakeTracing, bake.h).
bool bakeLightmaps(const Scene& scene, const BakeSettings& settings, std::vector<Lightmap>* out, uint64_t* rays, std::string* error,
                   BakeProgress* progress = nullptr, int channels = 1, const std::vector<float>* gatherSource = nullptr,
                   const std::vector<uint8_t>* only = nullptr, const Tracer* tracer = nullptr);

}  // namespace prt
