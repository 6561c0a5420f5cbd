// prepass.cpp - see prepass.h.
#include "prt/gltf/prepass.h"

#include "prt/gltf/asset_uri.h"
#include "prt/gltf/glb.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

namespace prt {
namespace gltfdecode {

namespace {

using nlohmann::json;

void appendU32(std::string& s, uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  s.append(b, 4);
}

// An EXT_meshopt_compression fallback buffer ("extensions": {"EXT_meshopt_compression": {"fallback": true}}).
bool isMeshoptFallback(const json& b) {
  const auto ext = b.find("extensions");
  if (ext == b.end() || !ext->is_object()) return false;
  const auto mo = ext->find("EXT_meshopt_compression");
  if (mo == ext->end() || !mo->is_object()) return false;
  const auto fb = mo->find("fallback");
  return fb != mo->end() && fb->is_boolean() && fb->get<bool>();
}

// Rewrites the document; returns true if anything changed.
bool rewrite(json& doc, bool binary, PrepassResult* result) {
  bool changed = false;
  if (!doc.is_object()) return false;
  const auto buffers = doc.find("buffers");
  if (buffers != doc.end() && buffers->is_array()) {
    for (size_t i = 0; i < buffers->size(); ++i) {
      json& b = (*buffers)[i];
      if (!b.is_object() || b.contains("uri")) continue;
      if (binary && i == 0) continue;       // the .glb's BIN chunk
      if (!isMeshoptFallback(b)) continue;  // refused by checkExternalBuffers
      // EXT_meshopt_compression: "the fallback buffer ... may omit uri", its content is never read by a
      // loader that supports the extension. One zero byte satisfies tinygltf; the loader never reads it.
      b["uri"] = "data:application/octet-stream;base64,AA==";
      b["byteLength"] = 1;
      result->fallbackBuffers.insert(int(i));
      changed = true;
    }
  }
  const auto meshes = doc.find("meshes");
  const auto accessors = doc.find("accessors");
  if (meshes != doc.end() && meshes->is_array()) {
    for (size_t m = 0; m < meshes->size(); ++m) {
      json& mesh = (*meshes)[m];
      if (!mesh.is_object()) continue;
      const auto prims = mesh.find("primitives");
      if (prims == mesh.end() || !prims->is_array()) continue;
      for (size_t p = 0; p < prims->size(); ++p) {
        json& prim = (*prims)[p];
        if (!prim.is_object()) continue;
        const auto ind = prim.find("indices");
        if (ind == prim.end() || !ind->is_number_integer()) continue;
        const int64_t a = ind->get<int64_t>();
        if (accessors == doc.end() || !accessors->is_array() || a < 0 || uint64_t(a) >= accessors->size()) continue;
        const json& acc = (*accessors)[size_t(a)];
        if (!acc.is_object() || acc.contains("bufferView")) continue;
        result->detachedIndices[{int(m), int(p)}] = int(a);
        prim.erase("indices");
        changed = true;
      }
    }
  }
  return changed;
}

// File URIs are percent-decoded by percentDecode (asset_uri.h): '+' is itself. tinygltf's decoder
// (dlib::urldecode) also turns '+' into a space, the HTML-form rule, which is wrong for a path; rewrite()
// therefore escapes '+' as "%2B" before tinygltf sees the document, so that the file checked here and the
// file tinygltf opens (whose bytes the baked glTF writer gathers, document.h) are one file.

// The data: URIs tinygltf 2.7 decodes (IsDataURI); it opens any other URI, "data:..." included, as a file.
bool tinygltfDataUri(const std::string& u) {
  for (const char* p :
       {"data:application/octet-stream;base64,", "data:image/jpeg;base64,", "data:image/png;base64,", "data:image/bmp;base64,",
        "data:image/gif;base64,", "data:text/plain;base64,", "data:application/gltf-buffer;base64,"})
    if (u.rfind(p, 0) == 0) return true;
  return false;
}

// '+' -> "%2B" in the file URIs of buffers and images (see percentDecode above). Returns true if anything changed.
bool escapePlus(json& doc) {
  bool changed = false;
  for (const char* array : {"buffers", "images"}) {
    const auto a = doc.find(array);
    if (a == doc.end() || !a->is_array()) continue;
    for (json& o : *a) {
      if (!o.is_object()) continue;
      const auto uri = o.find("uri");
      if (uri == o.end() || !uri->is_string()) continue;
      const std::string u = uri->get<std::string>();
      if (u.rfind("data:", 0) == 0 || u.find('+') == std::string::npos) continue;
      std::string e;
      for (char c : u) e += c == '+' ? std::string("%2B") : std::string(1, c);
      *uri = e;
      changed = true;
    }
  }
  return changed;
}

// The bytes of a base64 payload, or -1 if it is not canonical base64 (RFC 4648 alphabet, '=' padding only
// at the end, a multiple of 4 characters).
int64_t base64Bytes(const std::string& s, size_t from) {
  const size_t n = s.size() - from;
  if (n % 4 != 0) return -1;
  size_t pad = 0;
  for (size_t i = from; i < s.size(); ++i) {
    const char c = s[i];
    const bool alpha = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '+' || c == '/';
    if (c == '=') {
      ++pad;
    } else if (!alpha || pad > 0) {
      return -1;
    }
  }
  if (pad > 2) return -1;
  return int64_t(n / 4 * 3 - pad);
}

// External buffer files: a missing or short file is reported here, naming the buffer, rather than by
// tinygltf's generic message; so is a data: URI that is not base64 or does not hold byteLength bytes (tinygltf
// would quote the whole URI). Image files are not needed by the bake (its image loader skips them, and a
// missing one is only tinygltf's warning) but tinygltf reads each whole: one that is not a regular file (a
// directory) or is over the limit is refused here.
bool checkExternalBuffers(const json& doc, bool binary, int64_t binLength, const UriBase& uris, uint64_t maxBufferBytes,
                          PrepassResult* result, std::string* error) {
  const auto buffers = doc.find("buffers");
  if (buffers != doc.end() && buffers->is_array()) {
    uint64_t total = 0;  // tinygltf holds every buffer's bytes at once (the same file listed twice, twice)
    for (size_t i = 0; i < buffers->size(); ++i) {
      const json& b = (*buffers)[i];
      if (!b.is_object()) continue;
      const auto uri = b.find("uri");
      const auto len = b.find("byteLength");
      const std::string who = "buffers[" + std::to_string(i) + "]";
      if (len == b.end() || !len->is_number_unsigned()) continue;  // checkCoreProperties
      const uint64_t want = len->get<uint64_t>();
      if (uri == b.end()) {
        // Only the .glb's first buffer stands for its BIN chunk (glTF 2.0, 4.4.3.3); tinygltf would give
        // every buffer without a uri a copy of it. A meshopt fallback buffer has no data at all.
        if (isMeshoptFallback(b)) continue;
        if (!(binary && i == 0)) {
          *error =
              who + ": has no uri (only buffers[0] of a .glb, its BIN chunk, or an EXT_meshopt_compression fallback buffer may omit it)";
          return false;
        }
        if (binLength < 0) {
          *error = who + ": has no uri, and the .glb has no BIN chunk";
          return false;
        }
        // The chunk may be longer (padding to 4 bytes, or more, which the validator only warns about).
        if (uint64_t(binLength) < want) {
          *error = who + ": byteLength " + std::to_string(want) + " is more than the .glb's BIN chunk holds (" + std::to_string(binLength) +
                   " bytes)";
          return false;
        }
      }
      if (want > maxBufferBytes || total + want > maxBufferBytes) {
        *error = who + ": the buffers would hold " + std::to_string(total + want) + " bytes in all, over the limit of " +
                 std::to_string(maxBufferBytes);
        return false;
      }
      total += want;
      if (uri == b.end() || !uri->is_string()) continue;
      const std::string u = uri->get<std::string>();
      if (u.rfind("data:", 0) == 0) {
        const size_t comma = u.find(',');
        if (comma == std::string::npos || comma < 12 || u.compare(comma - 7, 7, ";base64") != 0) {
          *error = who + ": its data: URI is not base64 (only \"data:<type>;base64,<data>\" is supported)";
          return false;
        }
        if (!tinygltfDataUri(u)) {
          *error = who + ": its data: URI's type \"" + u.substr(5, comma - 12) +
                   "\" is not supported (application/octet-stream or application/gltf-buffer)";
          return false;
        }
        const int64_t bytes = base64Bytes(u, comma + 1);
        if (bytes < 0) {
          *error = who + ": its data: URI is not valid base64";
          return false;
        }
        if (uint64_t(bytes) != want) {
          *error = who + ": its data: URI holds " + std::to_string(bytes) + " bytes, not its byteLength " + std::to_string(want);
          return false;
        }
        continue;
      }
      std::string path, problem;
      if (!assetFile(u, uris.baseDir, uris.realRoot, &path, &problem)) {
        *error = who + ": " + problem;
        return false;
      }
      std::error_code ec;
      const bool regular = std::filesystem::is_regular_file(path, ec);
      const auto size = regular ? std::filesystem::file_size(path, ec) : 0;
      if (ec || !regular) {
        *error = who + ": cannot open its file " + path + " (uri \"" + u + "\")" +
                 (std::filesystem::is_directory(path, ec) ? ": it is a directory" : "");
        return false;
      }
      if (size > maxBufferBytes) {
        *error =
            who + ": its file " + path + " has " + std::to_string(size) + " bytes, over the limit of " + std::to_string(maxBufferBytes);
        return false;
      }
      if (size < want) {
        *error =
            who + ": its file " + path + " has " + std::to_string(size) + " bytes, shorter than its byteLength " + std::to_string(want);
        return false;
      }
      if (size != want) {
        *error = who + ": its file " + path + " has " + std::to_string(size) + " bytes, not its byteLength " + std::to_string(want);
        return false;
      }
      result->files.push_back(path);
      result->bufferFiles.insert(path);
    }
  }
  const auto images = doc.find("images");
  if (images != doc.end() && images->is_array()) {
    for (size_t i = 0; i < images->size(); ++i) {
      const json& im = (*images)[i];
      if (!im.is_object()) continue;
      const auto uri = im.find("uri");
      if (uri == im.end() || !uri->is_string()) continue;
      const std::string u = uri->get<std::string>();
      // A data: URI holds its bytes. tinygltf would open one of a type it does not decode (image/webp, say) as
      // a file; its file callbacks (gltf_loader.cpp) read only the files accepted here, so it reads nothing.
      if (u.rfind("data:", 0) == 0) {
        result->imageDataUris[int(i)] = u;
        continue;
      }
      const std::string who = "images[" + std::to_string(i) + "]";
      std::string path, problem;
      if (!assetFile(u, uris.baseDir, uris.realRoot, &path, &problem)) {
        *error = who + ": " + problem;
        return false;
      }
      result->imageFiles[int(i)] = path;
      std::error_code ec;
      if (!std::filesystem::exists(path, ec)) continue;  // tinygltf's warning; the bake does not need it
      if (!std::filesystem::is_regular_file(path, ec)) {
        *error = who + ": its uri \"" + u + "\" is not a file (" + path + ")";
        return false;
      }
      const auto size = std::filesystem::file_size(path, ec);
      if (!ec && size > maxBufferBytes) {
        *error =
            who + ": its file " + path + " has " + std::to_string(size) + " bytes, over the limit of " + std::to_string(maxBufferBytes);
        return false;
      }
      result->files.push_back(path);
    }
  }
  return true;
}

// tinygltf 2.7 reads the core properties leniently: a property of the wrong JSON type is skipped as if
// absent ("mode": "0" would bake POINTS as triangles), an index is stored as `int` (2^32 + 2 becomes 2) and a
// negative offset is read as 0. The properties the bake and the baked glTF writer use are therefore checked
// here, on the exact JSON values, before tinygltf sees them: what tinygltf stores as `int` (indices, modes,
// component types, the sparse counts and offsets) must be an integer in [0, 2^31), what it stores as size_t
// (offsets, lengths, accessor counts) one in [0, 2^63) (their ranges are the loader's checks), counts are at
// least 1, and the node transforms are arrays of 3, 4 or 16 numbers.
class CorePropertyCheck {
 public:
  explicit CorePropertyCheck(std::string* error) : error_(error) {}

