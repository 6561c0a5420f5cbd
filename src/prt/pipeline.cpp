// pipeline.cpp - see pipeline.h.
#include "prt/pipeline.h"

#include "prt/output.h"

namespace prt {

PipelineResult runBakePipeline(const PipelineOptions& options, BakeProgress* progress) {
  PipelineResult r;
  const std::string bad = validateSettings(options.settings);
  if (!bad.empty()) {
    r.error = bad;
    return r;
  }
  Scene scene;
  LoadOptions lo;
  lo.scene = options.settings.scene;
  lo.limits = options.limits;
  if (!loadGltf(options.input, lo, &scene, &r.error)) return r;
  r.warnings = scene.warnings;
  if (scene.instances.empty()) {
    r.error = options.input + ": the scene has no triangle primitives to bake";
    return r;
  }
  if (!bake(scene, options.settings, &r.bake, &r.error, progress)) {
    r.error = options.input + ": " + r.error;
    r.bake = BakeResult();
    return r;
  }
  if (r.bake.unbakeableVertices)
    r.warnings.push_back(std::to_string(r.bake.unbakeableVertices) +
                         " vertex(es) have no usable normal (not on any non-degenerate triangle): zero transfer");
  const size_t slash = options.input.find_last_of('/');
  const std::string inputName = slash == std::string::npos ? options.input : options.input.substr(slash + 1);
  if (!writeBake(options.output, inputName, options.settings, r.bake, r.warnings, &r.error)) {
    r.bake = BakeResult();
    return r;
  }
  r.ok = true;
  return r;
}

}  // namespace prt
