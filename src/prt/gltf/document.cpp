// document.cpp - see document.h.
#include "prt/gltf/document.h"

#include "prt/gltf/glb.h"
#include "prt/gltf/meshopt.h"
#include "prt/scene/input_error.h"
#include "prt/scene/input_file.h"

namespace prt {

void DecodeBudget::setBufferBytes(uint64_t bytes) {
  bufferBytes_ = bytes;
  limit_ = kFloor + kFactor * bytes;
}

void DecodeBudget::charge(uint64_t bytes, const std::string& who, const char* what) {
  used_ = bytes > UINT64_MAX - used_ ? UINT64_MAX : used_ + bytes;
  if (used_ > limit_)
    throwInputError(who, std::string(what) + " would take the data decoded from the file to " + std::to_string(used_) +
                             " bytes, over its limit of " + std::to_string(limit_) + " (64 MiB + 64 x the " + std::to_string(bufferBytes_) +
                             " bytes of its buffers)");
}

// EXT_meshopt_compression: the view's content is the decoded `count * byteStride` bytes of the compressed
// range [byteOffset, byteOffset + byteLength) of the extension's `buffer`.
const std::vector<unsigned char>& LoadedDocument::meshoptView(int view) const {
  const auto it = meshoptViews_.find(view);
  if (it != meshoptViews_.end()) return it->second;
  const std::string vw = "bufferViews[" + std::to_string(view) + "].extensions.EXT_meshopt_compression";
  const auto found = prepass.meshoptViews.find(view);
  if (found == prepass.meshoptViews.end()) throwInputError(vw, "is missing");
  const gltfdecode::MeshoptView& e = found->second;
  if (!e.problem.empty()) throwInputError(vw, e.problem);
  if (e.buffer >= buffers.size()) throwInputError(vw, "buffer " + std::to_string(e.buffer) + " does not exist");
  if (prepass.fallbackBuffers.count(int(e.buffer)))
    throwInputError(vw, "its source buffers[" + std::to_string(e.buffer) + "] is a fallback buffer without data");
  const std::vector<unsigned char>& src = buffers[size_t(e.buffer)];
  if (e.byteOffset > src.size() || e.byteLength > src.size() - e.byteOffset)
    throwInputError(vw, "range [" + std::to_string(e.byteOffset) + ", " + std::to_string(e.byteOffset + e.byteLength) +
                            ") is outside buffers[" + std::to_string(e.buffer) + "] (" + std::to_string(src.size()) + " bytes)");
  if (e.count > limits.maxElements)
    throwInputError(vw, "count " + std::to_string(e.count) + " exceeds the limit of " + std::to_string(limits.maxElements));
  if (e.byteStride > 256 || e.count * e.byteStride > limits.maxFileBytes)
    throwInputError(vw, "decoded size " + std::to_string(e.count) + " x " + std::to_string(e.byteStride) + " bytes is over the limit");
  budget.charge(e.count * e.byteStride, vw, "decoding its count x byteStride bytes");
  std::vector<unsigned char> out;
  std::string err;
  if (!gltfdecode::decodeMeshopt(src.data() + e.byteOffset, size_t(e.byteLength), e.count, e.byteStride, e.mode, e.filter, &out, &err))
    throwInputError(vw, err);
  return meshoptViews_[view] = std::move(out);
}

std::string LoadedDocument::uriImageBytes(int image, const std::string& who, std::string* mime) const {
  const std::string iw = "images[" + std::to_string(image) + "]";
  if (mime) mime->clear();
  const auto data = prepass.imageDataUris.find(image);
  if (data != prepass.imageDataUris.end()) {
    const std::string& uri = data->second;
    const size_t comma = uri.find(','), b64 = uri.find(";base64");
    std::string bytes;
    if (comma == std::string::npos || b64 == std::string::npos || b64 > comma || !base64Decode(uri.substr(comma + 1), &bytes))
      throwInputError(iw, "its data: URI is not base64 (only \"data:<type>;base64,<data>\" is supported)");
    if (mime) *mime = uri.substr(5, b64 - 5);
    return bytes;
  }
  const auto kept = images_.find(image);
  if (kept != images_.end()) return kept->second;
  const auto file = prepass.imageFiles.find(image);
  if (file == prepass.imageFiles.end()) throwInputError(iw, "has no bufferView and no uri (needed by " + who + ")");
  std::string bytes, problem;
  if (!readInputFile(file->second, "an image", limits.maxFileBytes, &bytes, &problem))
    throwInputError(iw, problem + " (needed by " + who + ")");
  if (keepImages) images_[image] = bytes;
  return bytes;
}

}  // namespace prt
