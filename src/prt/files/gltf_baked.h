// gltf_baked.h - the baked glTF: a copy of the input scene with the transfer as vertex attributes.
//
// Every baked primitive gets the attributes _PRT_SH0, _PRT_SH1, ...: float accessors of type VEC4 holding
// coefficients 4k .. 4k+3 of what an engine dots with its lighting (engine_transfer.h: the standard
// coefficients b, b = A_n c for an optimal bake; the manifest's buffer keeps what the bake stored, which
// BakedGltfInput::storedCoefficients adds as _PRT_SH_STORED<k>), the last one VEC3, VEC2 or SCALAR when bands^2 is not a multiple of 4 (3 bands:
// _PRT_SH0 = t0..t3, _PRT_SH1 = t4..t7, _PRT_SH2 = t8), one accessor per vertex of the primitive's POSITION
// accessor, in its order. An RGB bake (bounces off coloured surfaces, bake.h) has one such set per channel:
// _PRT_SH_R0, _PRT_SH_R1, ..., _PRT_SH_G0, ..., _PRT_SH_B0, ... (prtAttributes). The conventions go in asset.extras.prtbake; each baked primitive's extras.prtbake
// names its instance in the manifest. Everything is documented in the README ("Baked glTF").
//
// A mesh used by several nodes is duplicated per baked node (each placement has its own shadows); the copy
// shares every accessor of the original but the _PRT_ ones. Everything else survives as it was in the
// input JSON (materials, textures, samplers, animations, skins, cameras, extras and extensions): the
// writer edits a copy of the input's own JSON as the loader parsed it, and gathers the buffers' bytes the
// loader read (gltf/document.h): the input is not read again. All buffers are gathered into one (the .glb's
// BIN chunk, or a data: URI in a .gltf), external and data: images become bufferView images (read as the
// loader reads them, under the asset root), so the output is self-contained.
//
// A node with EXT_mesh_gpu_instancing is expanded: each GPU instance has its own transfer, so it becomes an
// ordinary child node (its TRANSLATION/ROTATION/SCALE as the child's TRS, extras.prtbake naming the parent
// and the GPU instance) with its own mesh copy; the parent keeps its transform, loses mesh and extension.
//
// A baked glTF baked again has its _PRT_SH attributes replaced in place: the previous transfer's accessors and
// views that nothing else uses are reused for the new attributes of the same name (bytes too when the size
// is the same), so re-baking does not grow the file and the same settings write the very file they read.
//
// Compressed geometry is written uncompressed: EXT_meshopt_compression views are decoded (the loader's views,
// gltf/document.h; Draco by gltf/draco.h) and written as ordinary views; KHR_draco_mesh_compression primitives get every attribute the extension
// names, and their indices, decoded into plain accessors. The extensions are then removed from the objects
// and from extensionsUsed/extensionsRequired. Decoded NORMAL/TANGENT of meshopt views are rewritten as unit
// float vectors (quantizers leave them unnormalized, which plain glTF forbids).
//
// tinygltf is not used (and not in this header): the writer works on the JSON with nlohmann-json.
#pragma once

#include <string>

#include "prt/bake/bake.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/scene/scene.h"

namespace prt {

struct BakedGltfInput {
  const std::string& inputPath;  // the .gltf/.glb that was baked
  const Scene& scene;            // as loaded from it
  const BakeSettings& settings;
  const BakeResult& result;         // a whole (unsharded) bake of scene
  const LoadedDocument& document;   // the file as the loader read it with the scene (loadGltf's `document`)
  bool storedCoefficients = false;  // also write the stored coefficients, as _PRT_SH_STORED<k> (_R, _G, _B)
  // Static lighting instead of transfer (prtbake shade --gltf): [vertex][rgb] linear colours written as each
  // baked primitive's COLOR_0 (float VEC3), with one unlit white material (KHR_materials_unlit) for all of
  // them; no _PRT_SH attributes. vertexColorsNote says what the colours are, in asset.extras.prtbake.content.
  const std::vector<float>* vertexColors = nullptr;
  std::string vertexColorsNote;
  // The bake's lightmaps (result.lightmaps) as engine textures (lightmap_files.h, gltfLightmaps): per lightmap its
  // RGBA half-float OpenEXR textures, relative to the baked glTF's folder, referenced by the vendor extension
  // PRTBAKE_lightmap (in extensionsUsed, not required; extensions/PRTBAKE_lightmap/README.md): on each primitive
  // {"texCoord", "width", "height", "textures": [{"uri"}, ...]}, at the root the conventions {"version", "bands",
  // "coefficients", "channels", "frame", "basis", "layout", "encoding", "shading"}. glTF images are PNG or JPEG
  // only, so the textures are not glTF textures: a client without the extension draws the mesh without them.
  std::vector<std::vector<std::string>> lightmapUris;
  // Static lighting through lightmaps instead (prtbake shade --gltf of a lightmap bake): per instance the URI of its
  // irradiance lightmap (RGBA half-float OpenEXR, R, G, B = E), referenced by the vendor extension
  // PRTBAKE_irradiance_lightmap on each baked primitive, {"texCoord", "width", "height", "texture": {"uri"},
  // "intensity": 1}: exit radiance = albedo / pi * intensity * E, as three.js's lightMap (and MOZ_lightmap) bind
  // baked light. The materials stay (they are the albedo); the _PRT_SH attributes go.
  std::vector<std::string> irradianceLightmapUris;
};

// Names ending in .glb or .gltf (case-insensitive).
bool isBakedGltfPath(const std::string& path);

// The baked glTF's bytes for outputPath (.glb: binary; .gltf: JSON with one data: URI buffer). Returns false
// with *error naming the file and the problem. Writes nothing: the pipeline writes it with the manifest.
bool writeBakedGltf(const BakedGltfInput& in, const std::string& outputPath, std::string* bytes, std::string* error);

// The attribute names of a bake with `coefficients` coefficients per vertex and channel, and each one's
// component count: _PRT_SH0, _PRT_SH1, ... (4 coefficients each, the last one the rest) for 1 channel;
// _PRT_SH_R0, ..., _PRT_SH_G0, ..., _PRT_SH_B0, ... (channel by channel) for 3.
std::vector<std::pair<std::string, int>> prtAttributes(int coefficients, int channels = 1, const std::string& prefix = "_PRT_SH");
extern const char* const kStoredPrefix;                 // "_PRT_SH_STORED": the names of the stored coefficients' attributes
extern const char* const kLightmapExtension;            // "PRTBAKE_lightmap"
extern const char* const kIrradianceLightmapExtension;  // "PRTBAKE_irradiance_lightmap"

}  // namespace prt