  bool run(const json& doc) {
    if (!version(doc) || !check(doc, "the document", {{"scene", Index}})) return false;
    auto scene = [&](const json& o, const std::string& who) { return check(o, who, {{"nodes", Indices}}); };
    auto mesh = [&](const json& o, const std::string& who) {
      return each(o, "primitives", who + ".", [&](const json& p, const std::string& pw) { return primitive(p, pw); });
    };
    auto node = [&](const json& o, const std::string& who) { return this->node(o, who); };
    auto accessor = [&](const json& o, const std::string& who) { return this->accessor(o, who); };
    auto view = [&](const json& o, const std::string& who) { return bufferView(o, who); };
    auto buffer = [&](const json& o, const std::string& who) { return check(o, who, {{"byteLength", Size}}); };
    auto image = [&](const json& o, const std::string& who) { return check(o, who, {{"bufferView", Index}}); };
    return each(doc, "scenes", "", scene) && each(doc, "nodes", "", node) && each(doc, "meshes", "", mesh) &&
           each(doc, "accessors", "", accessor) && each(doc, "bufferViews", "", view) && each(doc, "buffers", "", buffer) &&
           each(doc, "images", "", image);
  }

 private:
  enum Kind { Index, Count32, Count, Size, Boolean, Number3, Number4, Number16, Indices, Object };
  struct Property {
    const char* key;
    Kind kind;
  };
  std::string* error_;

