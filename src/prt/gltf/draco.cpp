// draco.cpp - see draco.h. The only file that includes Draco.
#include "prt/gltf/draco.h"

#include <draco/compression/decode.h>
#include <draco/compression/mesh/mesh_edgebreaker_decoder.h>
#include <draco/compression/mesh/mesh_sequential_decoder.h>

#include <algorithm>
#include <cstring>
#include <memory>

namespace prt {
namespace gltfdecode {

namespace {

// An unsigned LEB128 varint of at most 32 bits (Draco's varUI32).
bool readVarint32(draco::DecoderBuffer* b, uint32_t* out) {
  uint64_t v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    uint8_t byte;
    if (!b->Decode(&byte)) return false;
    v |= uint64_t(byte & 0x7f) << shift;
    if (!(byte & 0x80)) {
      if (v > 0xffffffffull) return false;
      *out = uint32_t(v);
      return true;
    }
  }
  return false;
}

// x * y + z, or UINT64_MAX where that does not fit.
uint64_t saturatingMulAdd(uint64_t x, uint64_t y, uint64_t z) {
  if (y != 0 && x > (UINT64_MAX - z) / y) return UINT64_MAX;
  return x * y + z;
}

// A Draco mesh decoder that checks the counts its stream declares before the library decodes (and allocates
// for) them: a few kilobytes of edgebreaker symbols can declare tens of millions of faces. The counts open
// the connectivity section, in a layout that depends on the bitstream version (the Draco bitstream spec 2.2,
// and for 2.0 and 2.1 the library's backwards-compatible decoders, which read them so):
//   sequential   2.2: varUI32 num_faces, varUI32 num_points; 2.0, 2.1: uint32 num_faces, uint32 num_points;
//   edgebreaker  2.2: varUI32 num_encoded_vertices, varUI32 num_faces;
//                2.0, 2.1: varUI32 num_new_vertices, then the same two.
// (Points may exceed the encoded vertices where attribute seams split them, up to 3 per face.)
template <class Base>
class CheckedDecoder : public Base {
 public:
  CheckedDecoder(bool sequential, int minor, const DracoLimits& limits, std::string* problem)
      : sequential_(sequential), minor_(minor), limits_(limits), problem_(problem) {}

 protected:
  bool DecodeConnectivity() override {
    draco::DecoderBuffer peek = *this->buffer();  // a copy: the library goes on from the original
    uint32_t a = 0, b = 0, newVertices = 0;
    const bool counted = sequential_ && minor_ < 2 ? peek.Decode(&a) && peek.Decode(&b)  // little-endian uint32
                         : !sequential_ && minor_ < 2
                             ? readVarint32(&peek, &newVertices) && readVarint32(&peek, &a) && readVarint32(&peek, &b)
                             : readVarint32(&peek, &a) && readVarint32(&peek, &b);
    if (!counted) {
      *problem_ = "the Draco connectivity header is truncated";
      return false;
    }
    const uint64_t faces = sequential_ ? a : b, vertices = sequential_ ? b : a, indices = 3 * faces;
    const std::string counts = std::to_string(vertices) + " vertices and " + std::to_string(faces) + " faces";
    // The points the loader will hold: its POSITION accessor's count when given (no fewer than the vertices).
    const uint64_t points = limits_.points == UINT64_MAX ? vertices : limits_.points;
    if (vertices > limits_.maxElements || indices > limits_.maxElements || points > limits_.maxElements)
      *problem_ = "the Draco mesh declares " + counts + ", over the limit of " + std::to_string(limits_.maxElements) + " elements";
    else if (vertices > limits_.points)
      *problem_ =
          "the Draco mesh declares " + counts + ", more vertices than the " + std::to_string(limits_.points) + " of its POSITION accessor";
    else if (limits_.indices != UINT64_MAX && indices != limits_.indices)
      *problem_ = "the Draco mesh declares " + counts + " (" + std::to_string(indices) + " indices), its indices accessor " +
                  std::to_string(limits_.indices);
    else if (const uint64_t need = saturatingMulAdd(points, 24, indices * 4); need > limits_.maxBytes)
      *problem_ = "the Draco mesh declares " + counts + ": " + std::to_string(points) + " points and " + std::to_string(indices) +
                  " indices take " + std::to_string(need) + " bytes, over the " + std::to_string(limits_.maxBytes) +
                  " left of the limit on data decoded from the file";
    if (!problem_->empty()) return false;
    return Base::DecodeConnectivity();
  }

