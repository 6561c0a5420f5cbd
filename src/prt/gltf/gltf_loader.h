// gltf_loader.h - glTF 2.0 (.gltf and .glb) to prt::Scene. The only place tinygltf is used.
//
// What is loaded:
//  * the node tree of one scene (the requested one, else the file's default scene, else scene 0; a file
//    with no scenes at all bakes every root node, with a warning), world matrices composed parent * local
//    with local = matrix, or T * R * S, as the glTF spec says;
//  * every primitive of mode TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN (strips and fans triangulated in the
//    spec's vertex order); POINTS and LINES primitives are skipped with a warning;
//  * POSITION and NORMAL of any component type the spec allows (float, or normalized / integer as in
//    KHR_mesh_quantization), interleaved byteStride, accessors without a bufferView (zeros) and sparse
//    accessors; indices of unsigned byte, short or int;
//  * every material's base colour, metallic factor, alpha mode and cutoff, sidedness; texture coordinates,
//    COLOR_0 and textures as LoadOptions::surfaces asks (texture.h);
//  * skinned meshes in their rest pose (base POSITION/NORMAL; the skinned node's own transform is ignored,
//    as the spec says) and morph targets at weight 0, each with one warning.
// A primitive without NORMAL gets area-weighted vertex normals (warning); zero-length or non-finite normals
// are repaired the same way (warning with a count); degenerate triangles are dropped from the occluders
// (warning with a count).
//
// Untrusted input: every index, offset, stride and count is checked before it is used, sizes are computed
// without overflow, and limits bound what a file can make the loader allocate: LoadLimits, and all the data
// it decodes (accessors, for each primitive that reads them; decompressed views; Draco meshes, by the counts
// their streams declare, before decoding; GPU instances) at most 64 MiB + 64 x the bytes of its buffers.
// Files outside the asset root are never read (asset_uri.h). Any problem is an error naming the file, the glTF object (e.g. "accessors[3]") and what is wrong.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "prt/scene/scene.h"

namespace prt {

struct LoadLimits {
  uint64_t maxFileBytes = uint64_t(4) << 30;      // the .gltf/.glb itself and each external buffer
  uint64_t maxElements = uint64_t(1) << 28;       // vertices or indices in any one accessor
  uint64_t maxSceneVertices = uint64_t(1) << 30;  // sum over all instances
};

// What the loader reads of the surfaces beyond the geometry (texture.h). Materials' factors are always read.
//  * None: no texture coordinates, colours or images.
//  * Cutouts: what decides visibility: for primitives whose material is alphaMode MASK, TEXCOORD_n, COLOR_0
//    and the base colour texture (its alpha cuts the surface out).
//  * All: also every primitive's TEXCOORD_n and COLOR_0 and every material's base colour and
//    metallic-roughness textures (the albedo of interreflection, albedo.h).
// Images are decoded with OpenImageIO (image.h); one that cannot be read or decoded is an error naming it.
enum class Surfaces { None, Cutouts, All };

struct LoadOptions {
  int scene = -1;  // -1: the default scene, else scene 0
  Surfaces surfaces = Surfaces::Cutouts;
  bool texcoords = false;   // also every primitive's TEXCOORD_0 and TEXCOORD_1 (lightmaps), without textures
  bool normalMaps = false;  // also the normal maps (a normal-mapped material's normalTexture, decoded, and its
                            // primitives' UV set and tangents, TANGENT or generated: normal_map.h)
  LoadLimits limits;
  std::string assetRoot;  // the folder every file the glTF names must lie in (asset_uri.h); empty: the glTF's folder
};

struct LoadedDocument;  // document.h

// Loads path into *scene. Returns false with *error = "<path>: <object>: <problem>" on any error.
// With `document`, also hands out the file as read (its JSON, its buffers' bytes, the views decoded;
// document.h) for the baked glTF writer, which then reads nothing again; without it, none of that is kept.
bool loadGltf(const std::string& path, const LoadOptions& options, Scene* scene, std::string* error,
              std::shared_ptr<const LoadedDocument>* document = nullptr);

// The same for the file's bytes already in memory (the fuzzer's entry point). path is only used in messages;
// external buffers and images are resolved relative to baseDir, and must lie in options.assetRoot (or baseDir).
bool loadGltfFromMemory(const std::string& path, std::string data, const std::string& baseDir, const LoadOptions& options, Scene* scene,
                        std::string* error, std::shared_ptr<const LoadedDocument>* document = nullptr);

}  // namespace prt
