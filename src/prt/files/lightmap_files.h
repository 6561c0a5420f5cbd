// lightmap_files.h - a bake's lightmaps on disk (lightmap.h): one OpenEXR file per instance beside the
// manifest, and the manifest's "lightmaps" object that lists them.
//
// OUT.json's lightmaps are OUT.lightmap<i>.exr, i the instance's index in "instances". Each is float32, zip
// compressed, width x height pixels, row 0 at v = 0 (lightmap.h), with the channels lightmapChannelNames
// gives: the stored coefficients ("t<i>", or "R.t<i>" ... for RGB), the texel's normal in the bake's frame
// ("N.X", "N.Y", "N.Z"), and "state" (0 empty, 1 baked, 2 filled: a gutter or buried texel). Channels are
// found by name (OpenEXR stores them sorted). The manifest:
//     "lightmaps": {"uvSet": 1, "width": W, "height": H, "fit": "point" | "least-squares", "padding": 2,
//                   "channels": [names], "images": [{"instance": i, "uri": "OUT.lightmap<i>.exr",
//                   "coveredTexels": n, "buriedTexels": n}, ...]}
// and "stats.texelRays", the lightmaps' share of "stats.rays".
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/files/output.h"

namespace prt {

// OUT.lightmap<instance>.exr beside the manifest.
std::string lightmapPathFor(const std::string& manifestPath, size_t instance);

// Adds the files of result.lightmaps to the manifest's "lightmaps" object (which holds the lightmap settings,
// settings_json.h): "channels" and "images" (a shard's list may be empty).
void addLightmapFiles(const std::string& manifestPath, const BakeResult& result, nlohmann::json* lightmaps);
// Each lightmap encoded as its EXR file, for the bake's atomic write: (*bytes)[k] for lightmapPathFor(k's
// instance). Returns false with *error.
bool encodeLightmaps(const std::string& manifestPath, const BakeResult& result, std::vector<std::string>* paths,
                     std::vector<std::string>* bytes, std::string* error);

// The lightmaps a baked glTF refers to (its PRTBAKE_lightmap extension, gltf_baked.h): engine coefficients, as its
// attributes are (engine_transfer.h: b, or A_n c per texel about its normal for an optimal bake), packed into RGBA
// half-float OpenEXR textures (zip) that stock loaders read (three.js's EXRLoader, OpenImageIO, tinyexr). Per texel
// the values are laid out f = i * C + c (coefficient i < bands^2, colour channel c < C, C = 1 or 3: [coefficient]
// [channel], as three.js's probe atlas), value f in texture f / 4, component f % 4 (R, G, B, A), unused components
// 0, no scale or bias; row 0 at v = 0 (glTF's UV origin is the image's first row), empty texels 0. Texture k of
// instance i is GLTF.lightmap<i>.sh<k>.exr beside the glTF (GLTF its name without .glb/.gltf). Half float keeps
// 11 significant bits: each value within 2^-11 of its magnitude (2^-25 absolute below 2^-14, the subnormals).
int lightmapTextureCount(int coefficients, int channels);
// shade --gltf of a lightmap bake: instance i's irradiance lightmap beside the glTF, GLTF.lightmap<i>.irradiance.exr.
std::string irradianceLightmapPathFor(const std::string& gltfPath, size_t instance);
// A path relative to the folder of the file `besides` (a glTF's URI for it).
std::string relativeTo(const std::string& path, const std::string& besides);
std::string engineLightmapPathFor(const std::string& gltfPath, size_t instance, int texture);
struct GltfLightmaps {
  std::vector<std::vector<std::string>> uris;  // per lightmap, its textures relative to the glTF's folder
  std::vector<std::string> paths, bytes;       // every texture's file, for the bake's atomic write
};
bool gltfLightmaps(const std::string& gltfPath, const BakeSettings& settings, const BakeResult& result, GltfLightmaps* out,
                   std::string* error);

// Reads the manifest's "lightmaps" (if any; their settings are read with the others) and their EXR files into out->result.lightmaps, checking
// sizes, channel names, states and finiteness. Throws InputError (json_read.h) naming the field or the file.
void readLightmaps(const nlohmann::json& manifest, const std::string& manifestPath, StoredBake* out);

}  // namespace prt