  // Then the library decodes every attribute of the stream (not only those the loader reads), each of up to
  // 255 components per point, keeping a portable (quantized) copy beside it: checked before any is allocated.
  bool DecodeAllAttributes() override {
    const draco::PointCloud* pc = this->point_cloud();
    uint64_t bytes = 0;
    for (int32_t i = 0; i < pc->num_attributes(); ++i) {
      const draco::PointAttribute* att = pc->attribute(i);
      bytes = saturatingMulAdd(uint64_t(pc->num_points()),
                               2 * uint64_t(att->num_components()) * uint64_t(draco::DataTypeLength(att->data_type())), bytes);
    }
    if (bytes > limits_.maxBytes) {
      *problem_ = "the Draco mesh's " + std::to_string(pc->num_attributes()) + " attributes of " + std::to_string(pc->num_points()) +
                  " points take " + std::to_string(bytes) + " bytes to decode, over the " + std::to_string(limits_.maxBytes) +
                  " left of the limit on data decoded from the file";
      return false;
    }
    return Base::DecodeAllAttributes();
  }

 private:
  bool sequential_;
  int minor_;  // the bitstream's minor version (major 2)
  DracoLimits limits_;
  std::string* problem_;
};

bool decodeDracoMesh(const unsigned char* data, size_t size, const DracoLimits& limits, std::unique_ptr<draco::Mesh>* out,
                     std::string* error) {
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(data), size);
  draco::DracoHeader header;
  {
    draco::DecoderBuffer head = buffer;
    const draco::Status st = draco::PointCloudDecoder::DecodeHeader(&head, &header);
    if (!st.ok()) {
      *error = "not Draco data: " + st.error_msg_string();
      return false;
    }
  }
  if (header.encoder_type != draco::TRIANGULAR_MESH) {
    *error = "the Draco data is not a triangle mesh";
    return false;
  }
  // KHR_draco_mesh_compression is based on bitstream 2.2; exporters of 2017-2018 wrote 2.0 and 2.1, which the
  // library still decodes. 1.x predates the extension.
  if (header.version_major != 2 || header.version_minor > 2) {
    *error = "Draco bitstream version " + std::to_string(header.version_major) + "." + std::to_string(header.version_minor) +
             " (2.0, 2.1 and 2.2 are read; KHR_draco_mesh_compression is Draco bitstream 2.2)";
    return false;
  }
  std::string problem;
  std::unique_ptr<draco::MeshDecoder> decoder;
  if (header.encoder_method == draco::MESH_SEQUENTIAL_ENCODING)
    decoder = std::make_unique<CheckedDecoder<draco::MeshSequentialDecoder>>(true, header.version_minor, limits, &problem);
  else if (header.encoder_method == draco::MESH_EDGEBREAKER_ENCODING)
    decoder = std::make_unique<CheckedDecoder<draco::MeshEdgebreakerDecoder>>(false, header.version_minor, limits, &problem);
  else {
    *error = "unknown Draco mesh encoding method " + std::to_string(header.encoder_method);
    return false;
  }
  auto mesh = std::make_unique<draco::Mesh>();
  const draco::DecoderOptions options;
  const draco::Status st = decoder->Decode(options, &buffer, mesh.get());
  if (!problem.empty()) {
    *error = problem;
    return false;
  }
  if (!st.ok()) {
    *error = "Draco decoding failed: " + st.error_msg_string();
    return false;
  }
  const uint64_t points = mesh->num_points(), faces = mesh->num_faces();
  if (points > limits.maxElements || faces * 3 > limits.maxElements) {
    *error = "the Draco mesh has " + std::to_string(points) + " points and " + std::to_string(faces) + " faces, over the limit of " +
             std::to_string(limits.maxElements) + " elements";
    return false;
  }
  *out = std::move(mesh);
  return true;
}

template <typename T>
bool convertAttribute(const draco::PointAttribute& att, uint32_t points, int comps, std::vector<unsigned char>* dst) {
  dst->assign(size_t(points) * size_t(comps) * sizeof(T), 0);
  std::vector<T> value(static_cast<size_t>(comps));
  for (uint32_t i = 0; i < points; ++i) {
    const draco::AttributeValueIndex v = att.mapped_index(draco::PointIndex(i));
    if (v.value() >= att.size() || !att.ConvertValue<T>(v, int8_t(comps), value.data())) return false;
    std::memcpy(dst->data() + size_t(i) * size_t(comps) * sizeof(T), value.data(), size_t(comps) * sizeof(T));
  }
  return true;
}

}  // namespace

