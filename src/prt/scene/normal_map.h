// normal_map.h - normal maps as the lightmaps' bake reads them: tangent frames (glTF's TANGENT, or generated
// as glTF asks) and the normal-mapped normal at a point of a triangle.
//
// glTF 2.0 (3.7.2.1, 3.9.3): TANGENT holds "XYZW vertex tangents where the XYZ portion is normalized, and the
// W component is a sign value (-1 or +1) indicating handedness of the tangent basis"; the bitangent is
// cross(normal, tangent.xyz) * w; "when tangents are not specified, client implementations SHOULD calculate
// tangents using default MikkTSpace algorithms with the specified vertex positions, normals, and texture
// coordinates associated with the normal texture". A normalTexture texel (r, g, b) is the tangent-space normal
//     scaledNormal = normalize((2 (r, g, b) - 1) * (scale, scale, 1)),
// i.e. n = normalize(x T + y B + z N) with (x, y, z) that vector, T, B, N the tangent frame at the point.
//
// Tangents are kept per corner (Primitive::tangents, 3 per triangle), so that a vertex shared by UV charts of
// opposite handedness (a mirror line) has one tangent per side, as MikkTSpace splits such a vertex.
//
// generateTangents follows MikkTSpace's construction (M. Mikkelsen, "Simulation of Wrinkled Surfaces
// Revisited", 2008): per triangle, the UV-gradient directions of positions P and coordinates (u, v)
//     dP/du = (dv2 e1 - dv1 e2) / d,   dP/dv = (du1 e2 - du2 e1) / d,   d = du1 dv2 - du2 dv1,
// e1 = P1 - P0, e2 = P2 - P0, (du1, dv1), (du2, dv2) the UV edges; at each corner both are projected on the plane of
// the corner's vertex normal, normalised, weighted by the corner's angle and summed over the corners of the same
// vertex whose triangles have the same orientation in UV space (the sign of d); each corner then takes its group's
// sum, projected again and normalised, and w = +1 where (N x T) . (the summed dP/dv) >= 0, else -1. Triangles
// without UV area (d = 0) add nothing and take their vertices' groups of positive orientation. MikkTSpace also
// splits a vertex's fan where its faces' tangents differ by more than its angle thresholds; that is left out
// (real assets split such vertices in UV space already), so its tangents and these agree where a vertex's fan is
// smooth in UV space, which the tests check on planes, mirrored charts and a cylinder's seam, not against its code.
#pragma once

#include <array>
#include <cstdint>

#include "prt/scene/scene.h"

namespace prt {

// Fills prim.tangents (3 per triangle) from prim's normals and its UV set uvSet (0 or 1), as described above.
// Precondition: prim.normals and prim.texcoords[uvSet] have one entry per position.
void generateTangents(Primitive& prim, int uvSet);

// Whether prim is normal-mapped in scene: its material has a decoded normalTexture and prim has tangents, normals
// and the texture's UV set.
bool hasNormalMap(const Scene& scene, const Primitive& prim);

// The normal-mapped unit normal at barycentrics w of triangle tri, in the primitive's own coordinates (see above:
// N the interpolated vertex normal, T the interpolated corner tangents made orthogonal to N, w the sign of the
// interpolated handedness; the texture looked up bilinearly at the point's UV, texture.h). False (out untouched)
// when prim is not normal-mapped or the frame or the result has no direction.
bool mappedNormal(const Scene& scene, const Primitive& prim, uint32_t tri, const std::array<double, 3>& w, double out[3]);

}  // namespace prt
