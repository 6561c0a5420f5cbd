// gltf_writer.cpp - see gltf_writer.h.
#include "prt/testing/gltf_writer.h"

#include <nlohmann/json.hpp>

#include <cstring>

#include "prt/files/output.h"

namespace prt {

namespace {

using nlohmann::json;

void appendBytes(std::string& bin, const void* p, size_t n) {
  bin.append(static_cast<const char*>(p), n);
  while (bin.size() % 4) bin.push_back('\0');
}

// The glTF JSON and its binary buffer (not yet attached to a buffer URI or a GLB chunk).
json buildJson(const GltfDocument& doc, std::string* bin) {
  json j;
  j["asset"] = {{"version", "2.0"}, {"generator", doc.generator}};
  json views = json::array(), accessors = json::array(), meshes = json::array();
  auto addView = [&](const void* p, size_t n, int target) {
    const size_t offset = bin->size();
    appendBytes(*bin, p, n);
    json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", n}};
    if (target) v["target"] = target;
    views.push_back(v);
    return int(views.size() - 1);
  };
  for (const auto& mesh : doc.meshes) {
    json prims = json::array();
    for (const GltfPrimitiveData& p : mesh) {
      json attrs;
      {
        const int view = addView(p.positions.data(), p.positions.size() * sizeof(Vec3f), 34962);
        std::array<float, 3> lo{0, 0, 0}, hi{0, 0, 0};
        if (!p.positions.empty()) lo = hi = {p.positions[0][0], p.positions[0][1], p.positions[0][2]};
        for (const Vec3f& v : p.positions)
          for (int c = 0; c < 3; ++c) {
            lo[c] = std::min(lo[c], v[c]);
            hi[c] = std::max(hi[c], v[c]);
          }
        accessors.push_back(
            {{"bufferView", view}, {"componentType", 5126}, {"count", p.positions.size()}, {"type", "VEC3"}, {"min", lo}, {"max", hi}});
        attrs["POSITION"] = accessors.size() - 1;
      }
      if (!p.normals.empty()) {
        const int view = addView(p.normals.data(), p.normals.size() * sizeof(Vec3f), 34962);
        accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.normals.size()}, {"type", "VEC3"}});
        attrs["NORMAL"] = accessors.size() - 1;
      }
      if (!p.texcoords.empty()) {
        const int view = addView(p.texcoords.data(), p.texcoords.size() * sizeof(Vec2f), 34962);
        accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.texcoords.size()}, {"type", "VEC2"}});
        attrs["TEXCOORD_0"] = accessors.size() - 1;
      }
      if (!p.texcoords1.empty()) {
        const int view = addView(p.texcoords1.data(), p.texcoords1.size() * sizeof(Vec2f), 34962);
        accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.texcoords1.size()}, {"type", "VEC2"}});
        attrs["TEXCOORD_1"] = accessors.size() - 1;
      }
      if (!p.tangents.empty()) {
        const int view = addView(p.tangents.data(), p.tangents.size() * sizeof(Vec4f), 34962);
        accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.tangents.size()}, {"type", "VEC4"}});
        attrs["TANGENT"] = accessors.size() - 1;
      }
      if (!p.colors.empty()) {
        const int view = addView(p.colors.data(), p.colors.size() * sizeof(Vec4f), 34962);
        accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.colors.size()}, {"type", "VEC4"}});
        attrs["COLOR_0"] = accessors.size() - 1;
      }
      json prim = {{"attributes", attrs}, {"mode", p.mode}};
      if (p.material >= 0) prim["material"] = p.material;
      if (!p.indices.empty()) {
        const int view = addView(p.indices.data(), p.indices.size() * sizeof(uint32_t), 34963);
        accessors.push_back({{"bufferView", view}, {"componentType", 5125}, {"count", p.indices.size()}, {"type", "SCALAR"}});
        prim["indices"] = accessors.size() - 1;
      }
      prims.push_back(prim);
    }
    meshes.push_back({{"primitives", prims}});
  }
  json nodes = json::array();
  for (const GltfNodeData& n : doc.nodes) {
    json jn = json::object();
    if (!n.name.empty()) jn["name"] = n.name;
    if (n.mesh >= 0) jn["mesh"] = n.mesh;
    if (!n.children.empty()) jn["children"] = n.children;
    if (n.matrix) jn["matrix"] = *n.matrix;
    if (n.translation) jn["translation"] = *n.translation;
    if (n.rotation) jn["rotation"] = *n.rotation;
    if (n.scale) jn["scale"] = *n.scale;
    nodes.push_back(jn);
  }
  json materials = json::array(), images = json::array(), textures = json::array(), samplers = json::array();
  for (const GltfMaterialData& m : doc.materials) {
    json pbr = {{"baseColorFactor", m.baseColorFactor}};
    if (m.metallicFactor) pbr["metallicFactor"] = *m.metallicFactor;
    if (m.baseColorTexture >= 0) pbr["baseColorTexture"] = {{"index", m.baseColorTexture}};
    if (m.metallicRoughnessTexture >= 0) pbr["metallicRoughnessTexture"] = {{"index", m.metallicRoughnessTexture}};
    json jm = {{"pbrMetallicRoughness", pbr}};
    if (!m.name.empty()) jm["name"] = m.name;
    if (m.normalTexture >= 0) jm["normalTexture"] = {{"index", m.normalTexture}, {"scale", m.normalScale}};
    if (!m.alphaMode.empty()) jm["alphaMode"] = m.alphaMode;
    if (m.alphaCutoff) jm["alphaCutoff"] = *m.alphaCutoff;
    if (m.doubleSided) jm["doubleSided"] = true;
    materials.push_back(jm);
  }
  for (size_t i = 0; i < doc.images.size(); ++i) {
    const GltfImageData& im = doc.images[i];
    images.push_back({{"bufferView", addView(im.bytes.data(), im.bytes.size(), 0)}, {"mimeType", im.mimeType}});
    samplers.push_back({{"wrapS", im.wrapS}, {"wrapT", im.wrapT}});
    textures.push_back({{"source", i}, {"sampler", i}});
  }
  if (!materials.empty()) j["materials"] = materials;
  if (!images.empty()) {
    j["images"] = images;
    j["samplers"] = samplers;
    j["textures"] = textures;
  }
  json scenes = json::array();
  for (const auto& s : doc.scenes) scenes.push_back({{"nodes", s}});
  if (!meshes.empty()) j["meshes"] = meshes;
  if (!accessors.empty()) j["accessors"] = accessors;
  if (!views.empty()) j["bufferViews"] = views;
  if (!nodes.empty()) j["nodes"] = nodes;
  if (!scenes.empty()) j["scenes"] = scenes;
  if (doc.defaultScene >= 0 && !doc.scenes.empty()) j["scene"] = doc.defaultScene;
  return j;
}

}  // namespace

std::string glbBytes(const GltfDocument& doc) {
  std::string bin;
  json j = buildJson(doc, &bin);
  if (!bin.empty()) j["buffers"] = json::array({{{"byteLength", bin.size()}}});
  return glbContainer(j.dump(), bin);
}

std::string gltfText(const GltfDocument& doc) {
  std::string bin;
  json j = buildJson(doc, &bin);
  if (!bin.empty())
    j["buffers"] = json::array({{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64Encode(bin)}}});
  return j.dump(1) + "\n";
}

bool writeGltfFile(const GltfDocument& doc, const std::string& path, std::string* error) {
  const bool glb = path.size() >= 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  return writeFilesAtomically({{path, glb ? glbBytes(doc) : gltfText(doc)}}, error);
}

}  // namespace prt