bool decodeDraco(const unsigned char* data, size_t size, int positionId, int normalId, const DracoLimits& limits, DracoMesh* out,
                 std::string* error) {
  *out = DracoMesh();
  std::unique_ptr<draco::Mesh> mesh;
  if (!decodeDracoMesh(data, size, limits, &mesh, error)) return false;
  const uint64_t points = mesh->num_points(), faces = mesh->num_faces();
  auto readAttribute = [&](int id, const char* name, std::vector<float>* dst) {
    const draco::PointAttribute* att = mesh->GetAttributeByUniqueId(uint32_t(id));
    if (!att) {
      *error = std::string("the Draco mesh has no attribute with id ") + std::to_string(id) + " (" + name + ")";
      return false;
    }
    if (att->num_components() != 3) {
      *error = std::string("the Draco ") + name + " attribute has " + std::to_string(int(att->num_components())) + " components, not 3";
      return false;
    }
    dst->assign(size_t(points) * 3, 0.0f);
    for (uint32_t i = 0; i < points; ++i) {
      const draco::AttributeValueIndex v = att->mapped_index(draco::PointIndex(i));
      if (v.value() >= att->size()) {
        *error = std::string("the Draco ") + name + " attribute maps point " + std::to_string(i) + " out of range";
        return false;
      }
      if (!att->ConvertValue<float>(v, 3, dst->data() + size_t(i) * 3)) {
        *error = std::string("the Draco ") + name + " attribute cannot be converted to float";
        return false;
      }
    }
    return true;
  };
  if (!readAttribute(positionId, "POSITION", &out->positions)) return false;
  if (normalId >= 0 && !readAttribute(normalId, "NORMAL", &out->normals)) return false;
  out->indices.resize(size_t(faces) * 3);
  for (uint32_t f = 0; f < faces; ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      const uint32_t idx = face[k].value();
      if (idx >= points) {
        *error = "Draco face " + std::to_string(f) + " refers to point " + std::to_string(idx) + " of " + std::to_string(points);
        return false;
      }
      out->indices[size_t(f) * 3 + k] = idx;
    }
  }
  out->points = size_t(points);
  return true;
}

bool decodeDracoAttributes(const unsigned char* data, size_t size, const std::vector<DracoAttributeRequest>& requests, uint64_t maxElements,
                           std::vector<std::vector<unsigned char>>* attributes, std::vector<uint32_t>* indices, size_t* points,
                           std::string* error) {
  std::unique_ptr<draco::Mesh> mesh;
  DracoLimits limits;
  limits.maxElements = maxElements;
  if (!decodeDracoMesh(data, size, limits, &mesh, error)) return false;
  const uint32_t n = mesh->num_points();
  attributes->assign(requests.size(), {});
  for (size_t r = 0; r < requests.size(); ++r) {
    const DracoAttributeRequest& q = requests[r];
    const std::string id = "attribute id " + std::to_string(q.uniqueId);
    const draco::PointAttribute* att = q.uniqueId < 0 ? nullptr : mesh->GetAttributeByUniqueId(uint32_t(q.uniqueId));
    if (!att) {
      *error = "the Draco mesh has no " + id;
      return false;
    }
    if (att->num_components() != q.components) {
      *error = "the Draco " + id + " has " + std::to_string(int(att->num_components())) + " components, the accessor " +
               std::to_string(q.components);
      return false;
    }
    const bool dracoFloat = att->data_type() == draco::DT_FLOAT32 || att->data_type() == draco::DT_FLOAT64;
    if (q.componentType != 5126 && dracoFloat) {
      *error = "the Draco " + id + " holds floats but its accessor has integer componentType " + std::to_string(q.componentType);
      return false;
    }
    std::vector<unsigned char>& dst = (*attributes)[r];
    bool ok = false;
    switch (q.componentType) {
      case 5120:
        ok = convertAttribute<int8_t>(*att, n, q.components, &dst);
        break;
      case 5121:
        ok = convertAttribute<uint8_t>(*att, n, q.components, &dst);
        break;
      case 5122:
        ok = convertAttribute<int16_t>(*att, n, q.components, &dst);
        break;
      case 5123:
        ok = convertAttribute<uint16_t>(*att, n, q.components, &dst);
        break;
      case 5125:
        ok = convertAttribute<uint32_t>(*att, n, q.components, &dst);
        break;
      case 5126:
        ok = convertAttribute<float>(*att, n, q.components, &dst);
        break;
      default:
        *error = "componentType " + std::to_string(q.componentType) + " is not a glTF accessor component type";
        return false;
    }
    if (!ok) {
      *error = "the Draco " + id + " cannot be converted to componentType " + std::to_string(q.componentType);
      return false;
    }
  }
  indices->resize(size_t(mesh->num_faces()) * 3);
  for (uint32_t f = 0; f < mesh->num_faces(); ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(f));
    for (int k = 0; k < 3; ++k) {
      if (face[k].value() >= n) {
        *error = "Draco face " + std::to_string(f) + " refers to point " + std::to_string(face[k].value()) + " of " + std::to_string(n);
        return false;
      }
      (*indices)[size_t(f) * 3 + size_t(k)] = face[k].value();
    }
  }
  *points = n;
  return true;
}

}  // namespace gltfdecode
}  // namespace prt