  static std::string describe(Kind k) {
    switch (k) {
      case Index:
        return "an integer in [0, 2^31)";
      case Count32:
        return "an integer in [1, 2^31)";
      case Count:
        return "an integer in [1, 2^63)";
      case Boolean:
        return "true or false";
      case Size:
        return "an integer in [0, 2^63)";
      case Number3:
        return "an array of 3 numbers";
      case Number4:
        return "an array of 4 numbers";
      case Number16:
        return "an array of 16 numbers";
      case Indices:
        return "an array of integers in [0, 2^31)";
      default:
        return "an object";
    }
  }
  static bool isIndex(const json& v) {
    return v.is_number_integer() &&
           (v.is_number_unsigned() ? v.get<uint64_t>() <= uint64_t(INT32_MAX) : v.get<int64_t>() >= 0 && v.get<int64_t>() <= INT32_MAX);
  }
  static bool valid(const json& v, Kind k) {
    switch (k) {
      case Index:
        return isIndex(v);
      case Count32:
        return isIndex(v) && v.get<int64_t>() >= 1;
      case Count:
        return v.is_number_unsigned() && v.get<uint64_t>() >= 1 && v.get<uint64_t>() <= uint64_t(INT64_MAX);
      case Boolean:
        return v.is_boolean();
      case Size:
        return v.is_number_unsigned() && v.get<uint64_t>() <= uint64_t(INT64_MAX);
      case Number3:
      case Number4:
      case Number16: {
        const size_t n = k == Number3 ? 3 : k == Number4 ? 4 : 16;
        if (!v.is_array() || v.size() != n) return false;
        for (const json& x : v)
          if (!x.is_number()) return false;
        return true;
      }
      case Indices:
        if (!v.is_array()) return false;
        for (const json& x : v)
          if (!isIndex(x)) return false;
        return true;
      default:
        return v.is_object();
    }
  }
  bool fail(const std::string& message) {
    *error_ = message;
    return false;
  }
  // Checks the listed properties of o (when present); who names o.
  bool check(const json& o, const std::string& who, std::initializer_list<Property> props) {
    if (!o.is_object()) return true;
    for (const Property& p : props) {
      const auto it = o.find(p.key);
      if (it == o.end() || valid(*it, p.kind)) continue;
      std::string value = it->dump();
      if (value.size() > 40) value = value.substr(0, 37) + "...";
      return fail(who + ": " + p.key + " " + value + " is not " + describe(p.kind));
    }
    return true;
  }
  // fn(element, its name) for each element of parent's array `array` (absent: none), which must be objects.
  template <class Fn>
  bool each(const json& parent, const char* array, const std::string& prefix, Fn&& fn) {
    const auto a = parent.find(array);
    if (a == parent.end()) return true;
    if (!a->is_array()) return fail(prefix + array + " is not an array");
    for (size_t i = 0; i < a->size(); ++i) {
      const json& o = (*a)[i];
      const std::string who = prefix + array + "[" + std::to_string(i) + "]";
      if (!o.is_object()) return fail(who + " is not an object");
      if (!fn(o, who)) return false;
    }
    return true;
  }

