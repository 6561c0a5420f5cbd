// gltf_loader.cpp - see gltf_loader.h. tinygltf types do not leave this file.
#include "prt/gltf/gltf_loader.h"
#include "prt/scene/input_error.h"

#include <tiny_gltf.h>

#include "prt/gltf/asset_uri.h"
#include "prt/gltf/document.h"
#include "prt/gltf/draco.h"
#include "prt/gltf/glb.h"
#include "prt/gltf/meshopt.h"
#include "prt/gltf/prepass.h"
#include "prt/scene/image.h"
#include "prt/scene/input_file.h"
#include "prt/scene/normal_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

namespace prt {

namespace {

std::string obj(const char* kind, size_t index) { return std::string(kind) + "[" + std::to_string(index) + "]"; }

// tinygltf's file callbacks: it may read only the buffer files the pre-pass accepted (asset_uri.h), by
// their real paths. Its own callbacks would expand "$HOME" and "~" in a URI (wordexp) and read any file;
// images are not needed to bake, so tinygltf reads none (a missing image is only its warning).
struct AllowedFiles {
  const std::set<std::string>* files;
  bool allowed(const std::string& path) const {
    std::error_code ec;
    const std::string real = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec).string();
    return !ec && files->count(real) != 0;
  }
};
bool allowedFileExists(const std::string& path, void* user) { return static_cast<AllowedFiles*>(user)->allowed(path); }
std::string sameFilePath(const std::string& path, void*) { return path; }
bool readAllowedFile(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  if (!static_cast<AllowedFiles*>(user)->allowed(path)) {
    if (err) *err += "not read: " + path + "\n";
    return false;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    if (err) *err += "cannot open " + path + "\n";
    return false;
  }
  out->assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return !f.bad();
}
bool writeNoFile(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

// Images are not needed to bake and decoding them is slow: accept every image without decoding it.
bool skipImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) { return true; }

int typeComponents(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR:
      return 1;
    case TINYGLTF_TYPE_VEC2:
      return 2;
    case TINYGLTF_TYPE_VEC3:
      return 3;
    case TINYGLTF_TYPE_VEC4:
      return 4;
    default:
      return 0;
  }
}

// One component at p, converted to float as the spec says (normalized integers map to [0,1] or [-1,1]).
float decodeComponent(const unsigned char* p, int componentType, bool normalized) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = static_cast<int8_t>(*p);
      return normalized ? std::max(float(v) / 127.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? float(*p) / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(float(v) / 32767.0f, -1.0f) : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? float(v) / 65535.0f : float(v);
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return normalized ? float(double(v) / 4294967295.0) : float(v);
    }
    default:
      return 0.0f;
  }
}

