// meshopt.h - EXT_meshopt_compression: bufferViews decoded with meshoptimizer (meshopt.cpp, the only file
// that includes it). Called by LoadedDocument::meshoptView (document.h), for the loader and the baked glTF writer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace prt {
namespace gltfdecode {

// One bufferView's EXT_meshopt_compression object as the file gives it, read from the JSON by the pre-pass
// (prepass.h, which has checked that its integers are in [0, 2^31)).
struct MeshoptView {
  uint64_t buffer = 0, byteOffset = 0, byteLength = 0, byteStride = 0, count = 0;
  std::string mode, filter = "NONE";
  std::string problem;  // not empty: the object is malformed ("is not an object", a property missing), said when it is decoded
};

// Decodes one EXT_meshopt_compression bufferView: `count` elements of `stride` bytes with mode
// "ATTRIBUTES", "TRIANGLES" or "INDICES" and filter "NONE", "OCTAHEDRAL", "QUATERNION" or "EXPONENTIAL".
// The caller bounds count * stride. *out gets count * stride bytes.
bool decodeMeshopt(const unsigned char* data, size_t size, uint64_t count, uint64_t stride, const std::string& mode,
                   const std::string& filter, std::vector<unsigned char>* out, std::string* error);

}  // namespace gltfdecode
}  // namespace prt