  // The version: a glTF 2.x file (asset.version "2.<minor>", asset.minVersion at most 2.0); the extension
  // lists are arrays of strings.
  bool version(const json& doc) {
    const auto asset = doc.find("asset");
    if (asset == doc.end() || !asset->is_object() || !asset->contains("version") || !(*asset)["version"].is_string())
      return fail("asset.version is missing: not a glTF 2.0 file");
    for (const char* key : {"version", "minVersion"}) {
      const auto v = asset->find(key);
      if (v == asset->end()) continue;
      const std::string text = v->is_string() ? v->get<std::string>() : v->dump();
      const bool two = text.rfind("2.", 0) == 0 && text.size() > 2 && text.find_first_not_of("0123456789", 2) == std::string::npos;
      if (!two || (std::string(key) == "minVersion" && text != "2.0"))
        return fail(std::string("asset.") + key + " \"" + text + "\": not a glTF 2.0 file");
    }
    for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
      const auto e = doc.find(key);
      if (e == doc.end()) continue;
      bool strings = e->is_array();
      for (const json& x : strings ? *e : json::array()) strings = strings && x.is_string();
      if (!strings) return fail(std::string(key) + " is not an array of strings");
    }
    return true;
  }

  bool node(const json& o, const std::string& who) {
    if (!check(o, who,
               {{"mesh", Index},
                {"camera", Index},
                {"skin", Index},
                {"children", Indices},
                {"matrix", Number16},
                {"rotation", Number4},
                {"scale", Number3},
                {"translation", Number3}}))
      return false;
    const auto matrix = o.find("matrix");
    if (matrix == o.end()) return true;
    // Column-major: the last row is elements 3, 7, 11, 15. The spec's node matrices are affine (TRS).
    if ((*matrix)[3] != 0 || (*matrix)[7] != 0 || (*matrix)[11] != 0 || (*matrix)[15] != 1)
      return fail(who + ": matrix is not affine (its last row must be 0, 0, 0, 1)");
    for (const char* trs : {"translation", "rotation", "scale"})
      if (o.contains(trs)) return fail(who + ": has both a matrix and " + trs + " (the spec allows one or the other)");
    return true;
  }

  bool primitive(const json& o, const std::string& who) {
    if (!check(o, who, {{"attributes", Object}, {"indices", Index}, {"material", Index}, {"mode", Index}})) return false;
    const auto attributes = o.find("attributes");
    if (attributes != o.end())
      for (auto it = attributes->begin(); it != attributes->end(); ++it)
        if (!isIndex(it.value())) return fail(who + ".attributes: " + it.key() + " " + it.value().dump() + " is not " + describe(Index));
    return true;
  }