uint32_t decodeIndex(const unsigned char* p, int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

class Converter {
 public:
  // doc: the file's buffers (moved out of tinygltf's model), what the pre-pass found, the decode budget.
  Converter(const tinygltf::Model& model, const LoadedDocument& doc, const LoadOptions& options, Scene* scene)
      : m_(model), doc_(doc), pre_(doc.prepass), opt_(options), scene_(*scene) {}

  void run();

 private:
  const tinygltf::Model& m_;
  const LoadedDocument& doc_;
  const gltfdecode::PrepassResult& pre_;
  const LoadOptions& opt_;
  Scene& scene_;
  std::map<std::pair<int, int>, int> primitiveCache_;  // (mesh, primitive) -> index in scene_.primitives, -1 skipped
  bool warnedSkin_ = false, warnedMorph_ = false;
  uint64_t sceneVertices_ = 0;
  size_t degenerateTriangles_ = 0, repairedNormals_ = 0, generatedNormalPrims_ = 0;
  size_t singularInstances_ = 0, singularVertices_ = 0;  // placements whose linear part is singular (frameTransforms)
  std::set<int> skippedModes_;

  void warn(const std::string& w) { scene_.warnings.push_back(w); }

  // Everything decoded is charged to the file's budget before it is allocated (DecodeBudget, document.h).
  void decoded(uint64_t bytes, const std::string& who, const char* what) const { doc_.budget.charge(bytes, who, what); }

  // Bytes of buffer view `viewIndex` from `offset` on, checked to hold `need` bytes. A view compressed with
  // EXT_meshopt_compression is decoded on first use (only the views the bake reads are decoded).
  const unsigned char* viewBytes(int viewIndex, uint64_t offset, uint64_t need, const std::string& who) const {
    if (viewIndex < 0 || size_t(viewIndex) >= m_.bufferViews.size())
      throwInputError(who, "bufferView " + std::to_string(viewIndex) + " does not exist");
    const tinygltf::BufferView& view = m_.bufferViews[viewIndex];
    const std::string vw = obj("bufferViews", viewIndex);
    const unsigned char* base;
    uint64_t vl;
    if (view.extensions.count("EXT_meshopt_compression")) {
      const std::vector<unsigned char>& d = doc_.meshoptView(viewIndex);
      base = d.data();
      vl = d.size();
    } else {
      if (view.buffer < 0 || size_t(view.buffer) >= doc_.buffers.size())
        throwInputError(vw, "buffer " + std::to_string(view.buffer) + " does not exist");
      if (pre_.fallbackBuffers.count(view.buffer))
        throwInputError(vw, "refers to buffers[" + std::to_string(view.buffer) +
                                "], an EXT_meshopt_compression fallback buffer without data, but is not compressed itself");
      const std::vector<unsigned char>& buf = doc_.buffers[size_t(view.buffer)];
      const uint64_t vo = view.byteOffset;
      vl = view.byteLength;
      if (vo > buf.size() || vl > buf.size() - vo)
        throwInputError(vw, "range [" + std::to_string(vo) + ", " + std::to_string(vo + vl) + ") is outside buffers[" +
                                std::to_string(view.buffer) + "] (" + std::to_string(buf.size()) + " bytes)");
      base = buf.data() + vo;
    }
    if (offset > vl || need > vl - offset)
      throwInputError(who, "needs bytes [" + std::to_string(offset) + ", " + std::to_string(offset + need) + ") of " + vw + ", which has " +
                               std::to_string(vl));
    return base + offset;
  }

  // An integer member of an extension object, or `def` if absent; an error if present but not an integer.
  static int64_t extInt(const tinygltf::Value& o, const char* key, int64_t def, const std::string& who, bool required) {
    if (!o.Has(key)) {
      if (required) throwInputError(who, std::string("extension property \"") + key + "\" is missing");
      return def;
    }
    const tinygltf::Value& v = o.Get(key);
    if (v.IsInt() && v.Get<int>() >= 0) return v.Get<int>();
    if (v.IsNumber() && !v.IsInt()) {
      const double d = v.GetNumberAsDouble();
      if (d >= 0 && d < 9.0e15 && d == std::floor(d)) return int64_t(d);
    }
    throwInputError(who, std::string("extension property \"") + key + "\" is not a non-negative integer");
  }
  static std::string extString(const tinygltf::Value& o, const char* key, const std::string& def, const std::string& who) {
    if (!o.Has(key)) return def;
    const tinygltf::Value& v = o.Get(key);
    if (!v.IsString()) throwInputError(who, std::string("extension property \"") + key + "\" is not a string");
    return v.Get<std::string>();
  }

  // Accessor a's sparse substitution (who names it): apply(target, value) for each of its sparse.count entries
  // in order, with the target element's index (checked: < count, strictly increasing, as the spec requires) and
  // the bytes of its new value (elem bytes). Nothing for an accessor that is not sparse.
  template <class Apply>
  void forEachSparse(const tinygltf::Accessor& a, uint64_t count, uint64_t elem, const std::string& who, Apply&& apply) const {
    if (!a.sparse.isSparse) return;
    const uint64_t sc = uint64_t(std::max(0, a.sparse.count));
    if (a.sparse.count < 1 || sc > count) throwInputError(who, "sparse count " + std::to_string(a.sparse.count) + " is not in [1, count]");
    const int ict = a.sparse.indices.componentType;
    if (ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        ict != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      throwInputError(who, "sparse indices componentType " + std::to_string(ict) + " is not allowed");
    const int icb = componentBytes(ict);
    const unsigned char* ip =
        viewBytes(a.sparse.indices.bufferView, uint64_t(std::max(0, a.sparse.indices.byteOffset)), sc * icb, who + ".sparse.indices");
    const unsigned char* vp =
        viewBytes(a.sparse.values.bufferView, uint64_t(std::max(0, a.sparse.values.byteOffset)), sc * elem, who + ".sparse.values");
    for (uint64_t i = 0; i < sc; ++i) {
      const uint32_t target = decodeIndex(ip + i * icb, ict);
      if (target >= count)
        throwInputError(who, "sparse index " + std::to_string(target) + " is out of range (count " + std::to_string(count) + ")");
      if (i > 0 && target <= decodeIndex(ip + (i - 1) * icb, ict))
        throwInputError(who,
                        "sparse indices must strictly increase (" + std::to_string(target) + " at position " + std::to_string(i) + ")");
      apply(uint64_t(target), vp + i * elem);
    }
  }

  // Reads accessor `index` as `comps` floats per element.
  std::vector<float> readFloats(int index, int comps) const {
    const std::string who = obj("accessors", index);
    if (index < 0 || size_t(index) >= m_.accessors.size()) throwInputError(who, "does not exist");
    const tinygltf::Accessor& a = m_.accessors[index];
    if (typeComponents(a.type) != comps) throwInputError(who, "type must have " + std::to_string(comps) + " components");
    const int cb = componentBytes(a.componentType);
    if (cb == 0) throwInputError(who, "componentType " + std::to_string(a.componentType) + " is not allowed here");
    if (a.count > opt_.limits.maxElements)
      throwInputError(who, "count " + std::to_string(a.count) + " exceeds the limit of " + std::to_string(opt_.limits.maxElements));
    const uint64_t count = a.count, elem = uint64_t(cb) * comps;
    decoded(count * comps * sizeof(float), who, a.bufferView < 0 ? "its elements without a bufferView (zeros)" : "decoding it");
    std::vector<float> out(count * comps, 0.0f);
    if (a.bufferView >= 0 && count > 0) {
      const tinygltf::BufferView& view =
          (size_t(a.bufferView) < m_.bufferViews.size()) ? m_.bufferViews[a.bufferView] : tinygltf::BufferView();
      const uint64_t stride = view.byteStride ? view.byteStride : elem;
      if (stride < elem)
        throwInputError(obj("bufferViews", a.bufferView), "byteStride " + std::to_string(stride) + " is smaller than an element of " + who);
      const unsigned char* p = viewBytes(a.bufferView, a.byteOffset, stride * (count - 1) + elem, who);
      for (uint64_t i = 0; i < count; ++i)
        for (int c = 0; c < comps; ++c) out[i * comps + c] = decodeComponent(p + i * stride + c * cb, a.componentType, a.normalized);
    }
    forEachSparse(a, count, elem, who, [&](uint64_t target, const unsigned char* v) {
      for (int c = 0; c < comps; ++c) out[target * comps + c] = decodeComponent(v + c * cb, a.componentType, a.normalized);
    });
    return out;
  }

  std::vector<uint32_t> readIndices(int index) const {
    const std::string who = obj("accessors", index);
    if (index < 0 || size_t(index) >= m_.accessors.size()) throwInputError(who, "does not exist");
    const tinygltf::Accessor& a = m_.accessors[index];
    if (a.type != TINYGLTF_TYPE_SCALAR) throwInputError(who, "indices must be SCALAR");
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
        a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
      throwInputError(who, "indices componentType " + std::to_string(a.componentType) + " is not unsigned byte, short or int");
    if (a.count > opt_.limits.maxElements)
      throwInputError(who, "count " + std::to_string(a.count) + " exceeds the limit of " + std::to_string(opt_.limits.maxElements));
    const int cb = componentBytes(a.componentType);
    decoded(uint64_t(a.count) * sizeof(uint32_t), who,
            a.bufferView < 0 ? "its indices without a bufferView (zeros)" : "decoding its indices");
    std::vector<uint32_t> out(a.count, 0u);
    if (a.bufferView >= 0 && a.count > 0) {
      const tinygltf::BufferView& view =
          (size_t(a.bufferView) < m_.bufferViews.size()) ? m_.bufferViews[a.bufferView] : tinygltf::BufferView();
      const uint64_t stride = view.byteStride ? view.byteStride : uint64_t(cb);
      const unsigned char* p = viewBytes(a.bufferView, a.byteOffset, stride * (a.count - 1) + cb, who);
      for (size_t i = 0; i < a.count; ++i) out[i] = decodeIndex(p + i * stride, a.componentType);
    }
    forEachSparse(a, a.count, uint64_t(cb), who,
                  [&](uint64_t target, const unsigned char* v) { out[target] = decodeIndex(v, a.componentType); });
    return out;
  }

  int primitive(int meshIndex, int primIndex);
  gltfdecode::DracoMesh dracoMesh(const tinygltf::Value& extension, const std::string& who, int baseMode, int positionAccessor,
                                  int indicesAccessor);
  std::vector<uint32_t> dropDegenerate(const std::vector<Vec3f>& positions, const std::vector<uint32_t>& tris);
  void setNormals(const std::vector<float>& n, Primitive* prim);

  // Materials and surfaces (texture.h, LoadOptions::surfaces).
  std::vector<uint8_t> texturesRead_;                  // per material: its textures were resolved
  std::vector<uint8_t> normalMapsRead_;                // per material: its normalTexture was resolved
  std::map<std::pair<int, bool>, int> decodedImages_;  // (glTF image, sRGB) -> index in Scene::images
  bool warnedDracoSurfaces_ = false;
  void readMaterials();
  bool wantsSurfaces(int material) const;
  void readSurfaces(const tinygltf::Primitive& gp, bool draco, Primitive* prim, const std::string& who);
  void readTexcoords(const tinygltf::Primitive& gp, Primitive* prim);
  void materialTextures(int material);
  void readNormalMap(const tinygltf::Primitive& gp, bool draco, Primitive* prim, const std::string& who);
  void readTangents(int accessor, Primitive* prim);
  bool warnedDracoNormalMaps_ = false;
  TextureRef textureRef(const tinygltf::TextureInfo& info, bool srgb, const std::string& who);
  int decodedImage(int image, bool srgb, const std::string& who);
  std::string imageBytes(int image, const std::string& who) const;
  std::vector<Mat4> gpuInstances(const tinygltf::Node& node, int nodeIndex, const Mat4& world, uint64_t maxInstances) const;
  Mat4 localMatrix(const tinygltf::Node& node, size_t index) const;
};

// Triangulates a primitive's vertex order in its mode (glTF 2.0 spec, 3.7.2.1 "Topology types").
std::vector<uint32_t> triangulate(const std::vector<uint32_t>& order, int mode, const std::string& who) {
  std::vector<uint32_t> tris;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    if (order.size() % 3 != 0)
      throwInputError(who, std::to_string(order.size()) + " vertices/indices is not a multiple of 3 for TRIANGLES");
    return order;
  }
  for (size_t i = 0; i + 2 < order.size(); ++i) {
    if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      tris.push_back(order[i]);
      tris.push_back(order[i + 1 + i % 2]);
      tris.push_back(order[i + 2 - i % 2]);
    } else {
      tris.push_back(order[i + 1]);
      tris.push_back(order[i + 2]);
      tris.push_back(order[0]);
    }
  }
  return tris;
}

