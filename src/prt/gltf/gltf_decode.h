// gltf_decode.h - the parts of glTF loading that tinygltf 2.7 does not do, for gltf_loader.cpp only:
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
//  * KHR_draco_mesh_compression decoding with Draco (libdraco), and
//  * EXT_meshopt_compression bufferView decoding with meshoptimizer (codec and filters).
// No tinygltf types appear here. files/gltf_baked.cpp uses the decoders too, to write compressed inputs uncompressed.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace prt {
namespace gltfdecode {

struct PrepassResult {
  std::set<int> fallbackBuffers;                     // buffers replaced by a 1-byte placeholder
  std::map<std::pair<int, int>, int> detachedIndices;  // (mesh, primitive) -> its removed "indices" accessor
  std::vector<std::string> files;        // the real paths of the external buffer and (existing) image files
  std::set<std::string> bufferFiles;     // those of the buffers: all that tinygltf may read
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
bool prepass(std::string* data, bool binary, const UriBase& uris, uint64_t maxBufferBytes, PrepassResult* result,
             std::string* error);

struct DracoMesh {
  std::vector<float> positions;  // 3 per point
  std::vector<float> normals;    // 3 per point, or empty when the primitive has no Draco NORMAL
  std::vector<uint32_t> indices;  // 3 per face, each < points
  size_t points = 0;
};

// What a Draco mesh may declare, checked on the counts at the start of its connectivity before the library
// decodes anything (a few kilobytes of edgebreaker symbols can declare tens of millions of faces), and on
// the decoded mesh. Draco bitstreams 2.0, 2.1 and 2.2 (KHR_draco_mesh_compression is based on 2.2; older
// exporters wrote 2.0 and 2.1), each with its own layout of the counts.
struct DracoLimits {
  uint64_t maxElements = UINT64_MAX;  // vertices, and indices (3 per face)
  uint64_t points = UINT64_MAX;       // at most this many vertices (the POSITION accessor's count)
  uint64_t indices = UINT64_MAX;      // when set, exactly this many indices (the indices accessor's count)
  uint64_t maxBytes = UINT64_MAX;     // points x 24 + indices x 4 (what the loader makes of them), and every
                                      // attribute the library decodes, twice (its portable copy)
};

// Decodes a Draco mesh from bytes. positionId / normalId are the Draco attribute unique ids of the
// extension's "attributes" (normalId < 0: none).
bool decodeDraco(const unsigned char* data, size_t size, int positionId, int normalId, const DracoLimits& limits,
                 DracoMesh* out, std::string* error);

// One attribute of a Draco mesh as a glTF accessor wants it: `components` values of glTF componentType
// `componentType` (5120..5126) per point, converted by Draco (an integer attribute marked normalized is
// scaled to [0, 1] / [-1, 1] when a float is asked for).
struct DracoAttributeRequest {
  int uniqueId = -1;
  int componentType = 5126;
  int components = 3;
  bool normalized = false;  // the accessor's "normalized"
};

// Decodes every requested attribute (tightly packed bytes, points * components * component size each, in
// *attributes in request order) and the triangle indices of a Draco mesh. Used by the baked glTF writer.
bool decodeDracoAttributes(const unsigned char* data, size_t size, const std::vector<DracoAttributeRequest>& requests,
                           uint64_t maxElements, std::vector<std::vector<unsigned char>>* attributes,
                           std::vector<uint32_t>* indices, size_t* points, std::string* error);

// The extensions prtbake implements (KHR_mesh_quantization, KHR_draco_mesh_compression,
// EXT_meshopt_compression, EXT_mesh_gpu_instancing) or accepts as not concerning a visibility bake (shading,
// textures, lights, metadata: KHR_materials_*, KHR_texture_transform, KHR_texture_basisu, EXT_texture_webp,
// KHR_lights_punctual, KHR_xmp*, EXT_lights_image_based, KHR_animation_pointer), by name or name prefix.
// None of them references accessors or bufferViews other than where the core and the implemented ones do
// (the loader requires no other; the baked glTF writer reuses a previous transfer only with these).
bool knownExtension(const std::string& name);

// Decodes one EXT_meshopt_compression bufferView: `count` elements of `stride` bytes with mode
// "ATTRIBUTES", "TRIANGLES" or "INDICES" and filter "NONE", "OCTAHEDRAL", "QUATERNION" or "EXPONENTIAL".
// The caller bounds count * stride. *out gets count * stride bytes.
bool decodeMeshopt(const unsigned char* data, size_t size, uint64_t count, uint64_t stride, const std::string& mode,
                   const std::string& filter, std::vector<unsigned char>* out, std::string* error);

}  // namespace gltfdecode
}  // namespace prt
