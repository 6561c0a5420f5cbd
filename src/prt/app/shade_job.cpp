// shade_job.cpp - see shade_job.h.
#include "prt/app/shade_job.h"
#include "prt/scene/paths.h"
#include "prt/files/settings_json.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>

#include "prt/app/jobs.h"
#include "prt/files/gltf_baked.h"
#include "prt/files/lightmap_files.h"
#include "prt/files/output.h"
#include "prt/shade/light.h"
#include "prt/shade/render.h"

namespace prt {

namespace {
using nlohmann::json;

// The scene with COLOR_0 = albedo / pi * E (shade_job.h), or for a lightmap bake with irradianceUris.
bool litGltf(const ShadeJob& job, const Scene& scene, const LoadedDocument& document, const StoredBake& bake,
             const std::vector<std::array<double, 3>>& e, const std::vector<std::string>& irradianceUris, std::string* bytes,
             std::string* error) {
  if (!irradianceUris.empty()) {
    BakedGltfInput in{job.scene, scene, bake.settings, bake.result, document, false, nullptr, {}, {}, {}};
    in.irradianceLightmapUris = irradianceUris;
    in.vertexColorsNote = "PRTBAKE_irradiance_lightmap: the irradiance E per texel under " + fileName(job.light) + " (of " +
                          fileName(job.bake) + "); exit radiance = albedo / pi * E";
    return writeBakedGltf(in, job.gltfOutput, bytes, error);
  }
  std::vector<float> colours(e.size() * 3, 0.0f);
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    const Primitive& prim = scene.primitives[size_t(scene.instances[i].primitive)];
    const InstanceRange& r = bake.result.instances[i];
    for (size_t v = 0; v < r.vertexCount; ++v) {
      float base[4];
      baseColorAt(scene, prim, vertexPoint(prim, uint32_t(v)), base);
      for (int c = 0; c < 3; ++c) colours[(r.firstVertex + v) * 3 + size_t(c)] = float(base[c] / kPi * e[r.firstVertex + v][size_t(c)]);
    }
  }
  BakedGltfInput in{job.scene, scene, bake.settings, bake.result, document, false, nullptr, {}, {}, {}};
  in.vertexColors = &colours;
  in.vertexColorsNote = "COLOR_0 = albedo / pi * E: linear exit radiance of each vertex under " + fileName(job.light) +
                        " (the irradiance E of " + fileName(job.bake) + ", the material's base colour as albedo); unlit";
  return writeBakedGltf(in, job.gltfOutput, bytes, error);
}

}  // namespace

std::string shadeJobProblem(const ShadeJob& job) {
  if (job.output.empty()) return "-o: empty file name";
  std::string bad = manifestNameProblem(job.output);
  if (!bad.empty()) return bad;
  if (!job.gltfOutput.empty() && !isBakedGltfPath(job.gltfOutput)) return job.gltfOutput + ": the glTF's name must end in .glb or .gltf";
  std::vector<std::string> outputs{job.output, bufferPathFor(job.output)};
  if (!job.gltfOutput.empty()) outputs.push_back(job.gltfOutput);
  bad = doubledOutputProblem(outputs);
  if (bad.empty()) bad = outputClobbersInputProblem(outputs, {job.bake, bufferPathFor(job.bake), job.scene, job.light});
  return bad;
}

