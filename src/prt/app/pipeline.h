// pipeline.h - the one function behind `prtbake bake`: load, bake, write. The CLI is a thin layer over it;
// the tests, the benchmark and the fuzzer call it too.
#pragma once

#include <string>
#include <vector>

#include "prt/bake/bake.h"
#include "prt/gltf/gltf_loader.h"

namespace prt {

struct PipelineOptions {
  std::string input;        // .gltf or .glb
  std::string output;       // OUT.json; OUT.bin is written beside it
  std::string gltfOutput;   // optional: also write the baked glTF (gltf_baked.h), .glb or .gltf by extension
  bool gltfStored = false;  // the baked glTF also carries the stored coefficients (BakedGltfInput::storedCoefficients)
  BakeSettings settings;
  LoadLimits limits;
  std::string assetRoot;       // LoadOptions::assetRoot: the folder the input's files must lie in (empty: its own)
  bool shardManifest = false;  // record the shard in the manifest even for one shard (--shard 0/1)
  std::string cacheDir;        // non-empty: bake through this cache (bake_cache.h, --cache)
  uint64_t cacheMaxBytes = 0;  // its size limit (--cache-max-size; 0: none)
};

struct PipelineResult {
  bool ok = false;
  std::string error;                  // names the file and the problem when !ok
  std::vector<std::string> warnings;  // loader and bake findings, also recorded in the manifest
  std::vector<std::string> notes;     // the cache's findings (unsound entries): for the user, not recorded
  BakeResult bake;                    // empty when !ok
};

// Loads options.input, bakes it and writes options.output (and options.gltfOutput) atomically: all files or
// none. Nothing is written unless the whole bake succeeded, and no output may be one of the files the
// input was read from. With settings.shards > 1 only the shard's vertices are baked and the manifest
// records the shard (output.h, ShardInfo), as it does for shardManifest; a baked glTF needs the whole
// bake, so gltfOutput is refused when shards > 1. progress may be null.
PipelineResult runBakePipeline(const PipelineOptions& options, BakeProgress* progress = nullptr);

// Empty, or what is wrong with the options themselves, before any file is read: the settings
// (settingsProblem), an output name the manifest cannot record, a baked glTF with shards or of a name
// that is not .glb/.gltf. runBakePipeline starts with it; the CLI calls it to tell a wrong command line
// (exit 2) from a failed bake.
std::string pipelineOptionsProblem(const PipelineOptions& options);

// What a bake with these settings reads of the surfaces (gltf_loader.h): the textures and colours of every
// material for bounces (unless the albedo is a constant), else only what cuts MASK surfaces out. Shards and
// merge load the same.
Surfaces surfacesFor(const BakeSettings& settings);
Surfaces surfacesFor(int bounces, const AlbedoSettings& albedo);  // the same for a probe bake

}  // namespace prt
