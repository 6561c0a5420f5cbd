// gltf_writer.h - writes small glTF 2.0 scenes (.glb or .gltf with an embedded data: URI buffer).
//
// Used by tools/make_assets.cpp for the bundled sample scenes and by the tests to make scenes and broken
// files. Positions and normals are float VEC3, indices unsigned int; POSITION gets the min/max the spec
// requires. This is an authoring helper, not a general glTF writer.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "prt/gltf/glb.h"
#include "prt/scene/scene.h"

namespace prt {

struct GltfPrimitiveData {
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;     // empty: no NORMAL attribute
  std::vector<uint32_t> indices;  // empty: non-indexed
  int mode = 4;                   // glTF primitive mode (4 = TRIANGLES)
  std::vector<Vec2f> texcoords;   // empty: no TEXCOORD_0 (float VEC2)
  std::vector<Vec2f> texcoords1;  // empty: no TEXCOORD_1 (float VEC2; lightmap UVs)
  std::vector<Vec4f> colors;      // empty: no COLOR_0 (float VEC4)
  std::vector<Vec4f> tangents;    // empty: no TANGENT (float VEC4)
  int material = -1;              // index into GltfDocument::materials; -1: none
};

// A metallic-roughness material. baseColorTexture / metallicRoughnessTexture: an index into
// GltfDocument::images (each image gets a texture of its own), -1: none.
struct GltfMaterialData {
  std::string name;
  std::array<double, 4> baseColorFactor{1, 1, 1, 1};
  std::optional<double> metallicFactor;  // absent: glTF's default 1
  int baseColorTexture = -1, metallicRoughnessTexture = -1;
  int normalTexture = -1;  // an index into GltfDocument::images, as the others
  double normalScale = 1.0;
  std::string alphaMode;  // empty: not written (OPAQUE)
  std::optional<double> alphaCutoff;
  bool doubleSided = false;
};

// An image embedded in the buffer (a bufferView), its encoded bytes (PNG or JPEG) and its sampler's wrap modes.
struct GltfImageData {
  std::string bytes;
  std::string mimeType = "image/png";
  int wrapS = 10497, wrapT = 10497;
};

struct GltfNodeData {
  std::string name;
  int mesh = -1;
  std::vector<int> children;
  std::optional<std::array<double, 16>> matrix;  // column-major; exclusive with TRS
  std::optional<std::array<double, 3>> translation, scale;
  std::optional<std::array<double, 4>> rotation;  // quaternion x, y, z, w
};

struct GltfDocument {
  std::vector<std::vector<GltfPrimitiveData>> meshes;  // meshes[i] = its primitives
  std::vector<GltfNodeData> nodes;
  std::vector<GltfMaterialData> materials;
  std::vector<GltfImageData> images;     // image i is texture i, with sampler i
  std::vector<std::vector<int>> scenes;  // root nodes of each scene
  int defaultScene = 0;                  // -1: no "scene" property
  std::string generator = "prtbake";
};

// The document as .glb bytes (JSON chunk + BIN chunk).
std::string glbBytes(const GltfDocument& doc);
// The document as .gltf JSON text with the buffer as a base64 data: URI.
std::string gltfText(const GltfDocument& doc);

// Writes .glb or .gltf by the path's extension, atomically. Returns false with *error set on failure.
bool writeGltfFile(const GltfDocument& doc, const std::string& path, std::string* error);

}  // namespace prt