bool runShade(const ShadeJob& job, std::string* error, std::string* summary) {
  *error = shadeJobProblem(job);
  std::vector<std::string> outputs{job.output, bufferPathFor(job.output)};
  if (!job.gltfOutput.empty()) outputs.push_back(job.gltfOutput);
  if (error->empty()) *error = outputsWritableProblem(outputs);
  if (!error->empty()) return false;
  StoredBake bake;
  Scene scene;
  std::shared_ptr<const LoadedDocument> document;                                        // with --gltf: the scene's file as read
  const Surfaces surfaces = job.gltfOutput.empty() ? Surfaces::Cutouts : Surfaces::All;  // the albedo of COLOR_0
  if (!loadBakeAndScene(job.bake, job.scene, job.assetRoot, &bake, &scene, error, surfaces, job.gltfOutput.empty() ? nullptr : &document))
    return false;
  std::vector<std::string> inputs = scene.files;  // the scene's buffers and images too, and the bake's lightmaps
  for (const std::string& uri : bake.lightmapUris) inputs.push_back(folderOf(job.bake) + uri);
  for (const Lightmap& map : bake.result.lightmaps) {
    outputs.push_back(lightmapPathFor(job.output, map.instance));
    if (!job.gltfOutput.empty()) outputs.push_back(irradianceLightmapPathFor(job.gltfOutput, map.instance));
  }
  *error = outputClobbersInputProblem(outputs, inputs);
  if (!error->empty()) return false;
  ShLight light;
  if (!readLight(job.light, &light, error)) return false;
  const std::vector<std::array<double, 3>> e = vertexIrradiance(scene, bake, light);
  std::vector<float> rgb(e.size() * 3);
  for (size_t v = 0; v < e.size(); ++v)
    for (int c = 0; c < 3; ++c) rgb[v * 3 + size_t(c)] = float(e[v][size_t(c)]);
  const int bands = shadingBands(bake, &light, RenderShow::Shaded, false);

  json j;
  j["format"] = "prtbake-shading";
  j["version"] = 1;
  j["generator"] = generatorName();
  j["quantity"] = "irradiance";  // integral L(w) T(w) dw, no albedo, no 1/pi
  j["bake"] = {{"manifest", fileName(job.bake)},
               {"input", bake.input},
               {"coefficients", bake.result.coefficientCount},
               {"channels", bake.result.channels},
               {"quantity", transferQuantity(bake.settings)}};
  writeSettings(bake.settings, &j["bake"]);
  j["light"] = {{"file", fileName(job.light)}, {"source", light.source}, {"bands", light.bands}};
  j["shadingBands"] = bands;
  const std::string bin = bufferPathFor(job.output);
  j["buffer"] = {{"uri", fileName(bin)},
                 {"byteLength", rgb.size() * sizeof(float)},
                 {"componentType", "float32"},
                 {"layout", "vertex-major: [vertex][rgb], little-endian"}};
  j["instances"] = instancesJson(bake.result.instances);
  j["vertices"] = bake.result.vertices;
  // A bake with lightmaps: each instance's lightmap of irradiance too, LIT.lightmap<i>.exr (R, G, B: E per texel).
  // With --gltf also as RGBA half float (E, 1) beside the glTF for engines (gltf_baked.h, irradianceLightmapUris).
  std::vector<std::string> mapBytes(bake.result.lightmaps.size()), gltfMapBytes, gltfMapUris;
  json maps = json::array();
  for (size_t k = 0; k < bake.result.lightmaps.size(); ++k) {
    const Lightmap& map = bake.result.lightmaps[k];
    const std::vector<float> radiance = lightmapRadiance(scene, bake, map, &light, RenderSettings());  // E / pi
    Image img(map.width, map.height, 3);
    img.channelNames = {"R", "G", "B"};
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(radiance[i] * kPi);
    if (!encodeExr(lightmapPathFor(job.output, map.instance), img, &mapBytes[k], error)) return false;
    if (!job.gltfOutput.empty()) {
      Image rgba(map.width, map.height, 4);
      for (size_t t = 0; t < size_t(map.width) * size_t(map.height); ++t) {
        for (size_t c = 0; c < 3; ++c) rgba.pixels[4 * t + c] = img.pixels[3 * t + c];
        rgba.pixels[4 * t + 3] = 1.0f;
      }
      gltfMapBytes.emplace_back();
      const std::string path = irradianceLightmapPathFor(job.gltfOutput, map.instance);
      if (!encodeExr(path, rgba, &gltfMapBytes.back(), error, true)) return false;
      gltfMapUris.push_back(relativeTo(path, job.gltfOutput));
    }
    maps.push_back({{"instance", map.instance},
                    {"uri", fileName(lightmapPathFor(job.output, map.instance))},
                    {"texCoord", map.uvSet},
                    {"width", map.width},
                    {"height", map.height}});
  }
  if (!bake.result.lightmaps.empty()) j["lightmaps"] = maps;
  const std::string text = j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  std::vector<FileContent> files{FileContent(bin, reinterpret_cast<const char*>(rgb.data()), rgb.size() * sizeof(float))};
  for (size_t k = 0; k < mapBytes.size(); ++k)
    files.emplace_back(lightmapPathFor(job.output, bake.result.lightmaps[k].instance), mapBytes[k]);
  std::string gltf;
  if (!job.gltfOutput.empty()) {
    if (!litGltf(job, scene, *document, bake, e, gltfMapUris, &gltf, error)) return false;
    files.emplace_back(job.gltfOutput, gltf);
    for (size_t k = 0; k < gltfMapBytes.size(); ++k)
      files.emplace_back(irradianceLightmapPathFor(job.gltfOutput, bake.result.lightmaps[k].instance), gltfMapBytes[k]);
  }
  files.emplace_back(job.output, text);
  if (!writeFilesAtomically(files, error)) return false;
  *summary = "irradiance of " + std::to_string(bake.result.vertices) + " vertices (" + std::to_string(bands) + " bands of " +
             fileName(job.light) + ", " + toString(bake.settings.projection) + " bake) -> " + job.output + "\n";
  return true;
}

}  // namespace prt
