// probe_pipeline.h - `prtbake probes`: load a glTF, place the probes, bake them (probes.h), write PROBES.json
// and PROBES.bin (probe_files.h) atomically.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "prt/bake/probes.h"
#include "prt/gltf/gltf_loader.h"

namespace prt {

struct ProbePipelineOptions {
  std::string input;       // .gltf or .glb
  std::string output;      // PROBES.json; PROBES.bin beside it
  std::string pointsFile;  // --points: the probes at these points (probe_files.h), instead of a grid
  ProbeSettings settings;
  // The grid: --grid NX NY NZ points spanning the bounds, or --spacing S (points S apart, centred in the bounds,
  // at least one an axis); the bounds are --bounds, else the scene's world bounds.
  std::array<int, 3> count{0, 0, 0};
  double spacing = 0.0;
  bool boundsGiven = false;
  std::array<double, 3> lo{}, hi{};
  int scene = -1;
  LoadLimits limits;
  std::string assetRoot;
};

struct ProbePipelineResult {
  bool ok = false;
  std::string error;                  // names the file and the problem when !ok
  std::vector<std::string> warnings;  // the loader's, also recorded in the manifest
  ProbeResult probes;
};

// Empty, or what is wrong with the options themselves (exit 2 in the CLI), before any file is read.
std::string probeOptionsProblem(const ProbePipelineOptions& options);

// The probes' grid for the options and the scene's bounds (options with a point file: none).
ProbeGrid probeGrid(const ProbePipelineOptions& options, const Bounds& sceneBounds);

ProbePipelineResult runProbesPipeline(const ProbePipelineOptions& options);

}  // namespace prt
