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
