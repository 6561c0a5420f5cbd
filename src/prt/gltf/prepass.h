// prepass.h - the parts of glTF loading that tinygltf 2.7 does not do (with draco.h and meshopt.h), for the loader:
//
//  * a JSON pre-pass over the .gltf text or the .glb's JSON chunk (nlohmann-json), run before tinygltf
//    parses the document, that rewrites the two constructs stock tinygltf rejects although the spec and its
//    extensions allow them:
//      - an EXT_meshopt_compression fallback buffer ("extensions": {"EXT_meshopt_compression":
//        {"fallback": true}}) without a "uri": it has a byteLength but no data. It is replaced by a 1-byte
//        data: URI buffer and remembered; the bufferViews that point into it are decoded from their
//        compressed source instead, and any other use of it is an error.
//      - a primitive whose "indices" accessor has no bufferView (KHR_draco_mesh_compression does this; the
//        core spec allows it too, meaning all-zero indices): tinygltf refuses it, so "indices" is removed
//        from the primitive and remembered here;
//  * the checks of the exact JSON before tinygltf reads it leniently (types and ranges of the core properties,
//    references, the .glb's chunks, buffer and image files under the asset root, data: URIs).
// Draco and meshopt decoding are in draco.h and meshopt.h. No tinygltf types appear here.
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "prt/gltf/meshopt.h"

namespace prt {
namespace gltfdecode {

struct PrepassResult {
  std::set<int> fallbackBuffers;                       // buffers replaced by a 1-byte placeholder
  std::map<std::pair<int, int>, int> detachedIndices;  // (mesh, primitive) -> its removed "indices" accessor
  std::vector<std::string> files;                      // the real paths of the external buffer and (existing) image files
  std::set<std::string> bufferFiles;                   // those of the buffers: all that tinygltf may read
  std::map<int, std::string> imageFiles;               // images[i] with a file URI: its path (accepted, maybe missing)
  std::map<int, std::string> imageDataUris;            // images[i] with a data: URI: the URI
  std::map<int, MeshoptView> meshoptViews;             // bufferViews[i] with EXT_meshopt_compression: its object
};

// Where a glTF's relative URIs resolve (asset_uri.h): the folder of the glTF file, and the real path of
// the asset root its files must lie in.
struct UriBase {
  std::string baseDir;
  std::string realRoot;
};

// JSON nested deeper than this is refused (tinygltf parses extras recursively; real files nest about 10).
constexpr int kMaxJsonDepth = 128;
// The deepest nesting of arrays and objects in JSON text (brackets inside strings do not count), found in
// one pass; the scan stops once it is over stopAbove. Text that is not JSON gives some number: the parser
// refuses it afterwards.
size_t jsonNesting(const char* text, size_t size, size_t stopAbove);

// Runs the pre-pass over the whole file `data` (a .glb if binary, else JSON text), rewriting it in place
// when needed. Returns false with *error (without the file name) when the JSON cannot be parsed or nests
// deeper than kMaxJsonDepth, the .glb's chunk layout is broken, a core property the loader reads has the
// wrong type or range (tinygltf would skip or truncate it), a buffer or image URI breaks the asset root rule
// (asset_uri.h: a scheme, an absolute path, a file outside uris.realRoot), an external buffer file is missing, not a regular file, not its byteLength or larger than maxBufferBytes, the buffers together hold
// more than maxBufferBytes, a buffer other than a .glb's first has no uri (and is no meshopt fallback), a buffer's data: URI
// is not base64 of byteLength bytes, or an existing image file is not a regular file or is over the limit.
// File URIs are percent-decoded as RFC 3986 says ('+' is itself; it is escaped for tinygltf).
// With `document`, a copy of the parsed JSON as the file has it (before the rewrites for tinygltf) goes there:
// what the baked glTF writer edits (document.h), so that it does not parse the file again.
bool prepass(std::string* data, bool binary, const UriBase& uris, uint64_t maxBufferBytes, PrepassResult* result, std::string* error,
             nlohmann::json* document = nullptr);

// The extensions prtbake implements (KHR_mesh_quantization, KHR_draco_mesh_compression,
// EXT_meshopt_compression, EXT_mesh_gpu_instancing) or accepts as not concerning a visibility bake (shading,
// textures, lights, metadata: KHR_materials_*, KHR_texture_transform, KHR_texture_basisu, EXT_texture_webp,
// KHR_lights_punctual, KHR_xmp*, EXT_lights_image_based, KHR_animation_pointer), by name or name prefix.
// None of them references accessors or bufferViews other than where the core and the implemented ones do
// (the loader requires no other; the baked glTF writer reuses a previous transfer only with these).
bool knownExtension(const std::string& name);

}  // namespace gltfdecode
}  // namespace prt
