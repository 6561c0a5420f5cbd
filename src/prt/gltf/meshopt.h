// meshopt.h - EXT_meshopt_compression: bufferViews decoded with meshoptimizer (meshopt.cpp, the only file
// that includes it). Used by the loader and the baked glTF writer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace prt {
namespace gltfdecode {

// Decodes one EXT_meshopt_compression bufferView: `count` elements of `stride` bytes with mode
// "ATTRIBUTES", "TRIANGLES" or "INDICES" and filter "NONE", "OCTAHEDRAL", "QUATERNION" or "EXPONENTIAL".
// The caller bounds count * stride. *out gets count * stride bytes.
bool decodeMeshopt(const unsigned char* data, size_t size, uint64_t count, uint64_t stride, const std::string& mode,
                   const std::string& filter, std::vector<unsigned char>* out, std::string* error);

}  // namespace gltfdecode
}  // namespace prt
