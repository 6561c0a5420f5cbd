// gltf_baked.cpp - see gltf_baked.h.
#include "prt/gltf_baked.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <map>
#include <set>

#include "prt/gltf_writer.h"
#include "prt/sh.h"

namespace prt {

namespace {

using nlohmann::json;

struct Fail {
  std::string message;
};
[[noreturn]] void fail(const std::string& m) { throw Fail{m}; }
std::string obj(const char* kind, size_t index) { return std::string(kind) + "[" + std::to_string(index) + "]"; }

bool endsWithNoCase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

std::string readFileLimited(const std::string& path, uint64_t limit) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) fail(path + ": cannot open the file");
  const std::streamoff size = f.tellg();
  if (size < 0) fail(path + ": cannot read the file");
  if (uint64_t(size) > limit) fail(path + ": the file is over the limit of " + std::to_string(limit) + " bytes");
  std::string data(size_t(size), '\0');
  f.seekg(0);
  if (size > 0 && !f.read(&data[0], size)) fail(path + ": cannot read the file");
  return data;
}

std::string percentDecode(const std::string& uri) {
  std::string out;
  for (size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && std::isxdigit(static_cast<unsigned char>(uri[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(uri[i + 2]))) {
      out.push_back(char(std::stoi(uri.substr(i + 1, 2), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(uri[i]);
    }
  }
  return out;
}

uint32_t u32(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

// The bytes a URI points to (data: or a file relative to the input's folder); *mime gets a data: URI's type.
std::string resolveUri(const std::string& uri, const std::string& baseDir, uint64_t limit, const std::string& who,
                       std::string* mime) {
  if (uri.compare(0, 5, "data:") == 0) {
    const size_t comma = uri.find(',');
    const size_t b64 = uri.find(";base64");
    if (comma == std::string::npos || b64 == std::string::npos || b64 > comma)
      fail(who + ": only base64 data: URIs are supported");
    if (mime) *mime = uri.substr(5, b64 - 5);
    std::string bytes;
    if (!base64Decode(uri.substr(comma + 1), &bytes)) fail(who + ": the data: URI is not valid base64");
    return bytes;
  }
  if (uri.find("://") != std::string::npos) fail(who + ": URI " + uri + " is not a relative file name");
  const std::string path = baseDir + percentDecode(uri);
  try {
    return readFileLimited(path, limit);
  } catch (const Fail& f) {
    fail(who + ": " + f.message);
  }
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

void align(std::string& bin, size_t a) {
  while (bin.size() % a) bin.push_back('\0');
}

}  // namespace

bool isBakedGltfPath(const std::string& path) { return endsWithNoCase(path, ".glb") || endsWithNoCase(path, ".gltf"); }

std::vector<std::pair<std::string, int>> prtAttributes(int coefficients) {
  std::vector<std::pair<std::string, int>> out;
  for (int k = 0; 4 * k < coefficients; ++k) out.emplace_back("_PRT_SH" + std::to_string(k), std::min(4, coefficients - 4 * k));
  return out;
}

bool writeBakedGltf(const BakedGltfInput& in, const std::string& outputPath, std::string* bytes, std::string* error) {
  const std::string& path = in.inputPath;
  const BakeResult& res = in.result;
  try {
    if (!isBakedGltfPath(outputPath)) fail(outputPath + ": the baked glTF's name must end in .glb or .gltf");
    if (res.shard.first != 0 || res.shard.count != res.vertices ||
        res.coefficients.size() != res.vertices * size_t(res.coefficientCount))
      fail(outputPath + ": a baked glTF needs a whole (unsharded) bake");
    const bool binaryOut = endsWithNoCase(outputPath, ".glb");
    const size_t slash = path.find_last_of('/');
    const std::string baseDir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);

    // The input's JSON and GLB-stored buffer.
    const std::string data = readFileLimited(path, in.limits.maxFileBytes);
    std::string jsonText, glbBin;
    bool haveGlbBin = false;
    if (data.size() >= 4 && std::memcmp(data.data(), "glTF", 4) == 0) {
      if (data.size() < 20) fail(path + ": truncated .glb");
      size_t at = 12;
      bool first = true;
      while (at + 8 <= data.size()) {
        const uint32_t len = u32(data, at), type = u32(data, at + 4);
        if (len > data.size() - at - 8) fail(path + ": a .glb chunk runs past the end of the file");
        if (first && type != 0x4E4F534Au) fail(path + ": the first .glb chunk is not JSON");
        if (first) jsonText = data.substr(at + 8, len);
        else if (type == 0x004E4942u && !haveGlbBin) {
          glbBin = data.substr(at + 8, len);
          haveGlbBin = true;
        }
        first = false;
        at += 8 + size_t(len);
      }
      if (first) fail(path + ": the .glb has no JSON chunk");
    } else {
      jsonText = data;
    }
    json doc;
    try {
      doc = json::parse(jsonText);
    } catch (const std::exception& e) {
      fail(path + ": the glTF JSON cannot be parsed (" + e.what() + ")");
    }

    // Compressed geometry: not yet (gltf_baked.h).
    json& meshes = doc["meshes"];
    for (size_t m = 0; m < meshes.size(); ++m) {
      const json& prims = meshes[m].value("primitives", json::array());
      for (size_t p = 0; p < prims.size(); ++p)
        if (prims[p].contains("extensions") && prims[p]["extensions"].contains("KHR_draco_mesh_compression"))
          fail(path + ": " + obj("meshes", m) + ".primitives[" + std::to_string(p) +
               "] is Draco-compressed: a baked glTF of compressed input needs the decoded geometry, which this "
               "build cannot write yet");
    }
    if (doc.contains("bufferViews"))
      for (size_t v = 0; v < doc["bufferViews"].size(); ++v)
        if (doc["bufferViews"][v].contains("extensions") && doc["bufferViews"][v]["extensions"].contains("EXT_meshopt_compression"))
          fail(path + ": " + obj("bufferViews", v) +
               " is meshopt-compressed: a baked glTF of compressed input needs the decoded geometry, which this "
               "build cannot write yet");

    // One output buffer: every input buffer, at a 16-byte aligned base, then the images, then the transfer.
    std::string bin;
    std::vector<size_t> base;
    if (doc.contains("buffers")) {
      for (size_t b = 0; b < doc["buffers"].size(); ++b) {
        const json& jb = doc["buffers"][b];
        const uint64_t byteLength = jb.at("byteLength").get<uint64_t>();
        std::string content;
        if (jb.contains("uri")) {
          content = resolveUri(jb["uri"].get<std::string>(), baseDir, in.limits.maxFileBytes, path + ": " + obj("buffers", b), nullptr);
        } else if (b == 0 && haveGlbBin) {
          content = glbBin;
        } else {
          fail(path + ": " + obj("buffers", b) + " has no data");
        }
        if (content.size() < byteLength)
          fail(path + ": " + obj("buffers", b) + " has " + std::to_string(content.size()) + " bytes, fewer than its byteLength " +
               std::to_string(byteLength));
        align(bin, 16);
        base.push_back(bin.size());
        bin.append(content, 0, size_t(byteLength));
      }
    }
    json& views = doc["bufferViews"];
    if (!views.is_array()) views = json::array();
    for (size_t v = 0; v < views.size(); ++v) {
      const size_t b = views[v].at("buffer").get<size_t>();
      if (b >= base.size()) fail(path + ": " + obj("bufferViews", v) + " names a buffer that does not exist");
      views[v]["buffer"] = 0;
      views[v]["byteOffset"] = base[b] + views[v].value("byteOffset", size_t(0));
    }
    auto addView = [&](const char* p, size_t n, int target) {
      align(bin, 4);
      json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", n}};
      if (target) v["target"] = target;
      bin.append(p, n);
      views.push_back(v);
      return views.size() - 1;
    };
    if (doc.contains("images")) {
      for (size_t i = 0; i < doc["images"].size(); ++i) {
        json& im = doc["images"][i];
        if (!im.contains("uri")) continue;
        std::string mime;
        const std::string content =
            resolveUri(im["uri"].get<std::string>(), baseDir, in.limits.maxFileBytes, path + ": " + obj("images", i), &mime);
        if (mime.empty() || mime == "application/octet-stream") mime = imageMime(content);
        if (mime.empty()) mime = im.value("mimeType", "");
        if (mime.empty()) fail(path + ": " + obj("images", i) + ": unknown image type (not PNG, JPEG, WebP or KTX2)");
        im.erase("uri");
        im["bufferView"] = addView(content.data(), content.size(), 0);
        im["mimeType"] = mime;
      }
    }

    // Which mesh each baked node draws: its own, or a copy when the mesh is shared with other nodes.
    json& nodes = doc["nodes"];
    std::map<int, int> nodeUsers;  // mesh -> nodes drawing it
    for (size_t n = 0; n < nodes.size(); ++n)
      if (nodes[n].contains("mesh")) ++nodeUsers[nodes[n]["mesh"].get<int>()];
    std::map<int, std::set<int>> bakedUsers;  // mesh -> baked nodes drawing it
    for (const InstanceRange& r : res.instances) bakedUsers[r.mesh].insert(r.node);
    std::map<int, int> meshOfNode;  // baked node -> output mesh
    std::set<int> keptOriginal;
    for (const InstanceRange& r : res.instances) {
      if (meshOfNode.count(r.node)) continue;
      if (r.node < 0 || size_t(r.node) >= nodes.size() || r.mesh < 0 || size_t(r.mesh) >= meshes.size() ||
          nodes[size_t(r.node)].value("mesh", -1) != r.mesh)
        fail(path + ": the bake's instances do not match the file (" + obj("nodes", size_t(std::max(r.node, 0))) + ")");
      // Keep the original for the first baked node when only baked nodes draw the mesh; else copy.
      if (!keptOriginal.count(r.mesh) && nodeUsers[r.mesh] == int(bakedUsers[r.mesh].size())) {
        keptOriginal.insert(r.mesh);
        meshOfNode[r.node] = r.mesh;
      } else {
        json copy = meshes[size_t(r.mesh)];
        if (copy.contains("name")) copy["name"] = copy["name"].get<std::string>() + " (node " + std::to_string(r.node) + ")";
        meshes.push_back(copy);
        meshOfNode[r.node] = int(meshes.size() - 1);
      }
      nodes[size_t(r.node)]["mesh"] = meshOfNode[r.node];
    }

    // The transfer: one tightly packed bufferView and accessor per attribute per instance.
    json& accessors = doc["accessors"];
    if (!accessors.is_array()) accessors = json::array();
    const int nc = res.coefficientCount;
    const auto attributes = prtAttributes(nc);
    static const char* const kTypes[] = {"", "SCALAR", "VEC2", "VEC3", "VEC4"};
    std::vector<float> column;
    for (size_t k = 0; k < res.instances.size(); ++k) {
      const InstanceRange& r = res.instances[k];
      json& prim = meshes[size_t(meshOfNode[r.node])]["primitives"][size_t(r.primitive)];
      const int pos = prim.at("attributes").at("POSITION").get<int>();
      const size_t count = accessors.at(size_t(pos)).at("count").get<size_t>();
      if (count != r.vertexCount)
        fail(path + ": " + obj("meshes", size_t(r.mesh)) + ".primitives[" + std::to_string(r.primitive) + "] has " +
             std::to_string(count) + " vertices in the file but " + std::to_string(r.vertexCount) + " in the bake");
      for (size_t a = 0; a < attributes.size(); ++a) {
        const int width = attributes[a].second;
        column.resize(count * size_t(width));
        std::vector<float> lo(size_t(width), 0.0f), hi(size_t(width), 0.0f);
        for (size_t v = 0; v < count; ++v)
          for (int c = 0; c < width; ++c) {
            const float x = res.coefficients[(r.firstVertex + v) * size_t(nc) + 4 * a + size_t(c)];
            column[v * size_t(width) + size_t(c)] = x;
            if (v == 0 || x < lo[size_t(c)]) lo[size_t(c)] = x;
            if (v == 0 || x > hi[size_t(c)]) hi[size_t(c)] = x;
          }
        const size_t view = addView(reinterpret_cast<const char*>(column.data()), column.size() * sizeof(float), 34962);
        json acc = {{"bufferView", view}, {"componentType", 5126}, {"count", count}, {"type", kTypes[width]}};
        if (count) {
          acc["min"] = lo;
          acc["max"] = hi;
        }
        accessors.push_back(acc);
        prim["attributes"][attributes[a].first] = accessors.size() - 1;
      }
      json& extras = prim["extras"];
      if (extras.is_null()) extras = json::object();
      if (extras.is_object()) extras["prtbake"] = {{"instance", k}, {"node", r.node}, {"mesh", r.mesh}, {"primitive", r.primitive}};
    }

    json names = json::array();
    for (const auto& a : attributes) names.push_back(a.first);
    json& assetExtras = doc["asset"]["extras"];
    if (assetExtras.is_null()) assetExtras = json::object();
    if (!assetExtras.is_object()) fail(path + ": asset.extras is not an object: cannot record the conventions");
    assetExtras["prtbake"] = {
        {"format", "prtbake-transfer-attributes"},
        {"version", 1},
        {"generator", std::string("prtbake ") + PRTBAKE_VERSION},
        {"attributes", names},
        {"layout", "coefficient i of a vertex is component i % 4 of _PRT_SH<i / 4>"},
        {"basis", {{"type", "real-sh"}, {"phase", "condon-shortley"}, {"index", "l*(l+1)+m"}, {"normalization", "orthonormal"}}},
        {"bands", res.bands},
        {"coefficients", nc},
        {"channels", 1},
        {"quantity", "shadowed-diffuse-transfer"},
        {"projection", toString(in.settings.projection)},
        {"frame", toString(in.settings.frame)},
        {"samples", in.settings.samples},
        {"seed", in.settings.seed},
        {"originOffset", in.settings.originOffset}};

    if (bin.size() > 0xFFFFFFF0ull) fail(outputPath + ": the baked glTF would be over 4 GiB");
    json buffer = {{"byteLength", bin.size()}};
    if (!binaryOut) buffer["uri"] = "data:application/octet-stream;base64," + base64Encode(bin);
    doc["buffers"] = json::array({buffer});
    std::string text;
    try {
      text = doc.dump(binaryOut ? -1 : 1);
    } catch (const std::exception& e) {
      fail(path + ": the glTF JSON cannot be written back (" + e.what() + ")");
    }
    *bytes = binaryOut ? glbContainer(text, bin) : text + "\n";
  } catch (const Fail& f) {
    *error = f.message;
    return false;
  } catch (const std::exception& e) {
    *error = path + ": unexpected glTF structure (" + e.what() + ")";
    return false;
  }
  return true;
}

}  // namespace prt
