// meshopt.cpp - see meshopt.h. The only file that includes meshoptimizer.
#include "prt/gltf/meshopt.h"

#include <meshoptimizer.h>

#include <cstring>

namespace prt {
namespace gltfdecode {

bool decodeMeshopt(const unsigned char* data, size_t size, uint64_t count, uint64_t stride, const std::string& mode,
                   const std::string& filter, std::vector<unsigned char>* out, std::string* error) {
  // EXT_meshopt_compression (github.com/KhronosGroup/glTF/tree/main/extensions/2.0/Vendor/EXT_meshopt_compression):
  // ATTRIBUTES: byteStride a multiple of 4, at most 256; TRIANGLES: count a multiple of 3, stride 2 or 4;
  // INDICES: stride 2 or 4. Filters only with ATTRIBUTES: OCTAHEDRAL stride 4 or 8, QUATERNION stride 8,
  // EXPONENTIAL a multiple of 4.
  out->clear();
  int rc = 0;
  if (mode == "ATTRIBUTES") {
    if (stride == 0 || stride % 4 != 0 || stride > 256) {
      *error = "byteStride " + std::to_string(stride) + " is not a multiple of 4 in [4, 256] (mode ATTRIBUTES)";
      return false;
    }
    if (filter == "OCTAHEDRAL" && stride != 4 && stride != 8) {
      *error = "filter OCTAHEDRAL needs byteStride 4 or 8, not " + std::to_string(stride);
      return false;
    }
    if (filter == "QUATERNION" && stride != 8) {
      *error = "filter QUATERNION needs byteStride 8, not " + std::to_string(stride);
      return false;
    }
    if (filter != "NONE" && filter != "OCTAHEDRAL" && filter != "QUATERNION" && filter != "EXPONENTIAL") {
      *error = "unknown filter " + filter;
      return false;
    }
    out->resize(size_t(count * stride));
    rc = meshopt_decodeVertexBuffer(out->data(), size_t(count), size_t(stride), data, size);
    if (rc == 0 && count > 0) {
      if (filter == "OCTAHEDRAL") meshopt_decodeFilterOct(out->data(), size_t(count), size_t(stride));
      if (filter == "QUATERNION") meshopt_decodeFilterQuat(out->data(), size_t(count), size_t(stride));
      if (filter == "EXPONENTIAL") meshopt_decodeFilterExp(out->data(), size_t(count), size_t(stride));
    }
  } else if (mode == "TRIANGLES" || mode == "INDICES") {
    if (stride != 2 && stride != 4) {
      *error = "byteStride " + std::to_string(stride) + " is not 2 or 4 (mode " + mode + ")";
      return false;
    }
    if (filter != "NONE") {
      *error = "filter " + filter + " is not allowed with mode " + mode;
      return false;
    }
    if (mode == "TRIANGLES" && count % 3 != 0) {
      *error = "count " + std::to_string(count) + " is not a multiple of 3 (mode TRIANGLES)";
      return false;
    }
    out->resize(size_t(count * stride));
    rc = mode == "TRIANGLES" ? meshopt_decodeIndexBuffer(out->data(), size_t(count), size_t(stride), data, size)
                             : meshopt_decodeIndexSequence(out->data(), size_t(count), size_t(stride), data, size);
  } else {
    *error = "unknown mode " + mode;
    return false;
  }
  if (rc != 0) {
    *error = "meshopt decoding failed (the compressed data is malformed, code " + std::to_string(rc) + ")";
    out->clear();
    return false;
  }
  return true;
}

}  // namespace gltfdecode
}  // namespace prt