// The triangles that occlude: degenerate ones (repeated indices or zero area) are dropped and counted.
std::vector<uint32_t> Converter::dropDegenerate(const std::vector<Vec3f>& positions, const std::vector<uint32_t>& tris) {
  std::vector<uint32_t> out;
  out.reserve(tris.size());
  for (size_t t = 0; t + 2 < tris.size(); t += 3) {
    const uint32_t a = tris[t], b = tris[t + 1], c = tris[t + 2];
    const Vec3f &pa = positions[a], &pb = positions[b], &pc = positions[c];
    const Vec3d n = glm::cross(Vec3d(pb) - Vec3d(pa), Vec3d(pc) - Vec3d(pa));
    if (a == b || b == c || a == c || n == Vec3d(0.0)) {
      ++degenerateTriangles_;
      continue;
    }
    out.insert(out.end(), {a, b, c});
  }
  return out;
}

// The primitive's normals from n (3 per vertex), normalized; zero-length or non-finite ones are replaced by
// area-weighted vertex normals and counted.
void Converter::setNormals(const std::vector<float>& n, Primitive* prim) {
  const size_t nv = prim->positions.size();
  prim->normals.resize(nv);
  std::vector<size_t> bad;
  for (size_t i = 0; i < nv; ++i) {
    const double len = std::sqrt(double(n[3 * i]) * n[3 * i] + double(n[3 * i + 1]) * n[3 * i + 1] + double(n[3 * i + 2]) * n[3 * i + 2]);
    if (!(len > 1e-12) || !std::isfinite(len)) {
      bad.push_back(i);
      prim->normals[i] = {0.f, 0.f, 0.f};
    } else {
      prim->normals[i] = {float(n[3 * i] / len), float(n[3 * i + 1] / len), float(n[3 * i + 2] / len)};
    }
  }
  if (!bad.empty()) {
    Primitive tmp = *prim;
    computeVertexNormals(tmp);
    for (size_t i : bad) prim->normals[i] = tmp.normals[i];
    repairedNormals_ += bad.size();
  }
}

// KHR_draco_mesh_compression: the extension's bufferView holds a Draco mesh whose attributes are named by
// unique id in "attributes"; the primitive's accessors only give count, type and min/max. Attributes not
// in the extension (none that we read, normally) stay uncompressed. Decoded faces are triangles.
gltfdecode::DracoMesh Converter::dracoMesh(const tinygltf::Value& e, const std::string& who, int baseMode, int positionAccessor,
                                           int indicesAccessor) {
  const std::string dw = who + ".extensions.KHR_draco_mesh_compression";
  if (baseMode != TINYGLTF_MODE_TRIANGLES && baseMode != TINYGLTF_MODE_TRIANGLE_STRIP)
    throwInputError(
        dw, "the primitive's mode " + std::to_string(baseMode) + " is not TRIANGLES (4) or TRIANGLE_STRIP (5), as the extension requires");
  if (!e.IsObject()) throwInputError(dw, "is not an object");
  const int64_t bv = extInt(e, "bufferView", 0, dw, true);
  if (!e.Has("attributes") || !e.Get("attributes").IsObject()) throwInputError(dw, "has no \"attributes\" object");
  const tinygltf::Value& attrs = e.Get("attributes");
  const int64_t posId = extInt(attrs, "POSITION", 0, dw + ".attributes", true);
  const int64_t nrmId = attrs.Has("NORMAL") ? extInt(attrs, "NORMAL", 0, dw + ".attributes", true) : -1;
  if (bv >= int64_t(m_.bufferViews.size())) throwInputError(dw, "bufferView " + std::to_string(bv) + " does not exist");
  const uint64_t len = m_.bufferViews[size_t(bv)].byteLength;
  const unsigned char* bytes = viewBytes(int(bv), 0, len, dw);
  gltfdecode::DracoMesh dm;
  std::string err;
  if (posId > INT32_MAX || nrmId > INT32_MAX) throwInputError(dw, "attribute id out of range");
  const tinygltf::Accessor* pa =
      (positionAccessor >= 0 && size_t(positionAccessor) < m_.accessors.size()) ? &m_.accessors[positionAccessor] : nullptr;
  if (!pa) throwInputError(obj("accessors", positionAccessor), "does not exist");
  if (pa->type != TINYGLTF_TYPE_VEC3) throwInputError(obj("accessors", positionAccessor), "type must have 3 components");
  if (pa->count > opt_.limits.maxElements)
    throwInputError(obj("accessors", positionAccessor),
                    "count " + std::to_string(pa->count) + " exceeds the limit of " + std::to_string(opt_.limits.maxElements));
  // The stream's own counts are checked against the accessors and the memory budget before it is decoded.
  gltfdecode::DracoLimits limits;
  limits.maxElements = opt_.limits.maxElements;
  limits.points = pa->count;
  if (indicesAccessor >= 0 && size_t(indicesAccessor) < m_.accessors.size()) limits.indices = m_.accessors[indicesAccessor].count;
  limits.maxBytes = doc_.budget.left();
  if (!gltfdecode::decodeDraco(bytes, size_t(len), int(posId), int(nrmId), limits, &dm, &err)) throwInputError(dw, err);
  decoded(uint64_t(dm.points) * (dm.normals.empty() ? 12 : 24) + uint64_t(dm.indices.size()) * 4, dw, "decoding its Draco mesh");
  if (pa->count != dm.points)
    throwInputError(obj("accessors", positionAccessor),
                    "count " + std::to_string(pa->count) + " differs from the " + std::to_string(dm.points) + " points of the Draco mesh");
  if (indicesAccessor >= 0 && size_t(indicesAccessor) < m_.accessors.size() && m_.accessors[indicesAccessor].count != dm.indices.size())
    throwInputError(obj("accessors", indicesAccessor), "count " + std::to_string(m_.accessors[indicesAccessor].count) +
                                                           " differs from the " + std::to_string(dm.indices.size()) +
                                                           " indices of the Draco mesh");
  return dm;
}

