// probe_pipeline.cpp - see probe_pipeline.h.
#include "prt/app/probe_pipeline.h"

#include <cmath>

#include "prt/files/output.h"
#include "prt/files/probe_files.h"
#include "prt/scene/paths.h"

namespace prt {

namespace {
// The float32 buffer's size for these settings and probes, refused before the bake allocates it.
constexpr uint64_t kMaxProbeBufferBytes = uint64_t(1) << 34;  // 16 GiB
uint64_t probeBytes(const ProbeSettings& s, uint64_t probes, int channels) {
  const uint64_t m = uint64_t(s.lightBands == 0 ? s.bands : s.lightBands);
  return probes * uint64_t(channels) * uint64_t(s.bands) * uint64_t(s.bands) * m * m * 4u;
}
}  // namespace

std::string probeOptionsProblem(const ProbePipelineOptions& o) {
  std::string bad = probeSettingsProblem(o.settings);
  if (!bad.empty()) return bad;
  if (o.output.empty()) return "-o: empty file name";
  if ((bad = manifestNameProblem(o.output)).empty()) bad = doubledOutputProblem({o.output, bufferPathFor(o.output)});
  if (bad.empty()) bad = outputClobbersInputProblem({o.output, bufferPathFor(o.output)}, {o.input});
  if (!bad.empty()) return bad;
  const bool counts = o.count[0] != 0 || o.count[1] != 0 || o.count[2] != 0, grid = counts || o.spacing != 0.0;
  if (o.pointsFile.empty() == !grid) return "give the probes' places: --grid NX NY NZ or --spacing S (a grid), or --points FILE";
  if (counts && o.spacing != 0.0) return "--grid and --spacing: give one of them";
  if (!o.pointsFile.empty() && o.boundsGiven) return "--bounds applies to a grid (--grid or --spacing), not to --points";
  for (int a = 0; a < 3; ++a) {
    if (counts && (o.count[size_t(a)] < 1 || o.count[size_t(a)] > 4096)) return "--grid: each count must be between 1 and 4096";
    if (o.boundsGiven && !(std::isfinite(o.lo[size_t(a)]) && std::isfinite(o.hi[size_t(a)]) && o.lo[size_t(a)] <= o.hi[size_t(a)]))
      return "--bounds X0 Y0 Z0 X1 Y1 Z1: finite, with X0 <= X1, Y0 <= Y1, Z0 <= Z1";
  }
  if (o.spacing < 0.0 || !std::isfinite(o.spacing)) return "--spacing must be a finite number > 0";
  return {};
}

ProbeGrid probeGrid(const ProbePipelineOptions& o, const Bounds& b) {
  ProbeGrid g;
  for (size_t a = 0; a < 3; ++a) {
    g.lo[a] = o.boundsGiven ? o.lo[a] : b.lo[int(a)];
    g.hi[a] = o.boundsGiven ? o.hi[a] : b.hi[int(a)];
    g.n[a] = o.count[a];
    if (o.spacing > 0.0) {  // S apart, centred in the bounds
      const double extent = g.hi[a] - g.lo[a], n = std::floor(extent / o.spacing) + 1.0;
      g.n[a] = n > 4096.0 ? 4097 : int(n);
      const double used = (g.n[a] - 1) * o.spacing, mid = 0.5 * (g.lo[a] + g.hi[a]);
      g.lo[a] = mid - 0.5 * used;
      g.hi[a] = mid + 0.5 * used;
    }
  }
  return g;
}

ProbePipelineResult runProbesPipeline(const ProbePipelineOptions& o) {
  ProbePipelineResult r;
  r.error = probeOptionsProblem(o);
  if (r.error.empty()) r.error = outputsWritableProblem({o.output, bufferPathFor(o.output)});
  if (!r.error.empty()) return r;
  std::vector<std::array<double, 3>> points;
  if (!o.pointsFile.empty() && !readProbePoints(o.pointsFile, &points, &r.error)) return r;
  Scene scene;
  LoadOptions lo;
  lo.scene = o.scene;
  lo.limits = o.limits;
  lo.assetRoot = o.assetRoot;
  lo.surfaces = o.settings.bounces > 0 && o.settings.albedo.source != AlbedoSource::Constant ? Surfaces::All : Surfaces::Cutouts;
  if (!loadGltf(o.input, lo, &scene, &r.error)) return r;
  r.warnings = scene.warnings;
  if (scene.instances.empty()) {
    r.error = o.input + ": the scene has no triangle primitives";
    return r;
  }
  const std::string clash = outputClobbersInputProblem({o.output, bufferPathFor(o.output)}, scene.files);
  if (!clash.empty()) {
    r.error = clash;
    return r;
  }
  ProbeGrid grid;
  if (points.empty()) {
    grid = probeGrid(o, worldBounds(scene));
    if (grid.n[0] > 4096 || grid.n[1] > 4096 || grid.n[2] > 4096) {
      r.error = "--spacing " + std::to_string(o.spacing) + " makes more than 4096 probes along an axis of the bounds";
      return r;
    }
    const uint64_t count = uint64_t(grid.n[0]) * uint64_t(grid.n[1]) * uint64_t(grid.n[2]);
    if (count > kMaxProbes) {
      r.error = "the grid has " + std::to_string(count) + " probes, over the limit of " + std::to_string(kMaxProbes);
      return r;
    }
    points = gridPoints(grid);
  }
  const uint64_t bytes = probeBytes(o.settings, points.size(), o.settings.bounces > 0 ? 3 : 1);
  if (bytes > kMaxProbeBufferBytes) {
    r.error = std::to_string(points.size()) + " probes need " + std::to_string(bytes >> 20) + " MiB of transfer matrices (" +
              "channels x bands^2 x lightBands^2 floats a probe), over the limit of " + std::to_string(kMaxProbeBufferBytes >> 20) + " MiB";
    return r;
  }
  const ProbeGrid* g = o.pointsFile.empty() ? &grid : nullptr;
  if (!bakeProbes(scene, o.settings, points, g, &r.probes, &r.error)) {
    r.error = o.input + ": " + r.error;
    return r;
  }
  ProbeSettings s = o.settings;
  if (s.lightBands == 0) s.lightBands = s.bands;
  if (!writeProbes(o.output, fileName(o.input), s, r.probes, points, g, r.warnings, &r.error)) return r;
  r.ok = true;
  return r;
}

}  // namespace prt
