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

// coefficients: [vertex][channel][coefficient] in instance order, the instances' ranges as the bake's;
// returns the engine's coefficients in the same layout and frame.
std::vector<double> engineCoefficients(const Scene& scene, const std::vector<InstanceRange>& instances, int bands, int channels,
                                       Projection projection, Frame frame, const std::vector<float>& coefficients);

}  // namespace prt