int Converter::primitive(int meshIndex, int primIndex) {
  const auto key = std::make_pair(meshIndex, primIndex);
  const auto it = primitiveCache_.find(key);
  if (it != primitiveCache_.end()) return it->second;
  int& slot = primitiveCache_[key];
  slot = -1;

  const tinygltf::Primitive& gp = m_.meshes[meshIndex].primitives[primIndex];
  const std::string who = obj("meshes", meshIndex) + ".primitives[" + std::to_string(primIndex) + "]";
  const int baseMode = gp.mode < 0 ? TINYGLTF_MODE_TRIANGLES : gp.mode;
  if (baseMode != TINYGLTF_MODE_TRIANGLES && baseMode != TINYGLTF_MODE_TRIANGLE_STRIP && baseMode != TINYGLTF_MODE_TRIANGLE_FAN) {
    if (baseMode < 0 || baseMode > 6) throwInputError(who, "mode " + std::to_string(baseMode) + " is not a glTF primitive mode");
    skippedModes_.insert(baseMode);
    return -1;
  }
  const auto pos = gp.attributes.find("POSITION");
  if (pos == gp.attributes.end()) throwInputError(who, "has no POSITION attribute");
  Primitive prim;
  prim.mesh = meshIndex;
  prim.primitive = primIndex;
  // The indices accessor: the primitive's, or the one the pre-pass detached (no bufferView), or none.
  int indicesAccessor = gp.indices;
  if (gp.material >= int(m_.materials.size())) throwInputError(who, "material " + std::to_string(gp.material) + " does not exist");
  prim.material = gp.material < 0 ? -1 : gp.material;
  if (gp.material >= 0 && size_t(gp.material) < m_.materials.size()) {  // base colour for preview renders
    const std::vector<double>& f = m_.materials[size_t(gp.material)].pbrMetallicRoughness.baseColorFactor;
    for (size_t c = 0; c < 4 && f.size() == 4; ++c)
      if (std::isfinite(f[c])) prim.baseColor[c] = float(std::min(std::max(f[c], 0.0), 1.0));
  }
  {
    const auto d = pre_.detachedIndices.find(key);
    if (d != pre_.detachedIndices.end()) indicesAccessor = d->second;
  }

  std::vector<float> p;  // POSITION, 3 per vertex
  std::vector<float> n;  // NORMAL, 3 per vertex, or empty
  bool haveNormals = false;
  std::vector<uint32_t> order;  // vertex index list in draw order
  bool haveOrder = false;
  int mode = baseMode;
  const auto draco = gp.extensions.find("KHR_draco_mesh_compression");
  if (draco != gp.extensions.end()) {
    gltfdecode::DracoMesh dm = dracoMesh(draco->second, who, baseMode, pos->second, indicesAccessor);
    p = std::move(dm.positions);
    order = std::move(dm.indices);
    haveOrder = true;
    // "The mode of primitive must be either TRIANGLES or TRIANGLE_STRIP and the mesh data will be decoded
    // accordingly": the decoded index list is read in the primitive's mode (as three.js does, and as the
    // baked glTF, which keeps the mode, is drawn).
    if (!dm.normals.empty()) {
      n = std::move(dm.normals);
      haveNormals = true;
    }
  } else {
    p = readFloats(pos->second, 3);
  }
  prim.positions.resize(p.size() / 3);
  for (size_t i = 0; i < prim.positions.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      if (!std::isfinite(p[3 * i + c]))
        throwInputError(obj("accessors", pos->second), "POSITION of vertex " + std::to_string(i) + " is not finite");
      prim.positions[i][c] = p[3 * i + c];
    }
  }
  p = std::vector<float>();
  const size_t nv = prim.positions.size();
  if (!gp.targets.empty() && !warnedMorph_) {
    warn("morph targets are baked at their base POSITION/NORMAL (weights 0)");
    warnedMorph_ = true;
  }

  if (!haveOrder) {
    if (indicesAccessor >= 0) {
      order = readIndices(indicesAccessor);
    } else {
      order.resize(nv);
      for (size_t i = 0; i < nv; ++i) order[i] = uint32_t(i);
    }
  }
  for (size_t i = 0; i < order.size(); ++i)
    if (order[i] >= nv)
      throwInputError(obj("accessors", indicesAccessor), "index " + std::to_string(order[i]) + " at position " + std::to_string(i) +
                                                             " is out of range (" + std::to_string(nv) + " vertices)");

  prim.triangles = dropDegenerate(prim.positions, triangulate(order, mode, who));
  if (wantsSurfaces(prim.material))
    readSurfaces(gp, draco != gp.extensions.end(), &prim, who);
  else if (opt_.texcoords && draco == gp.extensions.end())
    readTexcoords(gp, &prim);

  const auto nrm = gp.attributes.find("NORMAL");
  if (!haveNormals && nrm != gp.attributes.end()) {
    n = readFloats(nrm->second, 3);
    haveNormals = true;
  }
  if (haveNormals) {
    if (n.size() / 3 != nv)
      throwInputError(obj("accessors", nrm == gp.attributes.end() ? -1 : nrm->second),
                      "NORMAL count " + std::to_string(n.size() / 3) + " differs from POSITION count " + std::to_string(nv));
    setNormals(n, &prim);
  } else {
    computeVertexNormals(prim);
    ++generatedNormalPrims_;
  }
  if (opt_.normalMaps && prim.material >= 0 && m_.materials[size_t(prim.material)].normalTexture.index >= 0)
    readNormalMap(gp, draco != gp.extensions.end(), &prim, who);

  slot = int(scene_.primitives.size());
  scene_.primitives.push_back(std::move(prim));
  return slot;
}

// Materials: the factors of every material (clamped to their ranges, as renderers do); textures are
// resolved when a primitive that needs them is read (materialTextures).
void Converter::readMaterials() {
  scene_.materials.clear();
  for (size_t i = 0; i < m_.materials.size(); ++i) {
    const tinygltf::Material& gm = m_.materials[i];
    const std::string who = obj("materials", i);
    Material mat;
    mat.name = gm.name.empty() ? who : gm.name + " (" + who + ")";
    const std::vector<double>& f = gm.pbrMetallicRoughness.baseColorFactor;
    if (f.size() != 4) throwInputError(who, "baseColorFactor must have 4 numbers");
    for (size_t c = 0; c < 4; ++c) {
      if (!std::isfinite(f[c])) throwInputError(who, "baseColorFactor is not finite");
      mat.baseColorFactor[c] = float(std::min(std::max(f[c], 0.0), 1.0));
    }
    const double metallic = gm.pbrMetallicRoughness.metallicFactor;
    if (!std::isfinite(metallic)) throwInputError(who, "metallicFactor is not finite");
    mat.metallicFactor = float(std::min(std::max(metallic, 0.0), 1.0));
    mat.baseColorTextureIndex = gm.pbrMetallicRoughness.baseColorTexture.index;
    mat.metallicRoughnessTextureIndex = gm.pbrMetallicRoughness.metallicRoughnessTexture.index;
    mat.normalTextureIndex = gm.normalTexture.index;
    if (!std::isfinite(gm.normalTexture.scale)) throwInputError(who, "normalTexture.scale is not finite");
    mat.normalScale = float(gm.normalTexture.scale);
    if (gm.alphaMode == "MASK")
      mat.alphaMode = AlphaMode::Mask;
    else if (gm.alphaMode == "BLEND")
      mat.alphaMode = AlphaMode::Blend;
    else if (gm.alphaMode != "OPAQUE")
      throwInputError(who, "alphaMode \"" + gm.alphaMode + "\" is not OPAQUE, MASK or BLEND");
    if (!std::isfinite(gm.alphaCutoff) || gm.alphaCutoff < 0) throwInputError(who, "alphaCutoff must be a finite number >= 0");
    mat.alphaCutoff = float(gm.alphaCutoff);
    mat.doubleSided = gm.doubleSided;
    scene_.materials.push_back(std::move(mat));
  }
  texturesRead_.assign(scene_.materials.size(), 0);
  normalMapsRead_.assign(scene_.materials.size(), 0);
}

bool Converter::wantsSurfaces(int material) const {
  if (opt_.surfaces == Surfaces::All) return true;
  return opt_.surfaces == Surfaces::Cutouts && material >= 0 && scene_.materials[size_t(material)].alphaMode == AlphaMode::Mask;
}

