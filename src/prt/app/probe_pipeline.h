// probe_pipeline.h - `prtbake probes`: load a glTF, place the probes, bake them (probes.h), write PROBES.json
// and PROBES.bin (probe_files.h) atomically.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "prt/bake/probes.h"
#include "prt/files/probe_files.h"
#include "prt/gltf/gltf_loader.h"
#include "prt/shade/probe_light.h"

namespace prt {

struct ProbePipelineOptions {
  std::string input;       // .gltf or .glb
  std::string output;      // PROBES.json; PROBES.bin beside it
  std::string pointsFile;  // --points: the probes at these points (probe_files.h), instead of a grid
  ProbeSettings settings;
  // The grid: --grid NX NY NZ points spanning the bounds, or --spacing S (points S apart, centred in the bounds,
  // at least one an axis); the bounds are --bounds, else the scene's world bounds inset by 1e-3 of their
  // diagonal (off the outermost surfaces).
  std::array<int, 3> count{0, 0, 0};
  double spacing = 0.0;
  bool boundsGiven = false;
  std::array<double, 3> lo{}, hi{};
  int scene = -1;
  LoadLimits limits;
  std::string assetRoot;
  std::string cacheDir;        // non-empty: bake through this cache (bake_cache.h, --cache; not with shards)
  uint64_t cacheMaxBytes = 0;  // its size limit (--cache-max-size; 0: none)
};

struct ProbePipelineResult {
  bool ok = false;
  std::string error;                  // names the file and the problem when !ok
  std::vector<std::string> warnings;  // the loader's, also recorded in the manifest
  std::vector<std::string> notes;     // the cache's findings (unsound entries): for the user, not recorded
  ProbeResult probes;
};

// Empty, or what is wrong with the options themselves (exit 2 in the CLI), before any file is read.
std::string probeOptionsProblem(const ProbePipelineOptions& options);

// The probes' grid for the options and the scene's bounds (options with a point file: none).
ProbeGrid probeGrid(const ProbePipelineOptions& options, const Bounds& sceneBounds);

ProbePipelineResult runProbesPipeline(const ProbePipelineOptions& options);

// `prtbake merge OUT.json SHARD...` for probe bakes: the shards (any order) of one probe bake, checked (all of
// them once, the same input, settings, channels, grid and probe count) and concatenated in index order into the
// whole bake, byte-identical to it but for stats.seconds (the sum). False with *error naming the file and the
// problem; nothing is written unless the merge succeeds.
bool mergeProbeShards(const std::string& output, const std::vector<std::string>& shards, std::string* error);

// `prtbake compare A.json B.json` for probe bakes: the same probes (count, positions), bands, light bands and
// channels, else `mismatch`; the largest absolute and the RMS difference of the matrices' entries, and the probe
// that differs most.
struct ProbeComparison {
  std::string mismatch;
  double maxAbs = 0.0, rms = 0.0;
  size_t worstProbe = 0;
};
ProbeComparison compareProbes(const StoredProbes& a, const StoredProbes& b);
// Its report: text ("N probes: max-abs ..., PASS/FAIL") or JSON ({a, b, comparable, maxAbs, rms, worstProbe, tolerance, pass}).
std::string probeCompareText(const ProbeComparison& c, double maxAbs, double rms, size_t probes, const std::string& a, const std::string& b,
                             bool json);

// `prtbake info PROBES.json`: the conventions, settings, counts (valid, invalid, filled) and each matrix entry's range.
std::string probeInfo(const StoredProbes& probes, const std::string& manifestPath);
// `prtbake shade --probes PROBES.json --light LIGHT.json -o LIT.json`: the probes lit by a distant light, each
// probe's incident radiance L_in_i = sum_j T_ij l_j (RGB; a one-channel T for each of the light's channels;
// lightProbes, probe_light.h), N = bands coefficients.
// LIT.json ("format": "prtbake-lit-probes", version 1): "probes" and "light" (the files' names), "bands",
// "quantity": "radiance", "frame": "world", "up": "+y", "basis", "count", "grid" (as the probes'), "positions",
// "valid", "buffer" {"uri", "byteLength", "layout"}; LIT.bin float32 little-endian [probe][coefficient][rgb].
// three.js's SphericalHarmonics3 (LightProbe, LightProbeGrid) holds the same radiance coefficients, in the same
// order, without the Condon-Shortley phase: negate those with odd m. Written atomically.
bool runShadeProbes(const std::string& probesPath, const std::string& lightPath, const std::string& output, std::string* error,
                    std::string* summary);

}  // namespace prt
