// shard.cpp - see shard.h.
#include "prt/app/shard.h"
#include "prt/app/pipeline.h"

#include <cstdio>
#include <cstring>
#include <filesystem>

#include "prt/bake/bake.h"
#include "prt/files/gltf_baked.h"
#include "prt/files/lightmap_files.h"
#include "prt/files/output.h"
#include "prt/scene/paths.h"

namespace prt {

bool parseShard(const std::string& text, int* index, int* count, std::string* error) {
  const size_t slash = text.find('/');
  auto number = [](const std::string& t, int* v) {
    if (t.empty() || t.size() > 9 || t.find_first_not_of("0123456789") != std::string::npos || (t.size() > 1 && t[0] == '0')) return false;
    *v = std::stoi(t);
    return true;
  };
  int i = 0, n = 0;
  if (slash == std::string::npos || !number(text.substr(0, slash), &i) || !number(text.substr(slash + 1), &n) || n < 1 || i >= n) {
    *error = "--shard " + text + ": expected I/N with 0 <= I < N (e.g. 0/4 for the first of 4 shards)";
    return false;
  }
  if (n > kMaxShards) {
    *error = "--shard " + text + ": at most " + std::to_string(kMaxShards) + " shards";
    return false;
  }
  *index = i;
  *count = n;
  return true;
}

namespace {
bool sameInstances(const std::vector<InstanceRange>& a, const std::vector<InstanceRange>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].node != b[i].node || a[i].mesh != b[i].mesh || a[i].primitive != b[i].primitive || a[i].firstVertex != b[i].firstVertex ||
        a[i].vertexCount != b[i].vertexCount)
      return false;
  return true;
}

// What differs between two shards of what should be one bake ("" if nothing).
std::string difference(const StoredBake& a, const StoredBake& b) {
  if (a.generator != b.generator) return "generator " + b.generator + " differs from " + a.generator;
  if (a.input != b.input) return "input " + b.input + " differs from " + a.input;
  if (a.shard.sceneDigest != b.shard.sceneDigest) return "the input's geometry differs (shard.sceneDigest)";
  if (a.result.channels != b.result.channels) return "the channels differ";
  const std::string setting = settingsDifference(a.settings, b.settings);  // every setting of the bake's identity
  if (!setting.empty()) return setting;
  if (!sameInstances(a.result.instances, b.result.instances)) return "the instances differ";
  if (a.shard.count != b.shard.count)
    return "shard count " + std::to_string(b.shard.count) + " differs from " + std::to_string(a.shard.count);
  if (a.shard.sceneWarnings != b.shard.sceneWarnings) return "the loader's warnings differ";
  return {};
}
}  // namespace

MergeStatus mergeShards(const std::string& outputManifest, const std::vector<std::string>& shardManifests, std::string* error) {
  MergeOptions o;
  o.output = outputManifest;
  o.shards = shardManifests;
  return mergeShards(o, error);
}

std::vector<std::string> mergeOutputs(const MergeOptions& options) {
  std::vector<std::string> outputs{options.output, bufferPathFor(options.output)};
  if (!options.gltfOutput.empty()) outputs.push_back(options.gltfOutput);
  return outputs;
}

std::string mergeOptionsProblem(const MergeOptions& options) {
  if (!options.gltfOutput.empty() && options.input.empty())
    return options.gltfOutput + ": the baked glTF needs the input the shards were baked from (--input)";
  if (!options.gltfOutput.empty() && !isBakedGltfPath(options.gltfOutput))
    return options.gltfOutput + ": the baked glTF's name must end in .glb or .gltf";
  if (options.shards.empty()) return "no shards to merge";
  std::string bad = manifestNameProblem(options.output);
  if (bad.empty()) bad = doubledOutputProblem(mergeOutputs(options));
  if (bad.empty()) {
    // Nothing the merge writes may be one of the files named on its command line.
    std::vector<std::string> named = options.shards;
    if (!options.input.empty()) named.push_back(options.input);
    bad = outputClobbersInputProblem(mergeOutputs(options), named);
  }
  return bad;
}

