// texture.h - glTF materials as the bake sees them (base colour, metallic, normal map, alpha mode, sidedness)
// and their textures, sampled as a renderer samples them.
//
// The loader (gltf_loader.h) fills Scene::materials for every glTF material and, when asked
// (LoadOptions::surfaces), each primitive's TEXCOORD_n and COLOR_0 and the decoded textures. Nothing here
// knows glTF's JSON.
//
// Sampling (glTF 2.0, 3.8 and 3.9; KHR_texture_transform):
//  * A texture coordinate (u, v) has (0, 0) at the top-left corner of the image (its first row) and (1, 1)
//    at the bottom-right; texel (x, y) covers [x, x + 1) / width x [y, y + 1) / height, its centre at
//    (x + 0.5) / width. The lookup is bilinear between the four nearest texel centres of the full-size
//    image (no mipmaps: the bake samples a texture at ray hits, one sample per ray, and averages many).
//  * Wrap modes per axis: REPEAT, CLAMP_TO_EDGE, MIRRORED_REPEAT, applied to the texel indices.
//  * KHR_texture_transform: uv' = T R S uv with the extension's matrices: u' = sx cos(r) u - sy sin(r) v + ox,
//    v' = sx sin(r) u + sy cos(r) v + oy; its texCoord overrides the textureInfo's.
//  * Base colour textures are sRGB-encoded: the loader decodes them to linear once (TextureImage::linear),
//    before filtering, as the spec says ("SHOULD be decoded before performing linear interpolation"). Alpha
//    and the metallic-roughness texture are linear.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace prt {

enum class AlphaMode { Opaque, Mask, Blend };
enum class Wrap { Repeat, ClampToEdge, MirroredRepeat };

// One texture as a material uses it.
struct TextureRef {
  int image = -1;    // index into Scene::images (decoded for this use); -1: none (or not decoded)
  int texCoord = 0;  // the TEXCOORD_n set, after KHR_texture_transform's override
  Wrap wrapS = Wrap::Repeat, wrapT = Wrap::Repeat;
  std::array<float, 6> transform{1, 0, 0, 0, 1, 0};  // u' = t[0] u + t[1] v + t[2], v' = t[3] u + t[4] v + t[5]
  bool used() const { return image >= 0; }
  void apply(float u, float v, float* uo, float* vo) const {
    *uo = transform[0] * u + transform[1] * v + transform[2];
    *vo = transform[3] * u + transform[4] * v + transform[5];
  }
};

struct Material {
  std::string name;                                  // the glTF material's name, or "materials[i]"
  std::array<float, 4> baseColorFactor{1, 1, 1, 1};  // linear RGBA
  float metallicFactor = 1.0f;                       // glTF's default
  bool metallicGiven = false;                        // the file sets metallicFactor (else the default 1 applies)
  TextureRef baseColorTexture;                       // sRGB RGB + linear alpha, decoded to linear RGBA
  TextureRef metallicRoughnessTexture;               // linear; metallic is its blue channel
  TextureRef normalTexture;                          // linear; tangent-space normals (normal_map.h), read for lightmaps
  float normalScale = 1.0f;                          // normalTexture.scale
  int baseColorTextureIndex = -1;                    // the glTF textures[] index (for messages), -1: none
  int metallicRoughnessTextureIndex = -1;
  int normalTextureIndex = -1;
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;
  bool doubleSided = false;
};

// A decoded image, linear float RGBA (4 per texel, rows from the top).
struct TextureImage {
  std::string name;  // where it came from (the image's URI or "images[i]"), for messages
  int width = 0, height = 0;
  std::vector<float> rgba;
  bool linear = false;  // RGB converted from sRGB (a base colour texture)
};

// The sRGB transfer function's inverse (IEC 61966-2-1): encoded value in [0, 1] to linear.
double srgbToLinear(double encoded);

// Bilinear lookup of image at (u, v) (already transformed) with the given wrap modes: out[0..3] RGBA.
void sampleTexture(const TextureImage& image, Wrap wrapS, Wrap wrapT, float u, float v, float out[4]);

}  // namespace prt