  bool accessor(const json& o, const std::string& who) {
    if (!check(o, who,
               {{"bufferView", Index},
                {"byteOffset", Size},
                {"componentType", Index},
                {"count", Count},
                {"normalized", Boolean},
                {"sparse", Object}}))
      return false;
    const auto type = o.find("componentType");
    if (type != o.end() && (type->get<int64_t>() < 5120 || type->get<int64_t>() > 5126 || type->get<int64_t>() == 5124))
      return fail(who + ": componentType " + type->dump() + " is not a glTF component type (5120-5123, 5125, 5126)");
    // The required properties, named (tinygltf's messages do not say which accessor).
    for (const char* key : {"componentType", "count", "type"})
      if (!o.contains(key)) return fail(who + ": the required property \"" + key + "\" is missing");
    const json& t = o.at("type");
    static const char* const kTypes[] = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
    if (!t.is_string() || std::find(std::begin(kTypes), std::end(kTypes), t.get<std::string>()) == std::end(kTypes)) {
      std::string value = t.dump();
      if (value.size() > 40) value = value.substr(0, 37) + "...";
      return fail(who + ": type " + value + " is not one of SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3, MAT4");
    }
    const auto sparse = o.find("sparse");
    if (sparse == o.end()) return true;
    const std::string sw = who + ".sparse";
    if (!check(*sparse, sw, {{"count", Count32}, {"indices", Object}, {"values", Object}})) return false;
    const auto ind = sparse->find("indices"), val = sparse->find("values");
    return (ind == sparse->end() ||
            check(*ind, sw + ".indices", {{"bufferView", Index}, {"byteOffset", Index}, {"componentType", Index}})) &&
           (val == sparse->end() || check(*val, sw + ".values", {{"bufferView", Index}, {"byteOffset", Index}}));
  }

