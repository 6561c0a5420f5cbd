// document.h - a glTF file as the loader read it: its JSON, each buffer's bytes, the views it decoded.
//
// The loader (gltf_loader.h) reads the file once: the pre-pass parses its JSON (prepass.h), tinygltf reads the
// buffers (the .glb's BIN chunk, data: URIs, external files under the asset root, asset_uri.h), whose bytes then
// move here, and views compressed with EXT_meshopt_compression are decoded here, once each, charged to the
// file's decode budget. With loadGltf's `document`, the loader hands this out: the baked glTF writer
// (files/gltf_baked.h) edits a copy of `json` and gathers these bytes instead of reading the file again, with
// the same limits, budget and messages. Without it the JSON is not kept, and the bytes go when loading ends.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "prt/gltf/gltf_loader.h"
#include "prt/gltf/prepass.h"

namespace prt {

// Everything the loader decodes (each accessor it reads, for each primitive that reads it: every primitive
// owns its vertices; each decompressed view; each Draco mesh, by the counts its stream declares, before it is
// decoded; the matrices of GPU instances) is charged, before it is allocated, against a budget set by the
// file's own size: at most kFloor + kFactor x the bytes of all buffers. So a small file cannot make the loader
// allocate gigabytes within the element limits, however its data is compressed, missing (accessors without a
// bufferView are zeros) or aliased (accessors over the same bytes). Plain data decodes to at most 4x its bytes
// (an index byte to a uint32), EXT_meshopt_compression reaches 64x only on constant data, Draco some 10-30x on
// real meshes. The baked glTF writer's decoding of views the bake did not read is charged to it too.
class DecodeBudget {
 public:
  static constexpr uint64_t kFloor = uint64_t(64) << 20, kFactor = 64;
  void setBufferBytes(uint64_t bytes);
  // Adds `bytes`; over the budget, throws InputError "<who>: <what> would take the data decoded ... over its limit".
  void charge(uint64_t bytes, const std::string& who, const char* what);
  uint64_t left() const { return limit_ - std::min(used_, limit_); }

 private:
  uint64_t bufferBytes_ = 0, limit_ = kFloor, used_ = 0;
};

struct LoadedDocument {
  std::string path;                                 // the glTF file, as named to the loader
  nlohmann::json json;                              // its JSON as the file has it (null unless handed out)
  std::vector<std::vector<unsigned char>> buffers;  // buffers[i]'s bytes, byteLength of them (meshopt fallback: 1 byte)
  gltfdecode::PrepassResult prepass;                // the fallback buffers, meshopt objects, image files and data: URIs
  LoadLimits limits;
  mutable DecodeBudget budget;

  // bufferViews[view]'s EXT_meshopt_compression bytes, decoded on first use (charged to the budget). Throws
  // InputError "bufferViews[V].extensions.EXT_meshopt_compression: PROBLEM" (without the file's name).
  const std::vector<unsigned char>& meshoptView(int view) const;

  // The encoded bytes of images[image] that has a uri: its data: URI's (*mime gets the URI's type) or its file's
  // (accepted by the pre-pass under the asset root; *mime gets ""). `who` says what needs it. Throws InputError
  // naming the image (without the file's name). With keepImages, the bytes are kept for the next call (the
  // loader sets it while it reads textures for a document it hands out: the writer then reads no file again).
  std::string uriImageBytes(int image, const std::string& who, std::string* mime = nullptr) const;
  bool keepImages = false;

 private:
  mutable std::map<int, std::vector<unsigned char>> meshoptViews_;
  mutable std::map<int, std::string> images_;  // kept image files' bytes
};

}  // namespace prt
