// shade_job.h - `prtbake shade BAKE.json --scene IN.glb --light LIGHT.json -o LIT.json`: a static light bake.
//
// Per vertex of the bake, the irradiance E = integral L(w) T(w) dw (RGB, no albedo, no 1/pi) under the light,
// computed as a shaded render does (render.h, vertexIrradiance): an optimal bake with every band of the light
// (full-band shading, engine_transfer.h), a standard one with its own; the light turned into each instance's
// frame for a mesh-frame bake; RGB transfer channel by channel. Exit radiance is albedo/pi * E.
//
// LIT.json (format "prtbake-shading", version 1) records what was shaded with what (the bake's manifest and its
// settings, the light's file and bands, the bands shaded with) and the instances; LIT.bin beside it (as a
// bake's buffer, output.h bufferPathFor) is float32, little-endian, [vertex][rgb], in the bake's vertex order.
// A bake with lightmaps (lightmap.h) also gets LIT.lightmap<i>.exr per instance: float32 R, G, B = E per texel
// (texels shaded as render does, lightmapRadiance), listed in LIT.json's "lightmaps" ({instance, uri, texCoord,
// width, height}): a lightmap of static lighting as engines use one (exit radiance = albedo/pi * E).
// All are written atomically (writeFilesAtomically): all or nothing, never over an input.
#pragma once

#include <string>

namespace prt {

// --gltf LIT.glb: also the scene with each baked primitive's COLOR_0 = albedo / pi * E, the albedo the
// material's base colour at the vertex as `render` uses it (factor x texture x COLOR_0), linear RGB, and one
// unlit white material for them (gltf_baked.h, BakedGltfInput::vertexColors): vertex lighting any viewer shows
// as it is. For a bake with lightmaps instead the scene with its materials and each baked primitive's irradiance
// lightmap, LIT.lightmap<i>.irradiance.exr beside LIT.glb (RGBA half float: E, 1), bound by the vendor extension
// PRTBAKE_irradiance_lightmap (BakedGltfInput::irradianceLightmapUris). Written atomically with LIT.json and LIT.bin.
struct ShadeJob {
  std::string bake, scene, light, output;
  std::string gltfOutput;
  std::string assetRoot;  // LoadOptions::assetRoot of the scene
};
// Empty, or what is wrong with the job itself, before any file is read (an output that is an input, ...).
std::string shadeJobProblem(const ShadeJob& job);
// Runs it; *summary: one line for the user. Returns false with *error naming the file and the problem.
bool runShade(const ShadeJob& job, std::string* error, std::string* summary);

}  // namespace prt
