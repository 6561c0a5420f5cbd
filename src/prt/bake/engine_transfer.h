// engine_transfer.h - the coefficients an engine dots with its SH lighting, from what a bake stored.
//
// Shading with transfer is exit radiance = albedo / pi * sum_i l_i t_i, l the lighting's full-sphere SH
// coefficients in the bake's frame. That holds for standard coefficients b (the full-sphere SH of T). An
// optimal bake stores c = A_z^-1 b in each vertex's tangent frame, rotated to the bake's frame, whose
// reconstruction c.Y lives on the hemisphere H about the vertex normal n; its lighting integral is
// l^T A_n c = l . (A_n c) with A_n = M(R) A_z M(R)^T (hemisphere.h; R any rotation taking +z to n, n in the
// bake's frame as the bake computed it: bake.h, Frames). So the engine's coefficients are
//     b = A_n c    (an optimal or regularised bake: A_n c_reg), b as stored (a standard bake).
// For an unregularised optimal bake A_n c equals the standard estimate of the same rays up to rounding
// (about 1e-7 relative at 3 bands). Vertices without a usable normal keep their (zero) coefficients.
// Used by the renderer (render.h) and the baked glTF's attributes (gltf_baked.h), so both shade alike.
#pragma once

#include <vector>

#include "prt/bake/bake.h"

namespace prt {

// Full-band shading (outBands > bands). Lighting usually has more bands than the bake. A standard bake's
// b beyond its own bands is unknown (the lighting integral is truncated to them), but an optimal bake's
// reconstruction c.Y is a function on H, and its exact lighting integral with lighting of any band count L is
//     integral_H L(w) c.Y(w) dw = sum_j l_j (A_n^(L x B) c)_j,   A_n^(L x B) = M_L(R) A_z^(L x B) M_B(R)^T,
// A_z^(L x B) the first L^2 rows and B^2 columns of the hemisphere's Gram matrix (hemisphere.h; its entries do
// not depend on the band count). Since c.Y reproduces T on H far better than b's truncation does (an
// unoccluded vertex's max(0, n.w) exactly from 2 bands on), an optimal bake shaded with all the light's
// bands gets the shading integral far more accurately at the same storage (README, "Full-band shading").
// Cost: L^2 x B^2 multiply-adds and two SH rotations per vertex and channel, once per light.
//
// coefficients: [vertex][channel][coefficient] in instance order, the instances' ranges as the bake's.
// Returns the engine's coefficients of outBands bands (0: the bake's) in the same layout and frame: for
// an optimal bake b = A_n^(out x bake) c, for a standard one b truncated or padded with zeros.
std::vector<double> engineCoefficients(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels,
                                       Projection projection, Frame frame, const std::vector<float>& coefficients, int outBands = 0);

// The inverse for a least-squares fit (vertex_fit.h): per vertex the stored c of an optimal (regularised:
// lambda) bake whose engine coefficients are b: c = M(R) (A_z + lambda I)^-1 M(R)^T b; b itself otherwise.
// b: [vertex][channel][coefficient] of the bake's bands; replaced in place.
void storedFromEngine(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels, Projection projection,
                      double lambda, Frame frame, std::vector<float>* b);

// The same for one point with unit normal n in the bake's frame (lightmap texels, lightmap.h):
// out (outBands^2) = M(R) A_z^(out x bake) M(R)^T c, gram = hemisphereGram(max(bands, outBands)).
struct DenseMatrix;
struct HemisphereProjector;
void engineFromStoredAt(const DenseMatrix& gram, int bands, int outBands, const double n[3], const double* c, double* out);
// c = M(R) (A_z + lambda I)^-1 M(R)^T b in place (bands^2 values), the projector's bands and lambda.
void storedFromEngineAt(const HemisphereProjector& projector, const double n[3], double* b);

}  // namespace prt