// TEXCOORD_0, TEXCOORD_1 and COLOR_0 of a primitive that needs them, and its material's textures.
void Converter::readSurfaces(const tinygltf::Primitive& gp, bool draco, Primitive* prim, const std::string& who) {
  const size_t nv = prim->positions.size();
  if (prim->material >= 0) materialTextures(prim->material);
  if (draco) {
    // The attributes the Draco stream holds have accessors without data; reading those would give zeros.
    const tinygltf::Value& e = gp.extensions.at("KHR_draco_mesh_compression");
    const bool compressed =
        e.IsObject() && e.Has("attributes") && e.Get("attributes").IsObject() &&
        (e.Get("attributes").Has("TEXCOORD_0") || e.Get("attributes").Has("TEXCOORD_1") || e.Get("attributes").Has("COLOR_0"));
    if (compressed) {
      if (!warnedDracoSurfaces_)
        warn(who + ": Draco-compressed TEXCOORD/COLOR_0 are not decoded; its albedo and cut-out use the material's factors only");
      warnedDracoSurfaces_ = true;
      return;
    }
  }
  auto check = [&](const char* name, int accessor, size_t count) {
    if (count != nv)
      throwInputError(obj("accessors", accessor),
                      std::string(name) + " count " + std::to_string(count) + " differs from POSITION count " + std::to_string(nv));
  };
  readTexcoords(gp, prim);
  const auto col = gp.attributes.find("COLOR_0");
  if (col != gp.attributes.end()) {
    if (col->second < 0 || size_t(col->second) >= m_.accessors.size()) throwInputError(obj("accessors", col->second), "does not exist");
    const int comps = m_.accessors[size_t(col->second)].type == TINYGLTF_TYPE_VEC3 ? 3 : 4;
    const std::vector<float> c = readFloats(col->second, comps);
    check("COLOR_0", col->second, c.size() / size_t(comps));
    prim->colors.resize(nv);
    for (size_t i = 0; i < nv; ++i) {
      Vec4f v{1, 1, 1, 1};
      for (int k = 0; k < comps; ++k) {
        const float x = c[i * size_t(comps) + size_t(k)];
        if (!std::isfinite(x)) throwInputError(obj("accessors", col->second), "COLOR_0 of vertex " + std::to_string(i) + " is not finite");
        v[k] = std::min(std::max(x, 0.0f), 1.0f);
      }
      prim->colors[i] = v;
    }
  }
}

// TEXCOORD_0 and TEXCOORD_1 of a primitive, when present.
void Converter::readTexcoords(const tinygltf::Primitive& gp, Primitive* prim) {
  const size_t nv = prim->positions.size();
  for (int set = 0; set < 2; ++set) {
    const std::string name = "TEXCOORD_" + std::to_string(set);
    const auto it = gp.attributes.find(name);
    if (it == gp.attributes.end()) continue;
    const std::vector<float> uv = readFloats(it->second, 2);
    if (uv.size() / 2 != nv)
      throwInputError(obj("accessors", it->second),
                      name + " count " + std::to_string(uv.size() / 2) + " differs from POSITION count " + std::to_string(nv));
    prim->texcoords[set].resize(nv);
    for (size_t i = 0; i < nv; ++i) {
      if (!std::isfinite(uv[2 * i]) || !std::isfinite(uv[2 * i + 1]))
        throwInputError(obj("accessors", it->second), name + " of vertex " + std::to_string(i) + " is not finite");
      prim->texcoords[set][i] = {uv[2 * i], uv[2 * i + 1]};
    }
  }
}

// The textures of a material that the surfaces option asks for, decoded once per material.
void Converter::materialTextures(int material) {
  if (texturesRead_[size_t(material)]) return;
  texturesRead_[size_t(material)] = 1;
  const tinygltf::Material& gm = m_.materials[size_t(material)];
  Material& mat = scene_.materials[size_t(material)];
  const std::string who = obj("materials", size_t(material)) + ".pbrMetallicRoughness";
  if (gm.pbrMetallicRoughness.baseColorTexture.index >= 0)
    mat.baseColorTexture = textureRef(gm.pbrMetallicRoughness.baseColorTexture, true, who + ".baseColorTexture");
  if (opt_.surfaces == Surfaces::All && gm.pbrMetallicRoughness.metallicRoughnessTexture.index >= 0)
    mat.metallicRoughnessTexture = textureRef(gm.pbrMetallicRoughness.metallicRoughnessTexture, false, who + ".metallicRoughnessTexture");
}

// The normal map of a primitive whose material has one (LoadOptions::normalMaps): the material's normalTexture
// (decoded once, linear), the UV set it uses and the tangents, TANGENT's or generated (normal_map.h).
void Converter::readNormalMap(const tinygltf::Primitive& gp, bool draco, Primitive* prim, const std::string& who) {
  const size_t m = size_t(prim->material);
  Material& mat = scene_.materials[m];
  if (!normalMapsRead_[m]) {
    normalMapsRead_[m] = 1;
    const tinygltf::NormalTextureInfo& nt = m_.materials[m].normalTexture;
    tinygltf::TextureInfo info;
    info.index = nt.index;
    info.texCoord = nt.texCoord;
    info.extensions = nt.extensions;
    mat.normalTexture = textureRef(info, false, obj("materials", m) + ".normalTexture");
  }
  if (!mat.normalTexture.used()) return;
  const int set = mat.normalTexture.texCoord;
  if (draco) {
    if (!warnedDracoNormalMaps_) warn(who + ": Draco-compressed; its normal map is not read (the lightmaps use its interpolated normals)");
    warnedDracoNormalMaps_ = true;
    return;
  }
  if (prim->texcoords[set].empty()) readTexcoords(gp, prim);
  if (prim->texcoords[set].empty()) {
    warn(who + ": its material's normalTexture uses TEXCOORD_" + std::to_string(set) +
         ", which it does not have; the lightmaps use its interpolated normals");
    return;
  }
  const auto tan = gp.attributes.find("TANGENT");
  if (tan != gp.attributes.end())
    readTangents(tan->second, prim);
  else
    generateTangents(*prim, set);
}

// TANGENT (VEC4: xyz, w the handedness) per vertex, into the corners of prim's triangles.
void Converter::readTangents(int accessor, Primitive* prim) {
  const std::vector<float> t = readFloats(accessor, 4);
  const size_t nv = prim->positions.size();
  if (t.size() / 4 != nv)
    throwInputError(obj("accessors", accessor),
                    "TANGENT count " + std::to_string(t.size() / 4) + " differs from POSITION count " + std::to_string(nv));
  for (size_t i = 0; i < t.size(); ++i)
    if (!std::isfinite(t[i])) throwInputError(obj("accessors", accessor), "TANGENT of vertex " + std::to_string(i / 4) + " is not finite");
  prim->tangents.resize(prim->triangles.size());
  for (size_t c = 0; c < prim->triangles.size(); ++c) {
    const float* v = &t[4 * size_t(prim->triangles[c])];
    prim->tangents[c] = Vec4f(v[0], v[1], v[2], v[3] < 0 ? -1.0f : 1.0f);
  }
}