  bool bufferView(const json& o, const std::string& who) {
    if (!check(o, who, {{"buffer", Index}, {"byteOffset", Size}, {"byteLength", Size}, {"byteStride", Index}, {"target", Index}}))
      return false;
    const auto stride = o.find("byteStride");
    if (stride != o.end() && (stride->get<int64_t>() < 4 || stride->get<int64_t>() > 252 || stride->get<int64_t>() % 4 != 0))
      return fail(who + ": byteStride " + stride->dump() + " is not a multiple of 4 in [4, 252]");
    return true;
  }
};

bool checkCoreProperties(const json& doc, std::string* error) { return CorePropertyCheck(error).run(doc); }

// Every index of the core schema refers to an element that exists (what the glTF validator reports as an
// unresolved reference), with messages that name the object (tinygltf's own, for the few it checks, do not).
// The loader checks the ones the bake reads again where it reads them; the rest
// (materials, textures, skins, cameras, animations, morph targets) the bake never reads, but the baked glTF
// (--gltf) copies them, and a dangling one would make it an invalid file. Run after checkCoreProperties
// (which has checked the types of the indices it knows); here an index that is not an integer in [0, 2^31)
// is an error too. Inside extensions: the texture infos of material extensions, the images of texture
// extensions and KHR_lights_punctual's light (the others are the extensions' own business).
bool checkReferences(const json& doc, std::string* error) {
  auto countOf = [&](const json& parent, const char* array) {
    const auto a = parent.find(array);
    return a != parent.end() && a->is_array() ? a->size() : size_t(0);
  };
  auto isIndex = [](const json& v) { return v.is_number_unsigned() && v.get<uint64_t>() <= uint64_t(INT32_MAX); };
  // v (named `what` in object `who`) is an index into parent[array].
  auto index = [&](const json& v, const std::string& what, const char* array, const std::string& who, const json& parent) {
    std::string value = v.dump();
    if (value.size() > 40) value = value.substr(0, 37) + "...";
    if (!isIndex(v)) {
      *error = who + ": " + what + " " + value + " is not an integer in [0, 2^31)";
      return false;
    }
    const size_t n = countOf(parent, array);
    if (v.get<uint64_t>() < n) return true;
    *error = who + ": " + what + " " + value + " does not exist (" + std::to_string(n) + " " + array + ")";
    return false;
  };
  // o[key], when present, is an index into parent[array] (the document's by default).
  auto ref = [&](const json& o, const char* key, const char* array, const std::string& who, const json* parent = nullptr) {
    if (!o.is_object()) return true;
    const auto it = o.find(key);
    return it == o.end() || index(*it, key, array, who, parent ? *parent : doc);
  };
  // o[key], when present, is an array of indices into the document's array.
  auto refs = [&](const json& o, const char* key, const char* array, const std::string& who) {
    const auto it = o.find(key);
    if (it == o.end()) return true;
    if (!it->is_array()) {
      *error = who + ": " + key + " is not an array";
      return false;
    }
    for (size_t i = 0; i < it->size(); ++i)
      if (!index((*it)[i], std::string(key) + "[" + std::to_string(i) + "]", array, who, doc)) return false;
    return true;
  };
  // fn(o, who) for each element of parent[array] that is an object (checkCoreProperties refused the rest
  // for the arrays it knows).
  auto each = [&](const json& parent, const char* array, const std::string& prefix, auto&& fn) {
    const auto a = parent.find(array);
    if (a == parent.end() || !a->is_array()) return true;
    for (size_t i = 0; i < a->size(); ++i)
      if ((*a)[i].is_object() && !fn((*a)[i], prefix + array + "[" + std::to_string(i) + "]")) return false;
    return true;
  };
  auto textureInfo = [&](const json& o, const char* key, const std::string& who) {
    const auto it = o.find(key);
    return it == o.end() || !it->is_object() || ref(*it, "index", "textures", who + "." + key);
  };
  // o.extensions.NAME, or null.
  auto extension = [](const json& o, const char* name) -> const json* {
    const auto e = o.find("extensions");
    if (e == o.end() || !e->is_object()) return nullptr;
    const auto x = e->find(name);
    return x != e->end() && x->is_object() ? &*x : nullptr;
  };
  // The references of the ratified extensions that hold them: a material extension's texture infos (every
  // KHR_materials_* names them "...Texture"), a texture's image in another format, a node's punctual light.
  auto materialExtensions = [&](const json& o, const std::string& who) {
    const auto e = o.find("extensions");
    if (e == o.end() || !e->is_object()) return true;
    for (auto x = e->begin(); x != e->end(); ++x) {
      if (!x->is_object()) continue;
      for (auto t = x->begin(); t != x->end(); ++t) {
        const std::string& key = t.key();
        if (key.size() > 7 && key.compare(key.size() - 7, 7, "Texture") == 0 &&
            !textureInfo(*x, key.c_str(), who + ".extensions." + x.key()))
          return false;
      }
    }
    return true;
  };
  const json noLights = json::object();
  const json* lights = extension(doc, "KHR_lights_punctual");
  if (!lights) lights = &noLights;
  // Every value of a map of attributes (a primitive's, a morph target's) is an accessor.
  auto accessorMap = [&](const json& map, const std::string& who) {
    for (auto it = map.begin(); it != map.end(); ++it)
      if (!ref(map, it.key().c_str(), "accessors", who)) return false;
    return true;
  };
  return ref(doc, "scene", "scenes", "the document") &&
         each(doc, "scenes", "", [&](const json& o, const std::string& who) { return refs(o, "nodes", "nodes", who); }) &&
         each(doc, "nodes", "",
              [&](const json& o, const std::string& who) {
                const json* light = extension(o, "KHR_lights_punctual");
                return ref(o, "mesh", "meshes", who) && ref(o, "camera", "cameras", who) && ref(o, "skin", "skins", who) &&
                       refs(o, "children", "nodes", who) &&
                       (!light || ref(*light, "light", "lights", who + ".extensions.KHR_lights_punctual", lights));
              }) &&
         each(doc, "meshes", "",
              [&](const json& mesh, const std::string& mwho) {
                return each(mesh, "primitives", mwho + ".", [&](const json& o, const std::string& who) {
                  const auto attributes = o.find("attributes");
                  return ref(o, "indices", "accessors", who) &&
                         (attributes == o.end() || !attributes->is_object() || accessorMap(*attributes, who + ".attributes")) &&
                         ref(o, "material", "materials", who) &&
                         each(o, "targets", who + ".", [&](const json& t, const std::string& twho) { return accessorMap(t, twho); });
                });
              }) &&
         each(doc, "accessors", "",
              [&](const json& o, const std::string& who) {
                const auto sparse = o.find("sparse");
                const bool sparseOk =
                    sparse == o.end() || !sparse->is_object() ||
                    ((!sparse->contains("indices") || ref((*sparse)["indices"], "bufferView", "bufferViews", who + ".sparse.indices")) &&
                     (!sparse->contains("values") || ref((*sparse)["values"], "bufferView", "bufferViews", who + ".sparse.values")));
                return ref(o, "bufferView", "bufferViews", who) && sparseOk;
              }) &&
         each(doc, "bufferViews", "", [&](const json& o, const std::string& who) { return ref(o, "buffer", "buffers", who); }) &&
         each(doc, "materials", "",
              [&](const json& o, const std::string& who) {
                const auto pbr = o.find("pbrMetallicRoughness");
                return (pbr == o.end() || !pbr->is_object() ||
                        (textureInfo(*pbr, "baseColorTexture", who + ".pbrMetallicRoughness") &&
                         textureInfo(*pbr, "metallicRoughnessTexture", who + ".pbrMetallicRoughness"))) &&
                       textureInfo(o, "normalTexture", who) && textureInfo(o, "occlusionTexture", who) &&
                       textureInfo(o, "emissiveTexture", who) && materialExtensions(o, who);
              }) &&
         each(doc, "textures", "",
              [&](const json& o, const std::string& who) {
                if (!ref(o, "sampler", "samplers", who) || !ref(o, "source", "images", who)) return false;
                for (const char* name : {"KHR_texture_basisu", "EXT_texture_webp", "EXT_texture_avif", "MSFT_texture_dds"}) {
                  const json* x = extension(o, name);
                  if (x && !ref(*x, "source", "images", who + ".extensions." + name)) return false;
                }
                return true;
              }) &&
         each(doc, "images", "", [&](const json& o, const std::string& who) { return ref(o, "bufferView", "bufferViews", who); }) &&
         each(doc, "skins", "",
              [&](const json& o, const std::string& who) {
                return ref(o, "inverseBindMatrices", "accessors", who) && ref(o, "skeleton", "nodes", who) &&
                       refs(o, "joints", "nodes", who);
              }) &&
         each(doc, "animations", "", [&](const json& anim, const std::string& awho) {
           return each(anim, "channels", awho + ".",
                       [&](const json& o, const std::string& who) {
                         const auto target = o.find("target");
                         return ref(o, "sampler", "samplers", who, &anim) &&
                                (target == o.end() || ref(*target, "node", "nodes", who + ".target"));
                       }) &&
                  each(anim, "samplers", awho + ".", [&](const json& o, const std::string& who) {
                    return ref(o, "input", "accessors", who) && ref(o, "output", "accessors", who);
                  });
         });
}

// tinygltf 2.7 stores extension integers as `int`, silently truncating larger values. The integer
// properties of the extensions the loader reads are therefore checked here, on the exact JSON numbers.
bool checkExtensionIntegers(const json& doc, std::string* error) {
  auto check = [&](const json& o, const std::string& who, std::initializer_list<const char*> keys) {
    if (!o.is_object()) return true;
    for (const char* k : keys) {
      const auto it = o.find(k);
      if (it == o.end()) continue;
      if (!it->is_number_integer() || it->get<int64_t>() < 0 || it->get<int64_t>() > INT32_MAX ||
          (it->is_number_unsigned() && it->get<uint64_t>() > uint64_t(INT32_MAX))) {
        *error = who + ": " + k + " " + it->dump() + " is not an integer in [0, 2^31)";
        return false;
      }
    }
    return true;
  };
  auto ext = [](const json& o, const char* name) -> const json* {
    if (!o.is_object()) return nullptr;
    const auto e = o.find("extensions");
    if (e == o.end() || !e->is_object()) return nullptr;
    const auto x = e->find(name);
    return x == e->end() ? nullptr : &*x;
  };
  auto each = [&](const char* array, auto&& fn) {
    const auto a = doc.find(array);
    if (a == doc.end() || !a->is_array()) return true;
    for (size_t i = 0; i < a->size(); ++i)
      if (!fn((*a)[i], std::string(array) + "[" + std::to_string(i) + "]")) return false;
    return true;
  };
  return each("bufferViews",
              [&](const json& v, const std::string& who) {
                const json* e = ext(v, "EXT_meshopt_compression");
                return !e || check(*e, who + ".extensions.EXT_meshopt_compression",
                                   {"buffer", "byteOffset", "byteLength", "byteStride", "count"});
              }) &&
         each("nodes",
              [&](const json& n, const std::string& who) {
                const json* e = ext(n, "EXT_mesh_gpu_instancing");
                return !e || !e->is_object() || !e->contains("attributes") ||
                       check((*e)["attributes"], who + ".extensions.EXT_mesh_gpu_instancing.attributes",
                             {"TRANSLATION", "ROTATION", "SCALE"});
              }) &&
         each("meshes", [&](const json& m, const std::string& who) {
           if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array()) return true;
           for (size_t p = 0; p < m["primitives"].size(); ++p) {
             const json* e = ext(m["primitives"][p], "KHR_draco_mesh_compression");
             const std::string w = who + ".primitives[" + std::to_string(p) + "].extensions.KHR_draco_mesh_compression";
             if (!e) continue;
             if (!check(*e, w, {"bufferView"})) return false;
             if (e->is_object() && e->contains("attributes") && !check((*e)["attributes"], w + ".attributes", {"POSITION", "NORMAL"}))
               return false;
           }
           return true;
         });
}

// The EXT_meshopt_compression object of each bufferView that has one (run after checkExtensionIntegers, which
// has checked its integers), with the first problem in the order the decoder reads it (it is said only when
// the view is decoded: a view nothing reads may be broken).
void readMeshoptViews(const json& doc, PrepassResult* result) {
  const auto views = doc.find("bufferViews");
  if (views == doc.end() || !views->is_array()) return;
  for (size_t v = 0; v < views->size(); ++v) {
    const auto ext = (*views)[v].find("extensions");  // (end() for a view that is not an object)
    if (ext == (*views)[v].end() || !ext->is_object() || !ext->contains("EXT_meshopt_compression")) continue;
    const json& e = (*ext)["EXT_meshopt_compression"];
    MeshoptView& mv = result->meshoptViews[int(v)];
    if (!e.is_object()) {
      mv.problem = "is not an object";
      continue;
    }
    const struct {
      const char* key;
      uint64_t* value;
      bool required;
    } integers[] = {{"buffer", &mv.buffer, true},
                    {"byteOffset", &mv.byteOffset, false},
                    {"byteLength", &mv.byteLength, true},
                    {"byteStride", &mv.byteStride, true},
                    {"count", &mv.count, true}};
    for (const auto& p : integers) {
      const auto it = e.find(p.key);
      if (it == e.end() && p.required && mv.problem.empty()) mv.problem = std::string("extension property \"") + p.key + "\" is missing";
      if (it == e.end()) continue;
      if (it->is_number_unsigned())
        *p.value = it->get<uint64_t>();
      else if (mv.problem.empty())
        mv.problem = std::string("extension property \"") + p.key + "\" is not a non-negative integer";
    }
    for (const auto& p : {std::make_pair("mode", &mv.mode), std::make_pair("filter", &mv.filter)}) {
      const auto it = e.find(p.first);
      if (it == e.end()) continue;
      if (it->is_string())
        *p.second = it->get<std::string>();
      else if (mv.problem.empty())
        mv.problem = std::string("extension property \"") + p.first + "\" is not a string";
    }
  }
}

}  // namespace

