// albedo.h - what a surface point reflects and whether it is there: the diffuse albedo the interreflection
// passes multiply by (bounce.h) and the coverage that cuts alphaMode MASK surfaces out of visibility
// (trace.h), both from the glTF material as a renderer sees it (glTF 2.0, 3.9 and Appendix B):
//
//   baseColor = baseColorFactor x baseColorTexture(uv) x COLOR_0        (linear RGBA; texture.h samples)
//   metallic  = metallicFactor x metallicRoughnessTexture(uv).b
//   albedo    = baseColor.rgb x (1 - metallic)                          (AlbedoSource::Material)
//             = baseColor.rgb                                           (AlbedoSource::BaseColor)
//             = the constant grey                                       (AlbedoSource::Constant)
//   coverage  = baseColor.a
//
// The attributes are interpolated with the hit's barycentrics ((1 - u - v) at the triangle's first vertex),
// the textures looked up at the interpolated (and KHR_texture_transform-ed) coordinates: textured albedo
// at the hit point, not a per-triangle average. A primitive without a material has glTF's default material
// (base colour 1, metallicFactor 1): with AlbedoSource::Material it reflects no diffuse light, as does any
// material with metallicFactor 1 (glTF's default when the file does not say) and no metallic texture;
// albedoWarnings names them.
//
// Coverage: a MASK material's point is there when coverage >= alphaCutoff (glTF 3.9.4). OPAQUE and BLEND
// surfaces are always there: prtbake treats BLEND as opaque (a blended surface's coverage is a rendering
// choice; as an occluder, a window pane with alpha 0.3 blocks the sky in the bake).
#pragma once

#include <string>
#include <vector>

#include "prt/scene/scene.h"

namespace prt {

enum class AlbedoSource { Material, BaseColor, Constant };
const char* toString(AlbedoSource a);  // "material", "base-color", "constant" (fromString: settings.h)

// The interpolated surface attributes of a point of a triangle (barycentrics u, v as Embree gives them).
struct SurfacePoint {
  Vec2f uv[2]{{0, 0}, {0, 0}};  // TEXCOORD_0, TEXCOORD_1 (zero where the primitive has none)
  Vec4f color{1, 1, 1, 1};      // COLOR_0, or 1
};
SurfacePoint surfacePoint(const Primitive& prim, unsigned triangle, float u, float v);
// The attributes at one vertex.
SurfacePoint vertexPoint(const Primitive& prim, uint32_t vertex);

// The material's base colour (linear RGBA) at a point; a primitive without material: white.
void baseColorAt(const Scene& scene, const Primitive& prim, const SurfacePoint& sp, float rgba[4]);

// Whether a point of a MASK primitive is cut out (coverage below its material's alphaCutoff). Always false
// for OPAQUE and BLEND.
bool cutOut(const Scene& scene, const Primitive& prim, unsigned triangle, float u, float v);
// Whether any instanced primitive of the scene has a MASK material (its rays then need the cut-out test).
bool isMasked(const Scene& scene, const Primitive& prim);

struct AlbedoSettings {
  AlbedoSource source = AlbedoSource::Material;
  double constant = 0.5;  // AlbedoSource::Constant's grey, in [0, 1]
};

// The diffuse albedo (linear RGB) at a point.
void albedoAt(const Scene& scene, const AlbedoSettings& a, const Primitive& prim, const SurfacePoint& sp, float rgb[3]);

// Whether every albedo value the scene's instances can give is grey (R = G = B): the constant source; else
// the factors, the base colour textures' texels and the COLOR_0 values of every instanced primitive.
bool albedoIsGrey(const Scene& scene, const AlbedoSettings& a);

// For AlbedoSource::Material: the materials (and material-less primitives) of instanced primitives that
// reflect no diffuse light because they are fully metallic, as user-facing warnings.
std::vector<std::string> albedoWarnings(const Scene& scene, const AlbedoSettings& a);

}  // namespace prt
