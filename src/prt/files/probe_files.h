// probe_files.h - a probe bake on disk (probes.h), and the point lists `prtbake probes --points` reads.
//
// PROBES.json: {"format": "prtbake-probes", "version": 1, "generator", "input", "basis" (the project's SH, as a
// transfer manifest's), "frame": "world", "up": "+y", "quantity": "radiance-transfer", "bands" (N: incident
// radiance), "lightBands" (M: the distant light), "channels" (1, or 3 with bounces off coloured surfaces),
// "samples", "seed", "bounces" (with "vertexSamples" and "albedo" when > 0), "probes" (the count), "grid"
// ({"min", "max", "count": [nx, ny, nz]}, x fastest) or none for a point list, "positions" ([[x, y, z], ...],
// world), "valid" ([0 or 1, ...]: 0 inside geometry), "filled" ([0 or 1, ...]: an invalid probe given its valid
// face neighbours' mean), "buffer": {"uri", "byteLength", "componentType": "float32", "layout"}, "stats":
// {"rays", "seconds", "invalidProbes", "filledProbes"}, "warnings"}. PROBES.bin: float32 little-endian,
// [probe][channel][i][j], N^2 x M^2 a probe and channel: incident radiance coefficient i = sum_j T_ij l_j.
// Written atomically (output.h), both files or neither.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "prt/bake/probes.h"

namespace prt {

constexpr int kProbeManifestVersion = 1;

bool writeProbes(const std::string& manifestPath, const std::string& inputName, const ProbeSettings& settings, const ProbeResult& result,
                 const std::vector<std::array<double, 3>>& points, const ProbeGrid* grid, const std::vector<std::string>& warnings,
                 std::string* error);

// A probe bake as stored (readProbes): its settings (those the manifest records; threads and shards at their
// defaults) and result, the probes' positions and grid, and the record's own fields.
struct StoredProbes {
  ProbeSettings settings;
  ProbeResult result;  // matrices, valid, filled, counts and stats (a shard's: only its probes)
  std::vector<std::array<double, 3>> positions;
  bool hasGrid = false;
  ProbeGrid grid;
  std::string generator, input;
  std::vector<std::string> warnings;
  bool sharded = false;
  size_t sceneProbes = 0;  // all probes of the bake (the shard's count when not sharded)
};
// Reads and validates PROBES.json and its buffer (untrusted: every field for its type and range, the buffer's
// size, finite values). False with *error naming the file and the problem.
bool readProbes(const std::string& manifestPath, StoredProbes* out, std::string* error);
// The manifest's "format" field ("" when the file is not a JSON object with one), without reading the rest.
std::string manifestFormat(const std::string& path);

// A --points file: a JSON array of [x, y, z] (finite numbers, world coordinates), at most kMaxProbes of them, in
// a file of at most kMaxPointsFileBytes. False with *error naming the file and the problem.
constexpr size_t kMaxProbes = size_t(1) << 24;
constexpr uint64_t kMaxPointsFileBytes = uint64_t(1) << 30;
bool readProbePoints(const std::string& path, std::vector<std::array<double, 3>>* points, std::string* error);

}  // namespace prt