TextureRef Converter::textureRef(const tinygltf::TextureInfo& info, bool srgb, const std::string& who) {
  TextureRef ref;
  if (info.index < 0 || size_t(info.index) >= m_.textures.size())
    throwInputError(who, "texture " + std::to_string(info.index) + " does not exist");
  const tinygltf::Texture& tex = m_.textures[size_t(info.index)];
  const std::string tw = obj("textures", size_t(info.index));
  if (tex.source < 0) {
    warn(tw + " has no PNG or JPEG source image (only an extension's); " + who + " is ignored");
    return ref;
  }
  if (size_t(tex.source) >= m_.images.size()) throwInputError(tw, "source " + std::to_string(tex.source) + " does not exist");
  if (tex.sampler >= 0) {
    if (size_t(tex.sampler) >= m_.samplers.size()) throwInputError(tw, "sampler " + std::to_string(tex.sampler) + " does not exist");
    auto wrap = [&](int w) {
      if (w == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return Wrap::ClampToEdge;
      if (w == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return Wrap::MirroredRepeat;
      if (w != TINYGLTF_TEXTURE_WRAP_REPEAT)
        throwInputError(obj("samplers", size_t(tex.sampler)), "wrap mode " + std::to_string(w) + " is not a glTF wrap mode");
      return Wrap::Repeat;
    };
    ref.wrapS = wrap(m_.samplers[size_t(tex.sampler)].wrapS);
    ref.wrapT = wrap(m_.samplers[size_t(tex.sampler)].wrapT);
  }
  ref.texCoord = info.texCoord;
  const auto tt = info.extensions.find("KHR_texture_transform");
  if (tt != info.extensions.end() && tt->second.IsObject()) {
    const tinygltf::Value& t = tt->second;
    const std::string xw = who + ".extensions.KHR_texture_transform";
    auto pair = [&](const char* key, double def, double out[2]) {
      out[0] = out[1] = def;
      if (!t.Has(key)) return;
      const tinygltf::Value& a = t.Get(key);
      if (!a.IsArray() || a.ArrayLen() != 2 || !a.Get(0).IsNumber() || !a.Get(1).IsNumber())
        throwInputError(xw, std::string(key) + " must be an array of 2 numbers");
      out[0] = a.Get(0).GetNumberAsDouble();
      out[1] = a.Get(1).GetNumberAsDouble();
    };
    double offset[2], scale[2];
    pair("offset", 0.0, offset);
    pair("scale", 1.0, scale);
    double rotation = 0.0;
    if (t.Has("rotation")) {
      if (!t.Get("rotation").IsNumber()) throwInputError(xw, "rotation must be a number");
      rotation = t.Get("rotation").GetNumberAsDouble();
    }
    if (t.Has("texCoord")) ref.texCoord = int(extInt(t, "texCoord", 0, xw, false));
    for (double x : {offset[0], offset[1], scale[0], scale[1], rotation})
      if (!std::isfinite(x)) throwInputError(xw, "is not finite");
    const double c = std::cos(rotation), sn = std::sin(rotation);
    ref.transform = {float(scale[0] * c),  float(-scale[1] * sn), float(offset[0]),
                     float(scale[0] * sn), float(scale[1] * c),   float(offset[1])};
  }
  if (ref.texCoord < 0 || ref.texCoord > 1) {
    warn(who + " uses TEXCOORD_" + std::to_string(ref.texCoord) + "; only TEXCOORD_0 and TEXCOORD_1 are read, so it is ignored");
    return ref;
  }
  ref.image = decodedImage(tex.source, srgb, who);
  return ref;
}

// glTF image `image` decoded to linear RGBA (texture.h), once per (image, sRGB).
int Converter::decodedImage(int image, bool srgb, const std::string& who) {
  const auto key = std::make_pair(image, srgb);
  const auto it = decodedImages_.find(key);
  if (it != decodedImages_.end()) return it->second;
  const std::string iw = obj("images", size_t(image));
  const std::string bytes = imageBytes(image, who);
  Image img;
  std::string err;
  const auto file = pre_.imageFiles.find(image);
  const std::string name = file != pre_.imageFiles.end() ? iw + " (" + file->second + ")" : iw;
  if (!decodeImage(name, bytes, &img, &err)) throwInputError("", err + " (used by " + who + ")");
  TextureImage t;
  t.name = name;
  t.width = img.width;
  t.height = img.height;
  t.linear = srgb;
  t.rgba.resize(size_t(img.width) * size_t(img.height) * 4);
  const int ch = img.channels;
  for (size_t p = 0; p < size_t(img.width) * size_t(img.height); ++p) {
    const float* src = &img.pixels[p * size_t(ch)];
    float* dst = &t.rgba[p * 4];
    // 1 channel: grey; 2: grey and alpha; 3: RGB; 4: RGBA.
    const float r = src[0], g = ch >= 3 ? src[1] : src[0], b = ch >= 3 ? src[2] : src[0];
    const float a = ch == 2 ? src[1] : (ch == 4 ? src[3] : 1.0f);
    const float rgb[3] = {r, g, b};
    for (int c = 0; c < 3; ++c) {
      const double v = std::min(std::max(double(rgb[c]), 0.0), 1.0);
      dst[c] = float(srgb ? srgbToLinear(v) : v);
    }
    dst[3] = std::min(std::max(a, 0.0f), 1.0f);
  }
  const int index = int(scene_.images.size());
  scene_.images.push_back(std::move(t));
  decodedImages_[key] = index;
  return index;
}

// The encoded bytes of glTF image `image`: its bufferView, else its data: URI or its file (accepted by the
// pre-pass under the asset root), read as the baked glTF writer reads them (LoadedDocument::uriImageBytes).
std::string Converter::imageBytes(int image, const std::string& who) const {
  const tinygltf::Image& gi = m_.images[size_t(image)];
  const std::string iw = obj("images", size_t(image));
  if (gi.bufferView >= 0) {
    const uint64_t len = size_t(gi.bufferView) < m_.bufferViews.size() ? m_.bufferViews[size_t(gi.bufferView)].byteLength : 0;
    const unsigned char* p = viewBytes(gi.bufferView, 0, len, iw);
    return std::string(reinterpret_cast<const char*>(p), size_t(len));
  }
  return doc_.uriImageBytes(image, who);
}

// EXT_mesh_gpu_instancing: the node's mesh is drawn once per instance, at world * T_i * R_i * S_i, with
// TRANSLATION / ROTATION / SCALE accessors of equal count (each optional). Every GPU instance is baked as its
// own instance (its own occluder and its own coefficients). Without the extension: the node's world matrix.
std::vector<Mat4> Converter::gpuInstances(const tinygltf::Node& node, int nodeIndex, const Mat4& world, uint64_t maxInstances) const {
  const auto e = node.extensions.find("EXT_mesh_gpu_instancing");
  if (e == node.extensions.end()) return {world};
  const std::string who = obj("nodes", nodeIndex) + ".extensions.EXT_mesh_gpu_instancing";
  if (!e->second.IsObject() || !e->second.Has("attributes") || !e->second.Get("attributes").IsObject())
    throwInputError(who, "needs an \"attributes\" object with TRANSLATION, ROTATION or SCALE");
  const tinygltf::Value& attrs = e->second.Get("attributes");
  std::vector<float> t, r, s;
  int64_t count = -1;
  auto read = [&](const char* name, int comps, std::vector<float>* out) {
    if (!attrs.Has(name)) return;
    const int64_t a = extInt(attrs, name, 0, who + ".attributes", true);
    if (a >= int64_t(m_.accessors.size()))
      throwInputError(who + ".attributes", std::string(name) + " " + std::to_string(a) + " does not exist (" +
                                               std::to_string(m_.accessors.size()) + " accessors)");
    *out = readFloats(int(a), comps);
    const int64_t c = int64_t(out->size() / comps);
    if (count >= 0 && c != count)
      throwInputError(who, "attribute " + std::string(name) + " has " + std::to_string(c) + " elements, not " + std::to_string(count));
    count = c;
  };
  read("TRANSLATION", 3, &t);
  read("ROTATION", 4, &r);
  read("SCALE", 3, &s);
  if (count < 0) throwInputError(who, "has no TRANSLATION, ROTATION or SCALE attribute");
  if (uint64_t(count) > maxInstances)
    throwInputError(who, std::to_string(count) + " instances exceed the limit of " + std::to_string(opt_.limits.maxSceneVertices) +
                             " vertices to bake");
  decoded(uint64_t(count) * sizeof(Mat4), who, "its instances' matrices");
  std::vector<Mat4> out;
  out.reserve(size_t(count));
  for (int64_t i = 0; i < count; ++i) {
    Mat4 mt, mr, ms;
    for (float v : {t.empty() ? 0.f : t[3 * i], t.empty() ? 0.f : t[3 * i + 1], t.empty() ? 0.f : t[3 * i + 2], s.empty() ? 1.f : s[3 * i],
                    s.empty() ? 1.f : s[3 * i + 1], s.empty() ? 1.f : s[3 * i + 2]})
      if (!std::isfinite(v)) throwInputError(who, "instance " + std::to_string(i) + " has a non-finite translation or scale");
    if (!t.empty()) mt = Mat4::translation(t[3 * i], t[3 * i + 1], t[3 * i + 2]);
    if (!r.empty()) {
      const double q[4] = {r[4 * i], r[4 * i + 1], r[4 * i + 2], r[4 * i + 3]};
      const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!(len > 1e-6) || !std::isfinite(len))
        throwInputError(who, "instance " + std::to_string(i) + " has an invalid rotation quaternion");
      mr = Mat4::rotation(q[0] / len, q[1] / len, q[2] / len, q[3] / len);
    }
    if (!s.empty()) ms = Mat4::scale(s[3 * i], s[3 * i + 1], s[3 * i + 2]);
    out.push_back(world * (mt * mr * ms));
    for (double v : out.back().m)
      if (!std::isfinite(v)) throwInputError(who, "instance " + std::to_string(i) + " has a non-finite world matrix");
  }
  return out;
}

Mat4 Converter::localMatrix(const tinygltf::Node& node, size_t index) const {
  const std::string who = obj("nodes", index);
  Mat4 m;
  if (!node.matrix.empty()) {
    if (node.matrix.size() != 16) throwInputError(who, "matrix must have 16 numbers");
    for (int i = 0; i < 16; ++i) {
      if (!std::isfinite(node.matrix[i])) throwInputError(who, "matrix is not finite");
      m.m[i] = node.matrix[i];
    }
    return m;
  }
  auto finite = [&](const std::vector<double>& v, size_t n, const char* what) {
    if (v.empty()) return false;
    if (v.size() != n) throwInputError(who, std::string(what) + " must have " + std::to_string(n) + " numbers");
    for (double x : v)
      if (!std::isfinite(x)) throwInputError(who, std::string(what) + " is not finite");
    return true;
  };
  Mat4 t, r, s;
  if (finite(node.translation, 3, "translation")) t = Mat4::translation(node.translation[0], node.translation[1], node.translation[2]);
  if (finite(node.rotation, 4, "rotation")) {
    // A unit quaternion (glTF 2.0, 5.25); a nearly unit one is normalised, a zero one has no rotation.
    const std::vector<double>& q = node.rotation;
    if (!(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] > 1e-12)) throwInputError(who, "rotation is a zero quaternion");
    r = Mat4::rotation(q[0], q[1], q[2], q[3]);
  }
  if (finite(node.scale, 3, "scale")) s = Mat4::scale(node.scale[0], node.scale[1], node.scale[2]);
  return t * r * s;
}

