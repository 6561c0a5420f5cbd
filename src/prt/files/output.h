// output.h - the bake's files: the JSON manifest (format "prtbake-transfer", version 1) and the
// coefficient buffer beside it, written atomically; and reading them back.
//
// OUT.json is the manifest; its "buffer.uri" names OUT.bin (the manifest's name with .json replaced by .bin,
// relative to the manifest's folder). The buffer is float32, little-endian, vertex-major:
// [vertex][channel][coefficient], vertices in the order of "instances", each instance's vertices in the
// order of its primitive's POSITION accessor. Every field is documented in the README.
//
// Two files with the same path are refused (nothing is written).
// Atomicity: every file is first written to a temporary file in its destination folder, then all are
// renamed into place, the manifest last, only when everything was written. On any failure the temporary
// files are removed and an existing previous output is left as it was.
#pragma once

#include <string>
#include <vector>

#include "prt/bake/bake.h"

namespace prt {

constexpr int kManifestVersion = 1;

struct FileContent {
  std::string path;
  const char* data;
  size_t size;
  FileContent(std::string p, const std::string& bytes) : path(std::move(p)), data(bytes.data()), size(bytes.size()) {}
  FileContent(std::string p, const char* d, size_t n) : path(std::move(p)), data(d), size(n) {}
};
// Writes every file to a temporary file beside it, then renames them into place in order. Fails, writing
// nothing, on an empty name, two files with one name, or a destination that is a directory; if a rename
// fails halfway, the files already renamed are put back as they were (previous outputs are held as hard
// links until the end), so the set is replaced whole or not at all.
bool writeFilesAtomically(const std::vector<FileContent>& files, std::string* error);

// Empty, or why one of these outputs could not be written, found before the work that makes them (a bake
// can take minutes): an empty name or one ending in '/', a destination that is a directory, or a folder that
// does not exist, is not a folder or may not be written to (access(2): permissions, a read-only file system).
// The write itself checks again; this only makes such an error come first.
std::string outputsWritableProblem(const std::vector<std::string>& outputs);

// Empty, or "X: two outputs would be written to this one file" for the first output whose name (sameFileName)
// is also another's.
std::string doubledOutputProblem(const std::vector<std::string>& outputs);

// Whether two paths name the same file by their names alone (absolute, lexically normalised), existing or not.
bool sameFileName(const std::string& a, const std::string& b);

// The first output that is (the same file as, by std::filesystem::equivalent) one of the inputs, as a
// message naming both; empty when none is. Outputs that do not exist yet are never inputs.
std::string outputClobbersInputProblem(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs);

// OUT.bin for OUT.json (and OUT.json.bin for a manifest path without the .json extension).
std::string bufferPathFor(const std::string& manifestPath);
// The same rule for any file beside the manifest: OUT + suffix (the manifest's path without .json).
std::string manifestSiblingPath(const std::string& manifestPath, const std::string& suffix);
// Empty, or why a bake cannot be written under manifestPath: the manifest names its buffer in JSON text,
// which must be UTF-8, so a buffer file name that is not UTF-8 could not be recorded (a file name is bytes).
std::string manifestNameProblem(const std::string& manifestPath);

// Writes the manifest and the buffer. inputName is recorded as given (the input file's name).
bool writeBake(const std::string& manifestPath, const std::string& inputName, const BakeSettings& settings, const BakeResult& result,
               const std::vector<std::string>& warnings, std::string* error);

// A shard of a sharded bake (bake.h, shardRange). Its manifest has every field of a full one and describes
// the whole scene ("instances"), plus a "shard" object with these fields; "stats" and the buffer cover only
// the shard's vertices. `prtbake merge` (shard.h) checks them before assembling the shards.
struct ShardInfo {
  int index = 0, count = 1;
  size_t firstVertex = 0, vertexCount = 0;  // the shard's range of the scene's vertices, in instance order
  size_t sceneVertices = 0;                 // all vertices of the scene
  int scene = -1;                           // the --scene setting
  std::string sceneDigest;                  // of the loaded geometry (shard.h): the same input on every machine
  std::vector<std::string> sceneWarnings;   // the loader's and the UV checks' warnings, from which merge rebuilds "warnings"
};

// What else goes into the same atomic write: a shard object for the manifest, and further files (the baked
// glTF), renamed into place before the manifest.
struct BakeWriteExtras {
  const ShardInfo* shard = nullptr;
  std::vector<FileContent> files;
};
bool writeBake(const std::string& manifestPath, const std::string& inputName, const BakeSettings& settings, const BakeResult& result,
               const std::vector<std::string>& warnings, const BakeWriteExtras& extras, std::string* error);

// A bake as stored: the settings it was made with and its result, as its manifest, buffer and lightmaps
// record them, plus the record's own fields. readBake fills it from disk; storedBake makes one of a bake in
// memory (render, error and the tests shade a bake they have just made).
struct StoredBake {
  BakeSettings settings;  // as recorded (resolved): threads and shards at their defaults
  BakeResult result;      // bands, channels, instances, coefficients (a shard's: only its vertices), lightmaps, stats
  int version = kManifestVersion;
  std::string generator, input;
  std::vector<std::string> warnings;
  bool sharded = false;  // the manifest has a "shard" object
  ShardInfo shard;       // when sharded
  // The files it was read from (empty for a bake in memory).
  std::string bufferUri, bufferPath;  // the buffer's name in the manifest, and that name beside the manifest
  uint64_t bufferBytes = 0;
  std::vector<std::string> lightmapUris;  // the lightmaps' files, beside the manifest
};
StoredBake storedBake(const BakeSettings& settings, BakeResult result);

// Reads and validates a manifest and its buffer. Returns false with *error naming the file and the problem.
bool readBake(const std::string& manifestPath, StoredBake* out, std::string* error);

}  // namespace prt
