// pipeline.h - the one function behind `prtbake bake`: load, bake, write. The CLI is a thin layer over it;
// the tests, the benchmark and the fuzzer call it too.
#pragma once

#include <string>
#include <vector>

#include "prt/bake.h"
#include "prt/gltf_loader.h"

namespace prt {

struct PipelineOptions {
  std::string input;   // .gltf or .glb
  std::string output;  // OUT.json; OUT.bin is written beside it
  BakeSettings settings;
  LoadLimits limits;
};

struct PipelineResult {
  bool ok = false;
  std::string error;                  // names the file and the problem when !ok
  std::vector<std::string> warnings;  // loader and bake findings, also recorded in the manifest
  BakeResult bake;                    // empty when !ok
};

// Loads options.input, bakes it and writes options.output atomically. Nothing is written unless the whole
// bake succeeded. progress may be null.
PipelineResult runBakePipeline(const PipelineOptions& options, BakeProgress* progress = nullptr);

}  // namespace prt