void Converter::run() {
  // Required extensions: the ones that change geometry must be implemented (KHR_mesh_quantization,
  // KHR_draco_mesh_compression, EXT_meshopt_compression, EXT_mesh_gpu_instancing are); the ones that only
  // concern shading, textures or metadata do not affect a visibility bake and are accepted.
  const auto neutral = gltfdecode::knownExtension;
  for (const std::string& e : m_.extensionsRequired)
    if (!neutral(e)) throwInputError("extensionsRequired", "required extension " + e + " is not supported");
  for (const std::string& e : m_.extensionsUsed)
    if (!neutral(e) && std::find(m_.extensionsRequired.begin(), m_.extensionsRequired.end(), e) == m_.extensionsRequired.end())
      warn("optional extension " + e + " is not supported and is ignored");

  readMaterials();

  // Each node has at most one parent, and every child index exists.
  const size_t nn = m_.nodes.size();
  std::vector<int> parent(nn, -1);
  for (size_t i = 0; i < nn; ++i)
    for (int c : m_.nodes[i].children) {
      if (c < 0 || size_t(c) >= nn) throwInputError(obj("nodes", i), "child " + std::to_string(c) + " does not exist");
      if (size_t(c) == i) throwInputError(obj("nodes", i), "is its own child (node cycle)");
      if (parent[c] >= 0)
        throwInputError(obj("nodes", c), "has two parents, nodes[" + std::to_string(parent[c]) + "] and nodes[" + std::to_string(i) + "]");
      parent[c] = int(i);
    }

  std::vector<int> roots;
  if (m_.scenes.empty()) {
    if (opt_.scene >= 0) throwInputError("scenes", "scene " + std::to_string(opt_.scene) + " does not exist (the file has no scenes)");
    for (size_t i = 0; i < nn; ++i)
      if (parent[i] < 0) roots.push_back(int(i));
    if (!roots.empty()) warn("the file has no scenes; baking every root node");
  } else {
    int si = opt_.scene >= 0 ? opt_.scene : (m_.defaultScene >= 0 ? m_.defaultScene : 0);
    if (size_t(si) >= m_.scenes.size())
      throwInputError("scenes", "scene " + std::to_string(si) + " does not exist (the file has " + std::to_string(m_.scenes.size()) + ")");
    roots = m_.scenes[si].nodes;
    for (int r : roots) {
      if (r < 0 || size_t(r) >= nn) throwInputError(obj("scenes", si), "node " + std::to_string(r) + " does not exist");
      // glTF 2.0, 3.5.2: a scene lists root nodes. A child listed there would be placed without its parents'
      // transforms.
      if (parent[size_t(r)] >= 0) {
        // Up its parents: back to r is a cycle (every node has at most one parent, so the walk ends).
        size_t up = size_t(parent[size_t(r)]), steps = 0;
        while (up != size_t(r) && parent[up] >= 0 && ++steps <= nn) up = size_t(parent[up]);
        if (up == size_t(r)) throwInputError(obj("nodes", r), "is in a node cycle (it is its own ancestor)");
        throwInputError(obj("scenes", si), "node " + std::to_string(r) + " is not a root node (it is a child of nodes[" +
                                               std::to_string(parent[size_t(r)]) + "])");
      }
    }
  }

  // Depth-first, pre-order, children in order, with an explicit stack (no recursion depth limit). Since
  // every node has at most one parent, a node seen twice means a cycle.
  std::vector<uint8_t> seen(nn, 0);
  struct Item {
    int node;
    Mat4 parentWorld;
  };
  for (int root : roots) {
    std::vector<Item> stack{{root, Mat4::identity()}};
    while (!stack.empty()) {
      Item it = stack.back();
      stack.pop_back();
      if (seen[it.node]) throwInputError(obj("nodes", it.node), "is reached twice (node cycle or a node listed in a scene and as a child)");
      seen[it.node] = 1;
      const tinygltf::Node& node = m_.nodes[it.node];
      const Mat4 world = it.parentWorld * localMatrix(node, it.node);
      for (double v : world.m)
        if (!std::isfinite(v)) throwInputError(obj("nodes", it.node), "world matrix is not finite (the transforms overflow)");
      if (node.mesh >= 0) {
        if (size_t(node.mesh) >= m_.meshes.size())
          throwInputError(obj("nodes", it.node), "mesh " + std::to_string(node.mesh) + " does not exist");
        Mat4 placement = world;
        if (node.skin >= 0) {
          // glTF 2.0, 3.7.3: the skinned mesh node's transform is ignored; joints place the vertices. In the
          // rest pose the vertices are the mesh's own bind-space positions.
          placement = Mat4::identity();
          if (!warnedSkin_) {
            warn("skinned meshes are baked in their rest pose (bind-space POSITION/NORMAL, node transform ignored)");
            warnedSkin_ = true;
          }
        }
        const tinygltf::Mesh& mesh = m_.meshes[node.mesh];
        std::vector<int> prims;
        uint64_t meshVertices = 0;
        for (size_t p = 0; p < mesh.primitives.size(); ++p) {
          // The vertex limit, before a primitive is decoded (its POSITION count, when within the element limit,
          // which readFloats reports itself; the decoded count is checked below).
          const auto pos = mesh.primitives[p].attributes.find("POSITION");
          if (!primitiveCache_.count({node.mesh, int(p)}) && pos != mesh.primitives[p].attributes.end() && pos->second >= 0 &&
              size_t(pos->second) < m_.accessors.size() && m_.accessors[size_t(pos->second)].count <= opt_.limits.maxElements &&
              sceneVertices_ + meshVertices + m_.accessors[size_t(pos->second)].count > opt_.limits.maxSceneVertices)
            throwInputError("", "the scene has more than " + std::to_string(opt_.limits.maxSceneVertices) + " vertices to bake (limit)");
          const int pi = primitive(node.mesh, int(p));
          if (pi < 0) continue;
          prims.push_back(pi);
          meshVertices += scene_.primitives[pi].positions.size();
        }
        // Bound the GPU instance count by the vertex limit before building the instances' matrices.
        const uint64_t room = opt_.limits.maxSceneVertices - std::min(sceneVertices_, opt_.limits.maxSceneVertices);
        const uint64_t maxInstances = meshVertices ? room / meshVertices + 1 : 1;
        const std::vector<Mat4> placements = prims.empty() ? std::vector<Mat4>() : gpuInstances(node, it.node, placement, maxInstances);
        for (const Mat4& place : placements) {
          if (!prims.empty() && !frameTransforms(place).invertible) {
            ++singularInstances_;
            for (const int pi : prims) singularVertices_ += scene_.primitives[pi].positions.size();
          }
          for (const int pi : prims) {
            scene_.instances.push_back({it.node, pi, place});
            sceneVertices_ += scene_.primitives[pi].positions.size();
            if (sceneVertices_ > opt_.limits.maxSceneVertices)
              throwInputError("", "the scene has more than " + std::to_string(opt_.limits.maxSceneVertices) + " vertices to bake (limit)");
          }
        }
      }
      for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back({*c, world});
    }
  }

  if (!skippedModes_.empty()) {
    static const char* const kNames[] = {"POINTS", "LINES", "LINE_LOOP", "LINE_STRIP", "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"};
    std::string names;
    for (int md : skippedModes_) names += (names.empty() ? "" : ", ") + std::string(kNames[md]);
    warn("primitives of mode " + names + " are not baked and not in the output");
  }
  if (generatedNormalPrims_)
    warn(std::to_string(generatedNormalPrims_) + " primitive(s) have no NORMAL: using area-weighted vertex normals");
  if (repairedNormals_)
    warn(std::to_string(repairedNormals_) + " zero-length or non-finite normal(s) replaced by area-weighted vertex normals");
  if (degenerateTriangles_) warn(std::to_string(degenerateTriangles_) + " degenerate triangle(s) skipped");
  if (singularInstances_)
    warn(std::to_string(singularInstances_) + " instance(s) have a singular transform (a zero scale): their " +
         std::to_string(singularVertices_) + " vertices get zero transfer");
}

