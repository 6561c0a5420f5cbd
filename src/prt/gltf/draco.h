// draco.h - KHR_draco_mesh_compression: Draco meshes decoded with libdraco (draco.cpp, the only file that
// includes it), their declared counts checked against the loader's limits before anything is decoded. Used by
// the loader (positions, normals, indices) and the baked glTF writer (every attribute, to write them plain).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace prt {
namespace gltfdecode {

struct DracoMesh {
  std::vector<float> positions;   // 3 per point
  std::vector<float> normals;     // 3 per point, or empty when the primitive has no Draco NORMAL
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
bool decodeDraco(const unsigned char* data, size_t size, int positionId, int normalId, const DracoLimits& limits, DracoMesh* out,
                 std::string* error);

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
bool decodeDracoAttributes(const unsigned char* data, size_t size, const std::vector<DracoAttributeRequest>& requests, uint64_t maxElements,
                           std::vector<std::vector<unsigned char>>* attributes, std::vector<uint32_t>* indices, size_t* points,
                           std::string* error);

}  // namespace gltfdecode
}  // namespace prt
