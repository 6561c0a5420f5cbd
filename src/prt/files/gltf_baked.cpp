// gltf_baked.cpp - see gltf_baked.h.
#include "prt/files/gltf_baked.h"
#include "prt/files/settings_json.h"
#include "prt/bake/lightmap.h"
#include "prt/scene/input_error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cassert>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <set>

#include "prt/bake/engine_transfer.h"
#include "prt/gltf/document.h"
#include "prt/gltf/draco.h"
#include "prt/gltf/glb.h"
#include "prt/gltf/prepass.h"
#include "prt/math/sh.h"

namespace prt {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& m) { throwInputError(m); }
std::string obj(const char* kind, size_t index) { return std::string(kind) + "[" + std::to_string(index) + "]"; }

bool endsWithNoCase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

std::string imageMime(const std::string& bytes) {
  auto starts = [&](const char* magic, size_t n, size_t at = 0) {
    return bytes.size() >= at + n && std::memcmp(bytes.data() + at, magic, n) == 0;
  };
  if (starts("\x89PNG", 4)) return "image/png";
  if (starts("\xFF\xD8\xFF", 3)) return "image/jpeg";
  if (starts("RIFF", 4) && starts("WEBP", 4, 8)) return "image/webp";
  if (starts("\xABKTX 20\xBB", 8)) return "image/ktx2";
  return {};
}