// tinygltf's message on one line, and at most 300 characters (it may quote a whole data: URI).
std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n') c = ';';
  if (s.size() > 300) s = s.substr(0, 297) + "...";
  return s;
}

}  // namespace

bool loadGltf(const std::string& path, const LoadOptions& options, Scene* scene, std::string* error,
              std::shared_ptr<const LoadedDocument>* document) {
  *scene = Scene();
  std::string data;
  const uint64_t limit = std::min<uint64_t>(options.limits.maxFileBytes, 0xffffffffull);
  if (!readInputFile(path, "a glTF file", limit, &data, error)) return false;
  const size_t slash = path.find_last_of('/');
  const std::string baseDir = slash == std::string::npos ? std::string(".") : path.substr(0, slash);
  return loadGltfFromMemory(path, std::move(data), baseDir, options, scene, error, document);
}

bool loadGltfFromMemory(const std::string& path, std::string data, const std::string& baseDir, const LoadOptions& options, Scene* scene,
                        std::string* error, std::shared_ptr<const LoadedDocument>* document) {
  *scene = Scene();
  if (document) document->reset();
  if (data.size() > std::min<uint64_t>(options.limits.maxFileBytes, 0xffffffffull)) {
    *error = path + ": the file is " + std::to_string(data.size()) + " bytes, over the limit";
    return false;
  }
  const bool binary = data.size() >= 4 && std::memcmp(data.data(), "glTF", 4) == 0;
  if (binary) {
    if (data.size() < 20) {
      *error = path + ": truncated .glb (" + std::to_string(data.size()) + " bytes, shorter than its header)";
      return false;
    }
    uint32_t version, length;
    std::memcpy(&version, data.data() + 4, 4);
    std::memcpy(&length, data.data() + 8, 4);
    if (version != 2) {
      *error = path + ": .glb container version " + std::to_string(version) + " is not 2";
      return false;
    }
    if (length != data.size()) {
      *error = path + ": " + (length > data.size() ? "truncated" : "oversized") + " .glb: the header says " + std::to_string(length) +
               " bytes, the file has " + std::to_string(data.size());
      return false;
    }
  } else {
    size_t i = 0;
    while (i < data.size() && std::isspace(static_cast<unsigned char>(data[i]))) ++i;
    if (i < data.size() && static_cast<unsigned char>(data[i]) == 0xEF) i += 3;  // UTF-8 BOM
    if (i >= data.size() || data[i] != '{') {
      *error = path + ": not a glTF file (neither a .glb container nor a JSON object)";
      return false;
    }
  }

  const auto doc = std::make_shared<LoadedDocument>();
  doc->path = path;
  doc->limits = options.limits;
  const gltfdecode::PrepassResult& pre = doc->prepass;
  gltfdecode::UriBase uris{baseDir, ""};
  {
    std::string err;
    if (!assetRoot(baseDir, options.assetRoot, &uris.realRoot, &err) ||
        !gltfdecode::prepass(&data, binary, uris, options.limits.maxFileBytes, &doc->prepass, &err, document ? &doc->json : nullptr)) {
      *error = path + ": " + err;
      return false;
    }
  }

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(skipImage, nullptr);
  AllowedFiles allowed{&pre.bufferFiles};
  loader.SetFsCallbacks({&allowedFileExists, &sameFilePath, &readAllowedFile, &writeNoFile, &allowed});
  tinygltf::Model model;
  std::string err, warnings;
  bool ok;
  try {
    if (binary)
      ok = loader.LoadBinaryFromMemory(&model, &err, &warnings, reinterpret_cast<const unsigned char*>(data.data()),
                                       static_cast<unsigned int>(data.size()), baseDir);
    else
      ok = loader.LoadASCIIFromString(&model, &err, &warnings, data.data(), static_cast<unsigned int>(data.size()), baseDir);
  } catch (const std::bad_alloc&) {
    *error = path + ": out of memory while parsing the glTF";
    return false;
  }
  if (!ok) {
    *error = path + ": " + (err.empty() ? std::string("the glTF could not be parsed") : trimmed(err));
    return false;
  }
  data.clear();
  data.shrink_to_fit();
  // The buffers' bytes are the document's from here on (tinygltf's model keeps their structure only).
  uint64_t bufferBytes = 0;
  for (tinygltf::Buffer& b : model.buffers) {
    bufferBytes += b.data.size();
    doc->buffers.push_back(std::move(b.data));
  }
  doc->budget.setBufferBytes(bufferBytes);
  doc->keepImages = document != nullptr;  // the image files it reads, for the baked glTF

  try {
    Converter(model, *doc, options, scene).run();
    doc->keepImages = false;
    scene->files.push_back(path);
    scene->files.insert(scene->files.end(), pre.files.begin(), pre.files.end());
  } catch (const InputError& e) {
    *error = path + ": " + e.message;
    *scene = Scene();
    return false;
  } catch (const std::bad_alloc&) {
    *error = path + ": out of memory while loading";
    *scene = Scene();
    return false;
  }
  if (document) *document = doc;
  return true;
}

}  // namespace prt