MergeStatus mergeShards(const MergeOptions& options, std::string* error) {
  const std::string& outputManifest = options.output;
  const std::vector<std::string>& shardManifests = options.shards;
  // The options, then whether the outputs can be written, before the shards are read.
  *error = mergeOptionsProblem(options);
  if (!error->empty()) return MergeStatus::BadOptions;
  const std::vector<std::string> outputs = mergeOutputs(options);
  *error = outputsWritableProblem(outputs);
  if (!error->empty()) return MergeStatus::WriteFailed;
  std::vector<StoredBake> shards(shardManifests.size());
  for (size_t k = 0; k < shards.size(); ++k) {
    if (!readBake(shardManifests[k], &shards[k], error)) return MergeStatus::BadInput;
    if (!shards[k].sharded) {
      *error = shardManifests[k] + ": not a shard (the manifest has no \"shard\" object; bake with --shard I/N)";
      return MergeStatus::BadInput;
    }
  }
  const StoredBake& first = shards[0];
  const int n = first.shard.count;
  if (n > kMaxShards) {
    *error = shardManifests[0] + ": shard count " + std::to_string(n) + " is over the limit of " + std::to_string(kMaxShards);
    return MergeStatus::BadInput;
  }
  {
    // Nothing the merge writes may be one of the files it reads.
    std::vector<std::string> inputs;
    for (size_t k = 0; k < shards.size(); ++k) {
      inputs.push_back(shardManifests[k]);
      inputs.push_back(shards[k].bufferPath);
      for (const std::string& uri : shards[k].lightmapUris) inputs.push_back(folderOf(shardManifests[k]) + uri);
    }
    if (!options.input.empty()) inputs.push_back(options.input);
    const std::string clash = outputClobbersInputProblem(outputs, inputs);
    if (!clash.empty()) {
      *error = clash;
      return MergeStatus::BadInput;
    }
  }
  std::vector<int> byIndex(size_t(n), -1);
  for (size_t k = 0; k < shards.size(); ++k) {
    const std::string diff = difference(first, shards[k]);
    if (!diff.empty()) {
      *error = shardManifests[k] + ": not a shard of the same bake as " + shardManifests[0] + ": " + diff;
      return MergeStatus::BadInput;
    }
    const ShardInfo& s = shards[k].shard;
    const VertexRange want = shardRange(s.sceneVertices, s.index, s.count);
    if (s.firstVertex != want.first || s.vertexCount != want.count) {
      *error = shardManifests[k] + ": shard " + std::to_string(s.index) + "/" + std::to_string(s.count) + " covers the wrong vertices";
      return MergeStatus::BadInput;
    }
    if (byIndex[size_t(s.index)] >= 0) {
      *error = shardManifests[k] + ": duplicate shard " + std::to_string(s.index) + "/" + std::to_string(n) + " (also " +
               shardManifests[size_t(byIndex[size_t(s.index)])] + ")";
      return MergeStatus::BadInput;
    }
    byIndex[size_t(s.index)] = int(k);
  }
  std::string missing;
  int missingCount = 0;
  for (int i = 0; i < n; ++i)
    if (byIndex[size_t(i)] < 0 && ++missingCount <= 20) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (missingCount > 0) {
    if (missingCount > 20) missing += ", ... (" + std::to_string(missingCount) + " missing)";
    *error = "missing shard(s) " + missing + " of " + std::to_string(n) + " (" + first.input + ")";
    return MergeStatus::BadInput;
  }

  const BakeSettings& settings = first.settings;
  BakeResult result;
  result.bands = first.result.bands;
  result.coefficientCount = first.result.coefficientCount;
  result.channels = first.result.channels;
  result.instances = first.result.instances;
  result.vertices = first.shard.sceneVertices;
  result.shard = {0, result.vertices};
  result.coefficients.reserve(result.vertices * size_t(first.result.coefficientCount) * size_t(first.result.channels));
  for (int i = 0; i < n; ++i) {
    const StoredBake& s = shards[size_t(byIndex[size_t(i)])];
    result.coefficients.insert(result.coefficients.end(), s.result.coefficients.begin(), s.result.coefficients.end());
    result.rays += s.result.rays;
    result.seconds += s.result.seconds;
    result.unbakeableVertices += s.result.unbakeableVertices;
    result.filledVertices += s.result.filledVertices;
    result.texelRays += s.result.texelRays;
    result.lightmaps.insert(result.lightmaps.end(), s.result.lightmaps.begin(), s.result.lightmaps.end());  // instance order
  }
  std::vector<std::string> warnings = first.shard.sceneWarnings;
  appendBakeWarnings(result, &warnings);
  BakeWriteExtras extras;
  std::string gltf;
  GltfLightmaps engineMaps;  // (their bytes must outlive the write)
  if (!options.gltfOutput.empty()) {
    Scene scene;
    LoadOptions lo;
    lo.scene = first.shard.scene;
    lo.limits = options.limits;
    lo.assetRoot = options.assetRoot;
    lo.surfaces = surfacesFor(settings);
    std::shared_ptr<const LoadedDocument> document;  // the input as read, for the baked glTF
    if (!loadGltf(options.input, lo, &scene, error, &document)) return MergeStatus::BadInput;
    const std::string clash = outputClobbersInputProblem(outputs, scene.files);  // the input's buffers and images too
    if (!clash.empty()) {
      *error = clash;
      return MergeStatus::BadInput;
    }
    if (sceneDigest(scene) != first.shard.sceneDigest) {
      *error = options.input + ": not the input of the shards: its geometry differs (shard.sceneDigest)";
      return MergeStatus::BadInput;
    }
    BakedGltfInput in{options.input, scene, settings, result, *document, options.gltfStored, nullptr, {}, {}, {}};
    if (!gltfLightmaps(options.gltfOutput, settings, result, &engineMaps, error)) return MergeStatus::BadInput;
    in.lightmapUris = engineMaps.uris;
    if (!writeBakedGltf(in, options.gltfOutput, &gltf, error)) return MergeStatus::BadInput;
    for (size_t k = 0; k < engineMaps.paths.size(); ++k) extras.files.emplace_back(engineMaps.paths[k], engineMaps.bytes[k]);
    extras.files.emplace_back(options.gltfOutput, gltf);
  }
  if (!writeBake(outputManifest, first.input, settings, result, warnings, extras, error)) return MergeStatus::WriteFailed;
  return MergeStatus::Ok;
}

}  // namespace prt
