// shard.h - sharded bakes, for scenes too big for one machine: bake with BakeSettings::shard/shards (the
// vertex ranges are defined by shardRange in bake.h), then assemble the shards with mergeShards.
//
// A shard's manifest (output.h, ShardInfo) describes the whole scene and records its index, the shard count,
// its vertex range, the --scene setting, a digest of the loaded geometry and the loader's warnings. Merging
// checks that the shards are exactly 0..N-1 of one bake (same input geometry, settings and conventions, each
// index once, each range the one shardRange gives) and writes, through the same writeBake as a single bake,
// a manifest and buffer byte-identical to the single-machine bake's, except stats.seconds (the sum of the
// shards' seconds).
#pragma once

#include <string>
#include <vector>

#include "prt/gltf/gltf_loader.h"
#include "prt/scene/scene.h"

namespace prt {

// The most shards a bake may be cut into (a merge allocates per shard index).
constexpr int kMaxShards = 1 << 16;

// Parses "I/N" (0 <= I < N <= kMaxShards, decimal) into *index and *count; false with *error on anything else.
bool parseShard(const std::string& text, int* index, int* count, std::string* error);

// BadOptions: the options themselves are wrong (mergeOptionsProblem); BadInput: a file read cannot be used;
// WriteFailed: an output cannot be written.
enum class MergeStatus { Ok, BadOptions, BadInput, WriteFailed };

// Reads the shard manifests, checks them and writes outputManifest (and its buffer) atomically. On failure
// *error names the file and the problem; BadInput: a shard is unreadable or the shards do not form one bake;
// WriteFailed: the output could not be written. Nothing is written unless the merge succeeds. Refused: unreadable,
// duplicate or missing shards (the first 20 missing listed), shards that differ in input, geometry (sceneDigest,
// FNV-1a of the geometry) or any identity setting; an output that is a shard or the input is BadOptions (exit 2);
// at most 65,536 shards.
MergeStatus mergeShards(const std::string& outputManifest, const std::vector<std::string>& shardManifests, std::string* error);

// The same, and optionally the baked glTF of the merged bake (gltf_baked.h), written atomically with it. The
// glTF needs the input the shards were baked from: it is loaded again (with the shards' --scene) and its
// geometry must have the shards' sceneDigest (else BadInput). The result is byte-identical to
// `prtbake bake INPUT -o OUT.json --gltf OUT.glb` on one machine.
struct MergeOptions {
  std::string output;               // the merged manifest OUT.json
  std::vector<std::string> shards;  // every shard's manifest, in any order
  std::string gltfOutput;           // optional: OUT.glb or OUT.gltf
  bool gltfStored = false;          // BakedGltfInput::storedCoefficients
  std::string input;                // required with gltfOutput
  std::string assetRoot;            // LoadOptions::assetRoot of input
  LoadLimits limits;
};
MergeStatus mergeShards(const MergeOptions& options, std::string* error);
// Empty, or what is wrong with the options before any file is read: --gltf without --input or of a name
// that is not .glb/.gltf, no shards, an output name the manifest cannot record or named twice.
std::string mergeOptionsProblem(const MergeOptions& options);

}  // namespace prt