// One component at p as a double (the raw value: normalized integers are not scaled, as in min/max).
double component(const unsigned char* p, int componentType) {
  switch (componentType) {
    case 5120:
      return double(*reinterpret_cast<const int8_t*>(p));
    case 5121:
      return double(*p);
    case 5122: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 5123: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case 5125: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

// Points accessor `acc` at `view` holding its tightly packed decoded elements `data`; min/max, when the
// accessor has them, are recomputed from the data (decoding may move values by a quantization step).
void setAccessorData(json& acc, const std::vector<unsigned char>& data, size_t view) {
  acc["bufferView"] = view;
  acc.erase("byteOffset");
  if (!acc.contains("min") && !acc.contains("max")) return;
  const int ct = acc.at("componentType").get<int>();
  const size_t comps = size_t(typeComponents(acc.at("type").get<std::string>())), cb = componentBytes(ct);
  const size_t count = acc.at("count").get<size_t>();
  if (count == 0 || comps == 0) return;
  std::vector<double> lo(comps), hi(comps);
  for (size_t i = 0; i < count; ++i)
    for (size_t c = 0; c < comps; ++c) {
      const double x = component(data.data() + (i * comps + c) * cb, ct);
      if (i == 0 || x < lo[c]) lo[c] = x;
      if (i == 0 || x > hi[c]) hi[c] = x;
    }
  acc["min"] = lo;
  acc["max"] = hi;
}

// Accessor `index` as `comps` doubles per element (normalized integers scaled as the spec says), read from
// the gathered buffer `bin` whose views are already rewritten to it, sparse substitution applied (the loader
// has checked the sparse indices: in range, strictly increasing).
std::vector<double> readAccessor(const json& doc, const std::string& bin, size_t index, int comps, const std::string& who) {
  if (!doc.contains("accessors") || index >= doc["accessors"].size()) fail(who + ": " + obj("accessors", index) + " does not exist");
  const json& acc = doc["accessors"][index];
  const std::string w = who + " (" + obj("accessors", index) + ")";
  if (typeComponents(acc.at("type").get<std::string>()) != comps) fail(w + ": wrong type");
  const int ct = acc.at("componentType").get<int>();
  const size_t cb = componentBytes(ct), count = acc.at("count").get<size_t>();
  if (cb == 0) fail(w + ": unknown componentType");
  std::vector<double> out(count * size_t(comps), 0.0);
  const size_t elem = cb * size_t(comps);
  const bool normalized = acc.value("normalized", false);
  static const double kMax[] = {127.0, 255.0, 32767.0, 65535.0};
  auto element = [&](const unsigned char* p, size_t i) {
    for (int c = 0; c < comps; ++c) {
      double x = component(p + size_t(c) * cb, ct);
      if (normalized && ct >= 5120 && ct <= 5123) x = std::max(x / kMax[ct - 5120], -1.0);
      out[i * size_t(comps) + size_t(c)] = x;
    }
  };
  // The bytes [byteOffset, byteOffset + bytes) of bufferView `v` (with stride: its elements' span).
  auto viewBytes = [&](const json& ref, size_t bytes, size_t stride, size_t n) {
    const json& view = doc["bufferViews"].at(ref.at("bufferView").get<size_t>());
    const size_t begin = view.value("byteOffset", size_t(0)) + ref.value("byteOffset", size_t(0));
    const size_t end = view.value("byteOffset", size_t(0)) + view.at("byteLength").get<size_t>();
    if (stride < bytes || end > bin.size() || begin > end || (n > 0 && (n - 1) * stride + bytes > end - begin))
      fail(w + ": outside its bufferView");
    return reinterpret_cast<const unsigned char*>(bin.data()) + begin;
  };
  if (acc.contains("bufferView") && count > 0) {
    const json& view = doc["bufferViews"].at(acc["bufferView"].get<size_t>());
    const size_t stride = view.value("byteStride", size_t(0)) ? view["byteStride"].get<size_t>() : elem;
    const unsigned char* p = viewBytes(acc, elem, stride, count);
    for (size_t i = 0; i < count; ++i) element(p + i * stride, i);
  }
  if (acc.contains("sparse")) {
    const json& sp = acc["sparse"];
    const size_t n = sp.at("count").get<size_t>();
    const int ict = sp.at("indices").at("componentType").get<int>();
    const size_t icb = componentBytes(ict);
    const unsigned char* ip = viewBytes(sp["indices"], icb, icb, n);
    const unsigned char* vp = viewBytes(sp.at("values"), elem, elem, n);
    for (size_t i = 0; i < n; ++i) {
      const size_t target = size_t(component(ip + i * icb, ict));
      if (target >= count) fail(w + ": sparse index " + std::to_string(target) + " is out of range");
      element(vp + i * elem, target);
    }
  }
  return out;
}

// Which parts of a baked input's previous transfer a re-bake may reuse (writeBakedGltf): the _PRT_SH accessors
// that nothing else uses (referenced once in the whole file, by a _PRT_SH attribute; their bufferView by that
// accessor alone), and the views whose bytes another view also covers (a hand-made file may share bytes
// between views), which are never overwritten in place. References are counted where the glTF 2.0 core and
// the extensions prtbake knows put them; with any other extension (it may reference accessors or views by
// index, as EXT_structural_metadata's property tables do) nothing is reusable. doc's views are already
// rebased to the one output buffer.
struct ReusableTransfer {
  std::set<size_t> accessors, overlappingViews;
};
ReusableTransfer findReusableTransfer(const json& doc) {
  ReusableTransfer out;
  const json none = json::array(), noAttributes = json::object();
  const json& accessors = doc.contains("accessors") ? doc["accessors"] : none;
  const json& views = doc.contains("bufferViews") ? doc["bufferViews"] : none;
  std::map<size_t, int> uses, prtUses, viewUses;
  // Any integral number counts (over-counting only keeps an accessor from being reused).
  auto use = [&](const json& index, std::map<size_t, int>& count) {
    if (!index.is_number()) return;
    const double x = index.get<double>();
    if (x >= 0.0 && x == std::floor(x) && x < 1e18) ++count[size_t(x)];
  };
  for (const json& mesh : doc.contains("meshes") ? doc["meshes"] : none)
    for (const json& prim : mesh.contains("primitives") ? mesh["primitives"] : none) {
      for (const auto& kv : (prim.contains("attributes") ? prim["attributes"] : noAttributes).items()) {
        use(kv.value(), uses);
        if (kv.key().rfind("_PRT_SH", 0) == 0) use(kv.value(), prtUses);
      }
      if (prim.contains("indices")) use(prim["indices"], uses);
      for (const json& t : prim.contains("targets") ? prim["targets"] : none)
        for (const auto& kv : t.items()) use(kv.value(), uses);
    }
  for (const json& skin : doc.contains("skins") ? doc["skins"] : none)
    if (skin.contains("inverseBindMatrices")) use(skin["inverseBindMatrices"], uses);
  for (const json& anim : doc.contains("animations") ? doc["animations"] : none)
    for (const json& sampler : anim.contains("samplers") ? anim["samplers"] : none)
      for (const char* key : {"input", "output"})
        if (sampler.contains(key)) use(sampler[key], uses);
  for (const json& node : doc.contains("nodes") ? doc["nodes"] : none)
    if (node.contains("extensions") && node["extensions"].is_object() && node["extensions"].contains("EXT_mesh_gpu_instancing")) {
      const json& gpu = node["extensions"]["EXT_mesh_gpu_instancing"];
      for (const auto& kv : (gpu.is_object() && gpu.contains("attributes") ? gpu["attributes"] : noAttributes).items())
        use(kv.value(), uses);
    }
  for (const json& acc : accessors) {
    if (acc.contains("bufferView")) use(acc["bufferView"], viewUses);
    if (acc.contains("sparse"))
      for (const char* key : {"indices", "values"})
        if (acc["sparse"].contains(key) && acc["sparse"][key].contains("bufferView")) use(acc["sparse"][key]["bufferView"], viewUses);
  }
  for (const json& im : doc.contains("images") ? doc["images"] : none)
    if (im.contains("bufferView")) use(im["bufferView"], viewUses);
  // Views whose bytes overlap another view's (a hand-made file may share bytes between views): never
  // overwritten in place.
  struct Range {
    uint64_t begin, end;
    size_t view;
  };
  std::vector<Range> ranges;
  for (size_t v = 0; v < views.size(); ++v) {
    const uint64_t begin = views[v].value("byteOffset", uint64_t(0)), length = views[v].value("byteLength", uint64_t(0));
    if (length > 0) ranges.push_back({begin, length > UINT64_MAX - begin ? UINT64_MAX : begin + length, v});
  }
  std::sort(ranges.begin(), ranges.end(), [](const Range& x, const Range& y) { return x.begin < y.begin; });
  uint64_t maxEnd = 0;  // of the ranges before i
  for (size_t i = 0; i < ranges.size(); ++i) {
    if ((i > 0 && ranges[i].begin < maxEnd) || (i + 1 < ranges.size() && ranges[i].end > ranges[i + 1].begin))
      out.overlappingViews.insert(ranges[i].view);
    maxEnd = std::max(maxEnd, ranges[i].end);
  }
  // An extension this writer does not know may reference accessors or bufferViews by index (say
  // EXT_structural_metadata's property tables): with one anywhere in the file, nothing is reused.
  bool unknownExtension = false;
  std::function<void(const json&)> findExtensions = [&](const json& j) {
    if (j.is_object()) {
      for (const auto& kv : j.items()) {
        if (kv.key() == "extras") continue;  // the application's own data, not glTF
        if (kv.key() == "extensions" && kv.value().is_object())
          for (const auto& e : kv.value().items()) unknownExtension = unknownExtension || !gltfdecode::knownExtension(e.key());
        findExtensions(kv.value());
      }
    } else if (j.is_array()) {
      for (const json& e : j) findExtensions(e);
    }
  };
  findExtensions(doc);
  for (const char* list : {"extensionsUsed", "extensionsRequired"})
    if (doc.contains(list) && doc[list].is_array())
      for (const json& e : doc[list])
        unknownExtension = unknownExtension || !e.is_string() || !gltfdecode::knownExtension(e.get<std::string>());
  for (const auto& kv : prtUses) {
    const size_t a = kv.first;
    if (unknownExtension || kv.second != 1 || uses[a] != 1 || a >= accessors.size()) continue;
    const json& acc = accessors[a];
    if (!acc.contains("bufferView") || !acc["bufferView"].is_number_unsigned() || acc.contains("sparse") ||
        acc.value("byteOffset", size_t(0)) != 0)
      continue;
    const size_t v = acc["bufferView"].get<size_t>();
    if (v < views.size() && viewUses[v] == 1) out.accessors.insert(a);
  }
  return out;
}

void align(std::string& bin, size_t a) {
  while (bin.size() % a) bin.push_back('\0');
}

}  // namespace

const char* const kStoredPrefix = "_PRT_SH_STORED";
const char* const kLightmapExtension = "PRTBAKE_lightmap";
const char* const kIrradianceLightmapExtension = "PRTBAKE_irradiance_lightmap";

bool isBakedGltfPath(const std::string& path) { return endsWithNoCase(path, ".glb") || endsWithNoCase(path, ".gltf"); }

std::vector<std::pair<std::string, int>> prtAttributes(int coefficients, int channels, const std::string& prefix) {
  std::vector<std::pair<std::string, int>> out;
  static const char* const kChannel[] = {"_R", "_G", "_B"};
  for (int c = 0; c < channels; ++c)
    for (int k = 0; 4 * k < coefficients; ++k)
      out.emplace_back(prefix + (channels == 3 ? kChannel[c] : "") + std::to_string(k), std::min(4, coefficients - 4 * k));
  return out;
}

namespace {

json* extensionOf(json& o, const char* name) {
  if (!o.is_object() || !o.contains("extensions") || !o["extensions"].is_object() || !o["extensions"].contains(name)) return nullptr;
  return &o["extensions"][name];
}

void eraseExtension(json& o, const char* name) {
  o["extensions"].erase(name);
  if (o["extensions"].empty()) o.erase("extensions");
}

// writeBakedGltf in phases, each a method, over a copy `doc_` of the input's JSON as the loader read it
// (in.document) and the one output buffer `bin_`.
class BakedGltfWriter {
 public:
  BakedGltfWriter(const BakedGltfInput& in, const std::string& outputPath)
      : in_(in), input_(in.document), path_(in.inputPath), res_(in.result), outputPath_(outputPath) {}

  std::string write() {
    checkBake();
    // The attributes hold what an engine dots with its lighting (engine_transfer.h); the stored coefficients
    // go beside them only when asked for.
    for (double x : engineCoefficients(in_.scene, res_.instances, res_.bands, res_.channels, in_.settings.projection, in_.settings.frame,
                                       res_.coefficients))
      engine_.push_back(float(x));
    doc_ = input_.json;
    gatherBuffers();
    rebaseViews();
    decodeDraco();
    renormalizeDecodedNormals();
    embedImages();
    expandGpuInstances();
    giveTargetsTheirMeshes();
    dropPreviousLightmaps();
    writeTransfer();
    recordConventions();
    return container();
  }

 private:
  const BakedGltfInput& in_;
  const LoadedDocument& input_;  // the input as the loader read it
  const std::string& path_;
  const BakeResult& res_;
  const std::string outputPath_;
  std::vector<float> engine_;  // the attributes' values: engineCoefficients of the bake
  json doc_;
  std::string bin_;                                   // the one output buffer
  std::vector<size_t> base_;                          // each input buffer's offset in bin_
  std::set<size_t> fallback_;                         // EXT_meshopt_compression fallback buffers (no data)
  std::set<size_t> decodedViews_;                     // the views decoded from EXT_meshopt_compression
  std::set<size_t> withinBuffer_;                     // views whose range lies in their own buffer (or decoded data)
  std::vector<int> bakedNodes_;                       // input nodes with baked instances, in order of first appearance
  std::map<int, std::vector<size_t>> entriesOfNode_;  // node -> its instances in the bake
  std::vector<int> target_;                           // output node of each baked instance
  std::vector<int> gpuInstance_;                      // its GPU instance, or -1
  std::vector<int> targets_;                          // distinct output nodes, in order
  std::map<int, int> nodeUsers_;                      // mesh -> nodes drawing it in the input
  std::map<int, int> meshOfTarget_;

  json& views() { return doc_["bufferViews"]; }
  json& accessors() { return doc_["accessors"]; }
  json& meshes() { return doc_["meshes"]; }
  json& nodes() { return doc_["nodes"]; }

  void checkBake() {
    if (!isBakedGltfPath(outputPath_)) fail(outputPath_ + ": the baked glTF's name must end in .glb or .gltf");
    if (res_.shard.first != 0 || res_.shard.count != res_.vertices ||
        res_.coefficients.size() != res_.vertices * size_t(res_.coefficientCount) * size_t(res_.channels))
      fail(outputPath_ + ": a baked glTF needs a whole (unsharded) bake");
    if (!input_.json.is_object()) fail(path_ + ": the baked glTF needs the input as the loader read it (loadGltf's document)");
  }

  // The loader's decoders (document.h) throw InputError naming the object: here the file's name goes first.
  template <class Fn>
  auto loaded(Fn&& fn) const -> decltype(fn()) {
    try {
      return fn();
    } catch (const InputError& e) {
      fail(path_ + ": " + e.message);
    }
  }

  // Removes `name` from extensionsUsed and extensionsRequired (and an emptied list).
  void dropExtension(const char* name) {
    for (const char* list : {"extensionsUsed", "extensionsRequired"}) {
      if (!doc_.contains(list) || !doc_[list].is_array()) continue;
      json kept = json::array();
      for (const json& e : doc_[list])
        if (e != name) kept.push_back(e);
      if (kept.empty())
        doc_.erase(list);
      else
        doc_[list] = kept;
    }
  }

  // One output buffer: every input buffer (the bytes the loader read), at a 16-byte aligned base, then the
  // images, then the transfer. An EXT_meshopt_compression fallback buffer has no data and contributes nothing.
  void gatherBuffers() {
    if (!doc_.contains("buffers")) return;
    for (size_t b = 0; b < doc_["buffers"].size(); ++b) {
      const uint64_t byteLength = doc_["buffers"][b].at("byteLength").get<uint64_t>();
      if (input_.prepass.fallbackBuffers.count(int(b))) {
        fallback_.insert(b);
        base_.push_back(bin_.size());
        continue;
      }
      if (b >= input_.buffers.size()) fail(path_ + ": " + obj("buffers", b) + " has no data");
      const std::vector<unsigned char>& content = input_.buffers[b];
      if (content.size() < byteLength)
        fail(path_ + ": " + obj("buffers", b) + " has " + std::to_string(content.size()) + " bytes, fewer than its byteLength " +
             std::to_string(byteLength));
      align(bin_, 16);
      base_.push_back(bin_.size());
      bin_.append(reinterpret_cast<const char*>(content.data()), size_t(byteLength));
    }
  }

  // Every bufferView points into the one buffer. EXT_meshopt_compression views are decoded and written as
  // ordinary views of their decoded bytes (the compressed source bytes stay, unreferenced).
  void rebaseViews() {
    if (!views().is_array()) views() = json::array();
    if (!accessors().is_array()) accessors() = json::array();
    if (!meshes().is_array()) meshes() = json::array();
    bool meshopt = false;
    for (size_t v = 0; v < views().size(); ++v) {
      json& view = views()[v];
      const size_t b = view.at("buffer").get<size_t>();
      if (b >= base_.size()) fail(path_ + ": " + obj("bufferViews", v) + " names a buffer that does not exist");
      if (extensionOf(view, "EXT_meshopt_compression")) {
        // Decoded by the loader (once, with its limits and budget), or now if the bake did not read it.
        const std::vector<unsigned char>& decoded =
            loaded([&]() -> const std::vector<unsigned char>& { return input_.meshoptView(int(v)); });
        align(bin_, 4);
        view["byteOffset"] = bin_.size();
        view["byteLength"] = decoded.size();
        bin_.append(reinterpret_cast<const char*>(decoded.data()), decoded.size());
        eraseExtension(view, "EXT_meshopt_compression");
        decodedViews_.insert(v);
        withinBuffer_.insert(v);
        meshopt = true;
      } else {
        if (fallback_.count(b))
          fail(path_ + ": " + obj("bufferViews", v) + " points into an EXT_meshopt_compression fallback buffer without data");
        const uint64_t offset = view.value("byteOffset", uint64_t(0)), length = view.value("byteLength", uint64_t(0));
        const uint64_t bufferLength = doc_["buffers"][b].at("byteLength").get<uint64_t>();
        if (offset <= bufferLength && length <= bufferLength - offset) withinBuffer_.insert(v);
        view["byteOffset"] = base_[b] + offset;
      }
      view["buffer"] = 0;
    }
    if (meshopt || !fallback_.empty()) dropExtension("EXT_meshopt_compression");
  }

  size_t addView(const char* p, size_t n, int target) {
    align(bin_, 4);
    json v = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", n}};
    if (target) v["target"] = target;
    bin_.append(p, n);
    views().push_back(v);
    return views().size() - 1;
  }

  // A vertex attribute (stride padded to 4 bytes, as the spec wants) or index view of decoded elements.
  size_t addElementView(const std::vector<unsigned char>& elements, size_t elem, bool attribute) {
    const size_t stride = attribute ? (elem + 3) / 4 * 4 : elem;
    const size_t n = elem ? elements.size() / elem : 0;
    std::string padded(n * stride, '\0');
    for (size_t i = 0; i < n; ++i) std::memcpy(&padded[i * stride], elements.data() + i * elem, elem);
    const size_t view = addView(padded.data(), padded.size(), attribute ? 34962 : 34963);
    if (stride != elem) views()[view]["byteStride"] = stride;
    return view;
  }

  // KHR_draco_mesh_compression: every attribute the extension names, and the indices, are decoded and
  // written as plain accessors (their count, type and componentType as the file declares them; min/max
  // recomputed from the decoded values); attributes outside the extension are already plain.
  void decodeDraco() {
    bool draco = false;
    std::set<size_t> written;  // accessors given decoded data (two primitives may share them)
    for (size_t m = 0; m < meshes().size(); ++m) {
      if (!meshes()[m].contains("primitives")) continue;
      for (size_t p = 0; p < meshes()[m]["primitives"].size(); ++p) {
        json& prim = meshes()[m]["primitives"][p];
        json* ext = extensionOf(prim, "KHR_draco_mesh_compression");
        if (!ext) continue;
        decodeDracoPrimitive(prim, *ext, path_ + ": " + obj("meshes", m) + ".primitives[" + std::to_string(p) + "]", &written);
        eraseExtension(prim, "KHR_draco_mesh_compression");
        draco = true;
      }
    }
    if (draco) dropExtension("KHR_draco_mesh_compression");
  }

  void decodeDracoPrimitive(json& prim, const json& ext, const std::string& who, std::set<size_t>* written) {
    json& accs = accessors();
    const size_t dv = ext.at("bufferView").get<size_t>();
    if (dv >= views().size()) fail(who + ": the Draco bufferView does not exist");
    const uint64_t vo = views()[dv].value("byteOffset", uint64_t(0)), vl = views()[dv].at("byteLength").get<uint64_t>();
    if (vo > bin_.size() || vl > bin_.size() - vo) fail(who + ": the Draco bufferView is outside its buffer");
    std::vector<gltfdecode::DracoAttributeRequest> requests;
    std::vector<size_t> targets;
    for (const auto& kv : ext.at("attributes").items()) {
      if (!prim.at("attributes").contains(kv.key()))
        fail(who + ": the Draco attribute " + kv.key() + " is not an attribute of the primitive");
      const size_t a = prim["attributes"][kv.key()].get<size_t>();
      if (a >= accs.size()) fail(who + ": " + obj("accessors", a) + " does not exist");
      const json& acc = accs[a];
      const int comps = typeComponents(acc.at("type").get<std::string>());
      if (comps == 0) fail(who + ": " + obj("accessors", a) + " has an unknown type");
      requests.push_back({kv.value().get<int>(), acc.at("componentType").get<int>(), comps, acc.value("normalized", false)});
      targets.push_back(a);
    }
    std::vector<std::vector<unsigned char>> decoded;
    std::vector<uint32_t> indices;
    size_t points = 0;
    std::string err;
    if (!gltfdecode::decodeDracoAttributes(reinterpret_cast<const unsigned char*>(bin_.data()) + vo, size_t(vl), requests,
                                           input_.limits.maxElements, &decoded, &indices, &points, &err))
      fail(who + ".extensions.KHR_draco_mesh_compression: " + err);
    for (size_t r = 0; r < targets.size(); ++r) {
      json& acc = accs[targets[r]];
      if (acc.at("count").get<size_t>() != points)
        fail(who + ": " + obj("accessors", targets[r]) + " has count " + acc["count"].dump() + ", the Draco mesh " +
             std::to_string(points) + " points");
      if (written->insert(targets[r]).second)
        setAccessorData(acc, decoded[r],
                        addElementView(decoded[r], componentBytes(requests[r].componentType) * size_t(requests[r].components), true));
    }
    int indexType = 5125;
    if (prim.contains("indices")) {
      const size_t a = prim["indices"].get<size_t>();
      if (a >= accs.size()) fail(who + ": " + obj("accessors", a) + " does not exist");
      indexType = accs[a].at("componentType").get<int>();
      if (accs[a].at("count").get<size_t>() != indices.size())
        fail(who + ": " + obj("accessors", a) + " has count " + accs[a]["count"].dump() + ", the Draco mesh " +
             std::to_string(indices.size()) + " indices");
    } else {
      accs.push_back({{"componentType", 5125}, {"count", indices.size()}, {"type", "SCALAR"}});
      prim["indices"] = accs.size() - 1;
    }
    const size_t ia = prim["indices"].get<size_t>();
    const size_t icb = componentBytes(indexType);
    if (indexType != 5121 && indexType != 5123 && indexType != 5125) fail(who + ": the indices' componentType is not unsigned");
    std::vector<unsigned char> ib(indices.size() * icb);
    for (size_t i = 0; i < indices.size(); ++i) {
      if (icb < 4 && indices[i] >> (8 * icb)) fail(who + ": a Draco index does not fit the indices' componentType");
      std::memcpy(ib.data() + i * icb, &indices[i], icb);  // little-endian
    }
    if (written->insert(ia).second) setAccessorData(accs[ia], ib, addElementView(ib, icb, false));
  }

  // Quantized normals and tangents from a meshopt encoder are often not unit length (gltfpack keeps n-bit
  // values in a wider integer type and leaves the scaling to the renderer's normalize). Stored plainly
  // that is invalid glTF, so NORMAL and TANGENT accessors of decoded views become unit float vectors
  // (TANGENT keeps its w), as the bake itself reads them.
  void renormalizeDecodedNormals() {
    json& accs = accessors();
    std::set<size_t> renormalized;
    for (size_t m = 0; m < meshes().size() && !decodedViews_.empty(); ++m) {
      if (!meshes()[m].contains("primitives")) continue;
      for (size_t p = 0; p < meshes()[m]["primitives"].size(); ++p) {
        const json& attrs = meshes()[m]["primitives"][p].value("attributes", json::object());
        for (const char* name : {"NORMAL", "TANGENT"}) {
          if (!attrs.contains(name)) continue;
          const size_t a = attrs[name].get<size_t>();
          if (a >= accs.size() || !accs[a].contains("bufferView") || !decodedViews_.count(accs[a]["bufferView"].get<size_t>()) ||
              !renormalized.insert(a).second)
            continue;
          const int comps = std::string(name) == "NORMAL" ? 3 : 4;
          const std::vector<double> x = readAccessor(
              doc_, bin_, a, comps, path_ + ": " + obj("meshes", m) + ".primitives[" + std::to_string(p) + "].attributes." + name);
          std::vector<unsigned char> out(x.size() * sizeof(float));
          for (size_t i = 0; i < x.size() / size_t(comps); ++i) {
            const double* v = &x[i * size_t(comps)];
            const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            float f[4] = {float(len > 0 ? v[0] / len : 0), float(len > 0 ? v[1] / len : 0), float(len > 0 ? v[2] / len : 0),
                          comps == 4 ? (v[3] < 0 ? -1.0f : 1.0f) : 0.0f};
            std::memcpy(out.data() + i * size_t(comps) * sizeof(float), f, size_t(comps) * sizeof(float));
          }
          json& acc = accs[a];
          acc["componentType"] = 5126;
          acc.erase("normalized");
          acc.erase("sparse");  // applied in x
          setAccessorData(acc, out, addElementView(out, size_t(comps) * sizeof(float), true));
        }
      }
    }
  }

  // External and data: images become bufferView images (their bytes as they are), read as the loader reads
  // them: files under the asset root (LoadedDocument::uriImageBytes).
  void embedImages() {
    if (!doc_.contains("images")) return;
    for (size_t i = 0; i < doc_["images"].size(); ++i) {
      json& im = doc_["images"][i];
      if (!im.contains("uri")) continue;
      std::string mime;
      const std::string content = loaded([&] { return input_.uriImageBytes(int(i), "the baked glTF", &mime); });
      if (mime.empty() || mime == "application/octet-stream") mime = imageMime(content);
      if (mime.empty()) mime = im.value("mimeType", "");
      if (mime.empty()) fail(path_ + ": " + obj("images", i) + ": unknown image type (not PNG, JPEG, WebP or KTX2)");
      im.erase("uri");
      im["bufferView"] = addView(content.data(), content.size(), 0);
      im["mimeType"] = mime;
    }
  }

  // Which output node draws each baked instance: the baked node itself, or, for a node with
  // EXT_mesh_gpu_instancing, the new child node of its GPU instance (each GPU instance has its own
  // transfer, which one instanced mesh cannot carry). The loader lists a node's instances GPU instance by
  // GPU instance, each with the node's baked primitives in order.
  void expandGpuInstances() {
    if (!nodes().is_array()) nodes() = json::array();
    for (size_t n = 0; n < nodes().size(); ++n)
      if (nodes()[n].contains("mesh")) ++nodeUsers_[nodes()[n]["mesh"].get<int>()];
    for (size_t k = 0; k < res_.instances.size(); ++k) {
      const InstanceRange& r = res_.instances[k];
      if (r.node < 0 || size_t(r.node) >= nodes().size() || r.mesh < 0 || size_t(r.mesh) >= meshes().size() ||
          nodes()[size_t(r.node)].value("mesh", -1) != r.mesh)
        fail(path_ + ": the bake's instances do not match the file (" + obj("nodes", size_t(std::max(r.node, 0))) + ")");
      if (!entriesOfNode_.count(r.node)) bakedNodes_.push_back(r.node);
      entriesOfNode_[r.node].push_back(k);
    }
    target_.assign(res_.instances.size(), -1);
    gpuInstance_.assign(res_.instances.size(), -1);
    for (const int n : bakedNodes_) {
      const std::vector<size_t>& entries = entriesOfNode_[n];
      json* gpu = extensionOf(nodes()[size_t(n)], "EXT_mesh_gpu_instancing");
      if (!gpu) {
        for (const size_t k : entries) target_[k] = n;
        targets_.push_back(n);
        continue;
      }
      expandGpuNode(n, *gpu, entries);
    }
    bool gpuLeft = false;
    for (json& node : nodes()) gpuLeft = gpuLeft || extensionOf(node, "EXT_mesh_gpu_instancing");
    if (!gpuLeft) dropExtension("EXT_mesh_gpu_instancing");
  }

  // Node n's GPU instances as child nodes (TRS from the extension's accessors, extras naming the parent and
  // the GPU instance), each drawing the node's mesh; the parent keeps its transform and children.
  void expandGpuNode(int n, const json& gpu, const std::vector<size_t>& entries) {
    // (nodes()[n] is looked up each time: the push_back below may move it)
    const std::string who = path_ + ": " + obj("nodes", size_t(n)) + ".extensions.EXT_mesh_gpu_instancing";
    if (nodes()[size_t(n)].contains("skin")) fail(who + ": a skinned GPU-instanced node cannot be written expanded");
    std::set<int> prims;
    for (const size_t k : entries) prims.insert(res_.instances[k].primitive);
    const size_t per = prims.size(), count = entries.size() / per;
    std::map<std::string, std::vector<double>> trs;
    for (const auto& kv : gpu.at("attributes").items()) {
      const int comps = kv.key() == "ROTATION" ? 4 : 3;
      if (kv.key() != "TRANSLATION" && kv.key() != "ROTATION" && kv.key() != "SCALE") continue;
      trs[kv.key()] = readAccessor(doc_, bin_, kv.value().get<size_t>(), comps, who + ".attributes." + kv.key());
      if (trs[kv.key()].size() != count * size_t(comps))
        fail(who + ": " + kv.key() + " does not have one element per baked instance (" + std::to_string(count) + ")");
    }
    if (entries.size() != count * per) fail(who + ": the bake's instances do not match the file");
    const json parentName = nodes()[size_t(n)].value("name", std::string("node ") + std::to_string(n));
    for (size_t i = 0; i < count; ++i) {
      json child = {{"name", parentName.get<std::string>() + " instance " + std::to_string(i)}};
      if (trs.count("TRANSLATION"))
        child["translation"] = {trs["TRANSLATION"][3 * i], trs["TRANSLATION"][3 * i + 1], trs["TRANSLATION"][3 * i + 2]};
      if (trs.count("ROTATION")) {
        const double* q = &trs["ROTATION"][4 * i];
        const double len = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(len > 1e-6)) fail(who + ": instance " + std::to_string(i) + " has an invalid rotation quaternion");
        child["rotation"] = {q[0] / len, q[1] / len, q[2] / len, q[3] / len};
      }
      if (trs.count("SCALE")) child["scale"] = {trs["SCALE"][3 * i], trs["SCALE"][3 * i + 1], trs["SCALE"][3 * i + 2]};
      if (nodes()[size_t(n)].contains("weights")) child["weights"] = nodes()[size_t(n)]["weights"];
      child["mesh"] = nodes()[size_t(n)]["mesh"];
      child["extras"] = {{"prtbake", {{"gpuInstanceOf", n}, {"gpuInstance", i}}}};
      nodes().push_back(child);
      const int c = int(nodes().size() - 1);
      nodes()[size_t(n)]["children"].push_back(c);
      targets_.push_back(c);
      for (size_t j = 0; j < per; ++j) {
        target_[entries[i * per + j]] = c;
        gpuInstance_[entries[i * per + j]] = int(i);
      }
    }
    // The mesh (and its morph weights) move to the children.
    json& parent = nodes()[size_t(n)];
    parent.erase("mesh");
    parent.erase("weights");
    eraseExtension(parent, "EXT_mesh_gpu_instancing");
  }

  // Each target draws its own mesh: the original for the first target when only baked nodes drew it,
  // else a copy.
  void giveTargetsTheirMeshes() {
    std::map<int, int> bakedUsers;  // mesh -> input nodes drawing it that were baked
    for (const int n : bakedNodes_) ++bakedUsers[res_.instances[entriesOfNode_[n][0]].mesh];
    std::set<int> keptOriginal;
    for (const int t : targets_) {
      const int mesh = nodes()[size_t(t)]["mesh"].get<int>();
      if (!keptOriginal.count(mesh) && nodeUsers_[mesh] == bakedUsers[mesh]) {
        keptOriginal.insert(mesh);
        meshOfTarget_[t] = mesh;
      } else {
        json copy = meshes()[size_t(mesh)];
        if (copy.contains("name")) copy["name"] = copy["name"].get<std::string>() + " (node " + std::to_string(t) + ")";
        meshes().push_back(copy);
        meshOfTarget_[t] = int(meshes().size() - 1);
      }
      nodes()[size_t(t)]["mesh"] = meshOfTarget_[t];
    }
  }

  // The transfer: one tightly packed bufferView and accessor per attribute per instance. A re-bake of a baked
  // glTF reuses the previous transfer's accessors and views for the new attributes of the same name, bytes
  // and all when the new data has the same size, so that re-baking does not grow the file (a re-bake with
  // the same settings writes the file it read), where nothing else could change by it (findReusableTransfer;
  // counted after the mesh copies, which share their original's accessors).
  // A baked glTF baked again: its previous PRTBAKE_lightmap objects go (this bake writes its own, if any).
  void dropPreviousLightmaps() {
    for (const char* name : {kLightmapExtension, kIrradianceLightmapExtension}) {
      dropExtension(name);
      if (doc_.contains("extensions") && doc_["extensions"].is_object()) {
        doc_["extensions"].erase(name);
        if (doc_["extensions"].empty()) doc_.erase("extensions");
      }
      if (!doc_.contains("meshes") || !doc_["meshes"].is_array()) continue;
      for (json& mesh : doc_["meshes"])
        if (mesh.is_object() && mesh.contains("primitives") && mesh["primitives"].is_array())
          for (json& prim : mesh["primitives"])
            if (prim.is_object() && prim.contains("extensions") && prim["extensions"].is_object()) {
              prim["extensions"].erase(name);
              if (prim["extensions"].empty()) prim.erase("extensions");
            }
    }
  }

  // Adds name to extensionsUsed (once).
  void useExtension(const char* name) {
    json& used = doc_["extensionsUsed"];
    if (used.is_null()) used = json::array();
    if (!used.is_array()) fail(path_ + ": extensionsUsed is not an array");
    if (std::find(used.begin(), used.end(), name) == used.end()) used.push_back(name);
  }

  // A primitive's extensions object, made if missing.
  json& extensionsOf(json& prim) {
    json& ext = prim["extensions"];
    if (ext.is_null()) ext = json::object();
    if (!ext.is_object()) fail(path_ + ": a baked primitive's extensions is not an object");
    return ext;
  }

  // The lightmap-lighting variant (BakedGltfInput::irradianceLightmapUris): each baked primitive keeps its material
  // and gets PRTBAKE_irradiance_lightmap; the _PRT_SH attributes go.
  void writeLightmapLighting() {
    useExtension(kIrradianceLightmapExtension);
    for (size_t k = 0; k < res_.instances.size(); ++k) {
      const InstanceRange& r = res_.instances[k];
      json& prim = meshes()[size_t(meshOfTarget_[target_[k]])]["primitives"][size_t(r.primitive)];
      json& attributes = prim["attributes"];
      for (auto it = attributes.begin(); it != attributes.end();)
        it = it.key().rfind("_PRT_SH", 0) == 0 ? attributes.erase(it) : std::next(it);
      json& extras = prim["extras"];
      if (extras.is_null()) extras = json::object();
      if (extras.is_object()) extras["prtbake"] = {{"instance", k}, {"node", r.node}, {"mesh", r.mesh}, {"primitive", r.primitive}};
      if (k >= in_.irradianceLightmapUris.size() || k >= res_.lightmaps.size()) continue;
      const Lightmap& m = res_.lightmaps[k];
      extensionsOf(prim)[kIrradianceLightmapExtension] = {{"texCoord", m.uvSet},
                                                          {"width", m.width},
                                                          {"height", m.height},
                                                          {"texture", {{"uri", in_.irradianceLightmapUris[k]}}},
                                                          {"intensity", 1.0}};
    }
  }

  void writeTransfer() {
    if (!in_.irradianceLightmapUris.empty()) {
      writeLightmapLighting();
      return;
    }
    if (in_.vertexColors) {
      writeVertexLighting();
      return;
    }
    const ReusableTransfer reuse = findReusableTransfer(doc_);
    for (size_t k = 0; k < res_.instances.size(); ++k) writeInstanceTransfer(k, reuse);
  }

  // The static-lighting variant (BakedGltfInput::vertexColors): every baked primitive gets COLOR_0 = the given
  // linear RGB and one unlit material (KHR_materials_unlit, white), so that any viewer shows the vertex colours
  // as they are; the _PRT_SH attributes and a previous COLOR_0 go. The other materials stay in the file.
  void writeVertexLighting() {
    json& materials = doc_["materials"];
    if (materials.is_null()) materials = json::array();
    if (!materials.is_array()) fail(path_ + ": materials is not an array");
    const size_t unlit = materials.size();
    materials.push_back({{"name", "prtbake vertex lighting"},
                         {"pbrMetallicRoughness", {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}}, {"metallicFactor", 0.0}}},
                         {"extensions", {{"KHR_materials_unlit", json::object()}}}});
    useExtension("KHR_materials_unlit");
    const std::vector<float>& rgb = *in_.vertexColors;
    for (size_t k = 0; k < res_.instances.size(); ++k) {
      const InstanceRange& r = res_.instances[k];
      json& prim = meshes()[size_t(meshOfTarget_[target_[k]])]["primitives"][size_t(r.primitive)];
      json& attributes = prim["attributes"];
      for (auto it = attributes.begin(); it != attributes.end();)
        it = (it.key().rfind("_PRT_SH", 0) == 0 || it.key() == "COLOR_0") ? attributes.erase(it) : std::next(it);
      std::vector<float> column(rgb.begin() + std::ptrdiff_t(r.firstVertex * 3),
                                rgb.begin() + std::ptrdiff_t((r.firstVertex + r.vertexCount) * 3));
      const size_t view = addView(reinterpret_cast<const char*>(column.data()), column.size() * sizeof(float), 34962);
      accessors().push_back({{"bufferView", view}, {"componentType", 5126}, {"count", r.vertexCount}, {"type", "VEC3"}});
      attributes["COLOR_0"] = accessors().size() - 1;
      prim["material"] = unlit;
      json& extras = prim["extras"];
      if (extras.is_null()) extras = json::object();
      if (extras.is_object()) extras["prtbake"] = {{"instance", k}, {"node", r.node}, {"mesh", r.mesh}, {"primitive", r.primitive}};
    }
  }

  void writeInstanceTransfer(size_t k, const ReusableTransfer& reuse) {
    const InstanceRange& r = res_.instances[k];
    json& prim = meshes()[size_t(meshOfTarget_[target_[k]])]["primitives"][size_t(r.primitive)];
    const int pos = prim.at("attributes").at("POSITION").get<int>();
    const size_t count = accessors().at(size_t(pos)).at("count").get<size_t>();
    if (count != r.vertexCount)
      fail(path_ + ": " + obj("meshes", size_t(r.mesh)) + ".primitives[" + std::to_string(r.primitive) + "] has " + std::to_string(count) +
           " vertices in the file but " + std::to_string(r.vertexCount) + " in the bake");
    // A re-bake of a baked glTF: the input's own _PRT_SH attributes go (with fewer bands, the old
    // higher ones would stay beside the new ones, describing another bake).
    json& primAttributes = prim["attributes"];
    std::map<std::string, size_t> previous;  // name -> reusable accessor
    for (auto it = primAttributes.begin(); it != primAttributes.end();) {
      if (it.key().rfind("_PRT_SH", 0) != 0) {
        ++it;
        continue;
      }
      if (it.value().is_number_unsigned() && reuse.accessors.count(it.value().get<size_t>())) previous[it.key()] = it.value().get<size_t>();
      it = primAttributes.erase(it);
    }
    for (const bool stored : {false, true}) {
      if (stored && !in_.storedCoefficients) break;
      const auto attributes = prtAttributes(res_.coefficientCount, res_.channels, stored ? kStoredPrefix : "_PRT_SH");
      for (size_t a = 0; a < attributes.size(); ++a) {
        const auto old = previous.find(attributes[a].first);
        prim["attributes"][attributes[a].first] = writeAttribute(stored ? res_.coefficients : engine_, r, a, attributes[a].second, count,
                                                                 old == previous.end() ? accessors().size() : old->second, reuse);
      }
    }
    json& extras = prim["extras"];
    if (extras.is_null()) extras = json::object();
    if (extras.is_object()) {
      extras["prtbake"] = {{"instance", k}, {"node", r.node}, {"mesh", r.mesh}, {"primitive", r.primitive}};
      if (gpuInstance_[k] >= 0) extras["prtbake"]["gpuInstance"] = gpuInstance_[k];
    }
    if (k < in_.lightmapUris.size() && k < res_.lightmaps.size()) {
      const Lightmap& m = res_.lightmaps[k];
      json textures = json::array();
      for (const std::string& uri : in_.lightmapUris[k]) textures.push_back({{"uri", uri}});
      extensionsOf(prim)[kLightmapExtension] = {{"texCoord", m.uvSet}, {"width", m.width}, {"height", m.height}, {"textures", textures}};
    }
  }

  // Attribute a (of channel a / g, coefficients 4 (a % g) .. + width - 1, g attributes per channel) of
  // instance r as an accessor: a new one when index is accessors().size(), else the reusable accessor
  // `index` of the previous transfer. Returns its index.
  size_t writeAttribute(const std::vector<float>& values, const InstanceRange& r, size_t a, int width, size_t count, size_t index,
                        const ReusableTransfer& reuse) {
    static const char* const kTypes[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
    const size_t nc = size_t(res_.coefficientCount), channels = size_t(res_.channels);
    const size_t groups = (nc + 3) / 4, channel = a / groups, group = a % groups;
    std::vector<float> column(count * size_t(width));
    std::vector<float> lo(size_t(width), 0.0f), hi(size_t(width), 0.0f);
    for (size_t v = 0; v < count; ++v)
      for (int c = 0; c < width; ++c) {
        const float x = values[((r.firstVertex + v) * channels + channel) * nc + 4 * group + size_t(c)];
        column[v * size_t(width) + size_t(c)] = x;
        if (v == 0 || x < lo[size_t(c)]) lo[size_t(c)] = x;
        if (v == 0 || x > hi[size_t(c)]) hi[size_t(c)] = x;
      }
    const char* columnBytes = reinterpret_cast<const char*>(column.data());
    const size_t size = column.size() * sizeof(float);
    json& accs = accessors();
    size_t view = 0;
    if (index == accs.size()) {
      view = addView(columnBytes, size, 34962);
    } else {
      // The old accessor and its view, the view's bytes overwritten when they fit exactly, else the view
      // pointed at new bytes (the old ones are then left unreferenced).
      view = accs[index]["bufferView"].get<size_t>();
      json& v = views()[view];
      const size_t at = v.value("byteOffset", size_t(0));
      if (!v.contains("byteStride") && v.value("byteLength", size_t(0)) == size && at % 4 == 0 && withinBuffer_.count(view) &&
          !reuse.overlappingViews.count(view)) {
        assert(at <= bin_.size() && size <= bin_.size() - at);
        std::memcpy(&bin_[at], columnBytes, size);
      } else {
        align(bin_, 4);
        v["buffer"] = 0;
        v["byteOffset"] = bin_.size();
        v["byteLength"] = size;
        v.erase("byteStride");
        bin_.append(columnBytes, size);
      }
      v["target"] = 34962;
    }
    json acc = {{"bufferView", view}, {"componentType", 5126}, {"count", count}, {"type", kTypes[width]}};
    if (count) {
      acc["min"] = lo;
      acc["max"] = hi;
    }
    if (index == accs.size()) {
      accs.push_back(acc);
    } else {
      for (const char* keep : {"name", "extras"})
        if (accs[index].contains(keep)) acc[keep] = accs[index][keep];
      accs[index] = acc;
    }
    return index;
  }

  // asset.extras.prtbake: the conventions of the attributes and the bake's settings.
  void recordConventions() {
    if (in_.vertexColors || !in_.irradianceLightmapUris.empty()) {
      json& assetExtras = doc_["asset"]["extras"];
      if (assetExtras.is_null()) assetExtras = json::object();
      if (!assetExtras.is_object()) fail(path_ + ": asset.extras is not an object: cannot record the conventions");
      assetExtras["prtbake"] = {{"format", in_.vertexColors ? "prtbake-vertex-lighting" : "prtbake-lightmap-lighting"},
                                {"version", 1},
                                {"generator", generatorName()},
                                {"content", in_.vertexColorsNote}};
      return;
    }
    json names = json::array();
    for (const auto& a : prtAttributes(res_.coefficientCount, res_.channels)) names.push_back(a.first);
    json stored = json::array();
    for (const auto& a : prtAttributes(res_.coefficientCount, res_.channels, kStoredPrefix)) stored.push_back(a.first);
    json& assetExtras = doc_["asset"]["extras"];
    if (assetExtras.is_null()) assetExtras = json::object();
    if (!assetExtras.is_object()) fail(path_ + ": asset.extras is not an object: cannot record the conventions");
    json& record = assetExtras["prtbake"];
    record = {{"format", "prtbake-transfer-attributes"},
              {"version", 1},
              {"generator", generatorName()},
              {"attributes", names},
              {"values", "standard"},
              {"shading",
               "exit radiance = albedo / pi * sum_i l_i t_i, t_i the attributes (channel by channel for 3 channels), l_i the "
               "SH coefficients of the incident radiance in the frame below (mesh: rotated into each node's frame)"},
              {"layout", res_.channels == 3 ? "coefficient i of channel C (R, G, B) of a vertex is component i % 4 of _PRT_SH_C<i / 4>"
                                            : "coefficient i of a vertex is component i % 4 of _PRT_SH<i / 4>"},
              {"basis", basisJson()},
              {"coefficients", res_.coefficientCount},
              {"channels", res_.channels},
              {"quantity", transferQuantity(in_.settings)}};
    writeSettings(in_.settings, &record);  // the bake's settings, as in the manifest (settings_json.h)
    if (in_.storedCoefficients) record["storedAttributes"] = stored;
    if (!in_.lightmapUris.empty() && !res_.lightmaps.empty()) writeLightmapConventions();
  }

  // The root PRTBAKE_lightmap object (the conventions of the primitives' lightmap textures) and extensionsUsed.
  void writeLightmapConventions() {
    json& ext = doc_["extensions"];
    if (ext.is_null()) ext = json::object();
    if (!ext.is_object()) fail(path_ + ": the root extensions is not an object");
    const int channels = res_.channels;
    ext[kLightmapExtension] = {
        {"version", 1},
        {"bands", res_.bands},
        {"coefficients", res_.coefficientCount},
        {"channels", channels},
        {"frame", toString(in_.settings.frame)},
        {"basis", basisJson()},
        {"values", "standard"},
        {"encoding", "OpenEXR, RGBA, half float, zip; row 0 at v = 0; no scale or bias"},
        {"layout", channels == 3
                       ? "texel value f = 3 i + c (coefficient i, channel c: R, G, B) is component f % 4 (R, G, B, A) of texture f / 4"
                       : "texel value i (coefficient i) is component i % 4 (R, G, B, A) of texture i / 4"},
        {"shading",
         "exit radiance = albedo / pi * sum_i l_i t_i, t_i the texel's values bilinearly filtered at texCoord (channel by "
         "channel for 3 channels), l_i the SH coefficients of the incident radiance in the frame above"}};
    useExtension(kLightmapExtension);
  }

  // The output's bytes: a .glb with one BIN chunk, or a .gltf with one data: URI buffer.
  std::string container() {
    const bool binaryOut = endsWithNoCase(outputPath_, ".glb");
    if (bin_.size() > 0xFFFFFFF0ull) fail(outputPath_ + ": the baked glTF would be over 4 GiB");
    json buffer = {{"byteLength", bin_.size()}};
    if (!binaryOut) buffer["uri"] = "data:application/octet-stream;base64," + base64Encode(bin_);
    doc_["buffers"] = json::array({buffer});
    std::string text;
    try {
      text = doc_.dump(binaryOut ? -1 : 1, ' ', false, json::error_handler_t::replace);
    } catch (const std::exception& e) {
      fail(path_ + ": the glTF JSON cannot be written back (" + e.what() + ")");
    }
    return binaryOut ? glbContainer(text, bin_) : text + "\n";
  }
};

}  // namespace

bool writeBakedGltf(const BakedGltfInput& in, const std::string& outputPath, std::string* bytes, std::string* error) {
  try {
    *bytes = BakedGltfWriter(in, outputPath).write();
  } catch (const InputError& f) {
    *error = f.message;
    return false;
  } catch (const std::exception& e) {
    *error = in.inputPath + ": unexpected glTF structure (" + e.what() + ")";
    return false;
  }
  return true;
}

}  // namespace prt
