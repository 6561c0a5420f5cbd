// pipeline.cpp - see pipeline.h.
#include "prt/app/pipeline.h"

#include <filesystem>

#include "prt/app/bake_cache.h"
#include "prt/files/gltf_baked.h"
#include "prt/files/lightmap_files.h"
#include "prt/files/output.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {
// The files a bake writes: the manifest, its buffer, and the baked glTF when asked for.
std::vector<std::string> outputsOf(const PipelineOptions& options) {
  std::vector<std::string> outputs{options.output, bufferPathFor(options.output)};
  if (!options.gltfOutput.empty()) outputs.push_back(options.gltfOutput);
  return outputs;
}
}  // namespace

Surfaces surfacesFor(int bounces, const AlbedoSettings& albedo) {
  // Bounces read the albedo from the materials' textures and COLOR_0, unless it is a constant.
  return bounces > 0 && albedo.source != AlbedoSource::Constant ? Surfaces::All : Surfaces::Cutouts;
}

Surfaces surfacesFor(const BakeSettings& settings) { return surfacesFor(settings.bounces, settings.albedo); }

std::string pipelineOptionsProblem(const PipelineOptions& options) {
  std::string bad = settingsProblem(options.settings);
  if (bad.empty() && options.output.empty()) bad = "-o: empty file name";
  if (bad.empty()) bad = manifestNameProblem(options.output);
  if (!bad.empty()) return bad;
  const std::vector<std::string> outputs = outputsOf(options);
  bad = doubledOutputProblem(outputs);
  if (bad.empty()) bad = outputClobbersInputProblem(outputs, {options.input});
  if (!bad.empty()) return bad;
  if (!options.gltfOutput.empty() && options.settings.shards > 1)
    return options.gltfOutput + ": a baked glTF needs the whole bake: merge the shards, then bake without --shard";
  if (!options.gltfOutput.empty() && !isBakedGltfPath(options.gltfOutput))
    return options.gltfOutput + ": the baked glTF's name must end in .glb or .gltf";
  if (!options.cacheDir.empty() && options.settings.shards > 1 && options.settings.bounces > 0)
    return "--cache with --shard: not with --bounces (the passes gather from every instance: every shard would bake all)";
  return std::string();
}

PipelineResult runBakePipeline(const PipelineOptions& given, BakeProgress* progress) {
  PipelineOptions options = given;
  options.settings = resolved(given.settings);  // what the files record (settings.h: Projection::Auto)
  PipelineResult r;
  r.error = pipelineOptionsProblem(options);
  if (r.error.empty()) r.error = outputsWritableProblem(outputsOf(options));  // before a bake that may take long
  const BakeCache cache(options.cacheDir, options.cacheMaxBytes);
  if (r.error.empty() && !options.cacheDir.empty()) r.error = cache.problem();
  if (!r.error.empty()) return r;
  Scene scene;
  LoadOptions lo;
  lo.scene = options.settings.scene;
  lo.limits = options.limits;
  lo.assetRoot = options.assetRoot;
  lo.surfaces = surfacesFor(options.settings);
  lo.texcoords = options.settings.lightmap.width > 0;
  lo.normalMaps = options.settings.lightmap.width > 0 && !options.settings.lightmap.ignoreNormalMaps;
  std::shared_ptr<const LoadedDocument> document;  // the input as read, for the baked glTF (none without --gltf)
  if (!loadGltf(options.input, lo, &scene, &r.error, options.gltfOutput.empty() ? nullptr : &document)) return r;
  for (const std::string& w : meshWarnings(scene)) scene.warnings.push_back(w);  // (in the scene's warnings, which shards record)
  if (options.settings.bounces > 0)                                              // surfaces that reflect nothing
    for (const std::string& w : albedoWarnings(scene, options.settings.albedo)) scene.warnings.push_back(w);
  r.warnings = scene.warnings;
  {
    // Now also against the files the input refers to (its buffers and images).
    std::vector<std::string> outputs = outputsOf(options);
    if (options.settings.lightmap.width > 0)
      for (size_t i = 0; i < scene.instances.size(); ++i) {
        outputs.push_back(lightmapPathFor(options.output, i));
        for (int k = 0; !options.gltfOutput.empty() && k < lightmapTextureCount(options.settings.bands * options.settings.bands, 3); ++k)
          outputs.push_back(engineLightmapPathFor(options.gltfOutput, i, k));  // as many as an RGB bake has
      }
    const std::string clash = outputClobbersInputProblem(outputs, scene.files);
    if (!clash.empty()) {
      r.error = clash;
      return r;
    }
  }
  if (scene.instances.empty()) {
    r.error = options.input + ": the scene has no triangle primitives to bake";
    return r;
  }
  const bool baked = options.cacheDir.empty() ? bake(scene, options.settings, &r.bake, &r.error, progress)
                                              : bakeWithCache(scene, options.settings, cache, &r.bake, &r.error, &r.notes, progress);
  if (!baked) {
    r.error = options.input + ": " + r.error;
    r.bake = BakeResult();
    return r;
  }
  appendBakeWarnings(r.bake, &r.warnings);
  // The UV checks' findings are the scene's, as the loader's are: a merge of shards rebuilds its warnings from them.
  scene.warnings.insert(scene.warnings.end(), r.bake.warnings.begin(), r.bake.warnings.end());
  const std::string inputName = fileName(options.input);

  BakeWriteExtras extras;
  ShardInfo shard;
  if (options.settings.shards > 1 || options.shardManifest) {
    shard.index = options.settings.shard;
    shard.count = options.settings.shards;
    shard.firstVertex = r.bake.shard.first;
    shard.vertexCount = r.bake.shard.count;
    shard.sceneVertices = scene.vertexCount();
    shard.scene = options.settings.scene;
    shard.sceneDigest = sceneDigest(scene);
    shard.sceneWarnings = scene.warnings;
    extras.shard = &shard;
  }
  std::string gltf;
  GltfLightmaps engineMaps;  // (their bytes must outlive the write)
  if (!options.gltfOutput.empty()) {
    BakedGltfInput in{options.input, scene, options.settings, r.bake, *document, options.gltfStored, nullptr, {}, {}, {}};
    bool ok = gltfLightmaps(options.gltfOutput, options.settings, r.bake, &engineMaps, &r.error);
    in.lightmapUris = engineMaps.uris;
    if (!ok || !writeBakedGltf(in, options.gltfOutput, &gltf, &r.error)) {
      r.bake = BakeResult();
      return r;
    }
    for (size_t k = 0; k < engineMaps.paths.size(); ++k) extras.files.emplace_back(engineMaps.paths[k], engineMaps.bytes[k]);
    extras.files.emplace_back(options.gltfOutput, gltf);
  }
  if (!writeBake(options.output, inputName, options.settings, r.bake, r.warnings, extras, &r.error)) {
    r.bake = BakeResult();
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace prt