bool knownExtension(const std::string& name) {
  static const char* const kKnown[] = {"KHR_mesh_quantization",
                                       "KHR_texture_transform",
                                       "KHR_texture_basisu",
                                       "EXT_texture_webp",
                                       "KHR_materials_",
                                       "KHR_lights_punctual",
                                       "KHR_xmp",
                                       "EXT_lights_image_based",
                                       "KHR_animation_pointer",
                                       "KHR_draco_mesh_compression",
                                       "EXT_meshopt_compression",
                                       "EXT_mesh_gpu_instancing",
                                       "PRTBAKE_lightmap",
                                       "PRTBAKE_irradiance_lightmap"};
  for (const char* k : kKnown)
    if (name.rfind(k, 0) == 0) return true;
  return false;
}

size_t jsonNesting(const char* text, size_t size, size_t stopAbove) {
  size_t depth = 0, deepest = 0;
  bool inString = false;
  for (size_t i = 0; i < size; ++i) {
    const char c = text[i];
    if (inString) {
      if (c == '\\')
        ++i;  // the escaped character cannot end the string
      else if (c == '"')
        inString = false;
    } else if (c == '"') {
      inString = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > stopAbove) return deepest;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

bool prepass(std::string* data, bool binary, const UriBase& uris, uint64_t maxBufferBytes, PrepassResult* result, std::string* error,
             json* document) {
  *result = PrepassResult();
  // .glb (glTF 2.0 spec, 4.4 "Binary glTF Layout"): 12-byte header, then chunks of (uint32 length,
  // uint32 type, data), the first of type JSON. The caller has checked the header's magic, version and length.
  size_t jsonBegin = 0, jsonLength = data->size();
  int64_t binLength = -1;  // the .glb's BIN chunk, if it has one
  if (binary) {
    GlbChunks chunks;
    if (!glbChunks(*data, &chunks, error)) return false;
    jsonBegin = chunks.jsonBegin;
    jsonLength = chunks.jsonLength;
    binLength = chunks.binLength;
  }
  json doc;
  // tinygltf parses JSON values (extras, extensions) recursively, so a deeply nested document would overflow
  // the stack there: the nesting is bounded here first, by a scan of the text (nlohmann's parser itself is
  // not recursive, but with a callback it is quadratic in the length of an array of objects).
  if (jsonNesting(data->data() + jsonBegin, jsonLength, size_t(kMaxJsonDepth)) > size_t(kMaxJsonDepth)) {
    *error = "malformed glTF: the JSON is nested more than " + std::to_string(kMaxJsonDepth) + " levels deep";
    return false;
  }
  try {
    doc = json::parse(data->begin() + std::ptrdiff_t(jsonBegin), data->begin() + std::ptrdiff_t(jsonBegin + jsonLength));
  } catch (const json::exception& e) {
    std::string what = e.what();
    const size_t close = what.find("] ");
    if (what.rfind("[json.exception", 0) == 0 && close != std::string::npos) what = what.substr(close + 2);
    // The parser quotes the bytes it stopped at, which may be any bytes: shown as \xNN unless printable ASCII.
    std::string shown;
    for (unsigned char c : what) {
      if (c >= 0x20 && c < 0x7f) {
        shown += char(c);
      } else {
        char hex[8];
        std::snprintf(hex, sizeof hex, "\\x%02X", c);
        shown += hex;
      }
    }
    *error = "malformed JSON: " + shown;
    return false;
  }
  if (!doc.is_object()) {
    *error = "malformed glTF: the JSON document is not an object";
    return false;
  }
  if (!checkCoreProperties(doc, error) || !checkReferences(doc, error) ||
      !checkExternalBuffers(doc, binary, binLength, uris, maxBufferBytes, result, error) || !checkExtensionIntegers(doc, error))
    return false;
  readMeshoptViews(doc, result);
  if (document) *document = doc;  // as the file has it: the rewrites below are for tinygltf only
  const bool rewritten = rewrite(doc, binary, result);
  const bool escaped = escapePlus(doc);
  if (!rewritten && !escaped) return true;
  std::string text = doc.dump();
  if (!binary) {
    *data = std::move(text);
    return true;
  }
  while (text.size() % 4) text.push_back(' ');  // chunk data is padded to 4 bytes with spaces
  std::string out = data->substr(0, 8);
  const size_t rest = 20 + jsonLength;
  const uint64_t total = 12 + 8 + uint64_t(text.size()) + (data->size() - rest);
  if (total > 0xffffffffull) {
    *error = ".glb is too large after rewriting its JSON chunk";
    return false;
  }
  appendU32(out, uint32_t(total));
  appendU32(out, uint32_t(text.size()));
  appendU32(out, 0x4E4F534Au);
  out += text;
  out.append(*data, rest, std::string::npos);
  *data = std::move(out);
  return true;
}

}  // namespace gltfdecode
}  // namespace prt
