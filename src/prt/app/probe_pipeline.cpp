// probe_pipeline.cpp - see probe_pipeline.h.
#include "prt/app/probe_pipeline.h"

#include <cmath>

#include "prt/app/bake_cache.h"
#include "prt/app/pipeline.h"
#include "prt/files/output.h"
#include "prt/files/probe_files.h"
#include "prt/files/settings_json.h"
#include "prt/scene/paths.h"
#include "prt/shade/light.h"

#include <nlohmann/json.hpp>

namespace prt {

namespace {
// The float32 buffer's size for these settings and probes, refused before the bake allocates it.
constexpr uint64_t kMaxProbeBufferBytes = uint64_t(1) << 34;  // 16 GiB
// The scene's bounds as the default grid's, inset by this fraction of their diagonal: probes on the bounds would
// lie on the outermost surfaces (a room's floor), where half their rays start on the surface itself.
constexpr double kBoundsInset = 1e-3;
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
  if (!o.cacheDir.empty() && o.settings.shards > 1) return "--cache bakes all the probes: not with --shard";
  return {};
}

ProbeGrid probeGrid(const ProbePipelineOptions& o, const Bounds& b) {
  ProbeGrid g;
  const double inset = o.boundsGiven ? 0.0 : kBoundsInset * b.diagonal();
  for (size_t a = 0; a < 3; ++a) {
    g.lo[a] = o.boundsGiven ? o.lo[a] : std::min(b.lo[int(a)] + inset, 0.5 * (b.lo[int(a)] + b.hi[int(a)]));
    g.hi[a] = o.boundsGiven ? o.hi[a] : std::max(b.hi[int(a)] - inset, 0.5 * (b.lo[int(a)] + b.hi[int(a)]));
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
  const BakeCache cache(o.cacheDir, o.cacheMaxBytes);
  if (r.error.empty() && !o.cacheDir.empty()) r.error = cache.problem();
  if (!r.error.empty()) return r;
  std::vector<std::array<double, 3>> points;
  if (!o.pointsFile.empty() && !readProbePoints(o.pointsFile, &points, &r.error)) return r;
  Scene scene;
  LoadOptions lo;
  lo.scene = o.scene;
  lo.limits = o.limits;
  lo.assetRoot = o.assetRoot;
  lo.surfaces = surfacesFor(o.settings.bounces, o.settings.albedo);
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
  const bool baked = o.cacheDir.empty() ? bakeProbes(scene, o.settings, points, g, &r.probes, &r.error)
                                        : bakeProbesWithCache(scene, o.settings, points, g, cache, &r.probes, &r.error, &r.notes);
  if (!baked) {
    r.error = o.input + ": " + r.error;
    return r;
  }
  ProbeSettings s = o.settings;
  if (s.lightBands == 0) s.lightBands = s.bands;
  if (!writeProbes(o.output, fileName(o.input), s, r.probes, points, g, r.warnings, &r.error)) return r;
  r.ok = true;
  return r;
}

std::string probeInfo(const StoredProbes& p, const std::string& path) {
  const ProbeResult& r = p.result;
  char line[512];
  std::string out;
  std::snprintf(line, sizeof line, "%s: prtbake-probes, %s (input %s)\n", path.c_str(), p.generator.c_str(), p.input.c_str());
  out += line;
  std::snprintf(line, sizeof line, "conventions:  %s, world frame, +y up; T maps %d light bands to %d radiance bands, %d channel(s)\n",
                basisText().c_str(), r.lightBands, r.bands, r.channels);
  out += line;
  std::snprintf(line, sizeof line, "settings:     samples %d, seed %llu, bounces %d\n", p.settings.samples,
                static_cast<unsigned long long>(p.settings.seed), p.settings.bounces);
  out += line;
  std::snprintf(line, sizeof line, "probes:       %zu (%zu valid, %zu invalid, %zu of them filled)%s\n", r.probes,
                r.probes - r.invalidProbes, r.invalidProbes, r.filledProbes, p.hasGrid ? "" : ", from a point list");
  out += line;
  if (p.hasGrid) {
    std::snprintf(line, sizeof line, "grid:         %d x %d x %d from (%g, %g, %g) to (%g, %g, %g)\n", p.grid.n[0], p.grid.n[1],
                  p.grid.n[2], p.grid.lo[0], p.grid.lo[1], p.grid.lo[2], p.grid.hi[0], p.grid.hi[1], p.grid.hi[2]);
    out += line;
  }
  if (p.sharded) {
    std::snprintf(line, sizeof line, "shard:        %d/%d, probes %zu.. of %zu\n", p.settings.shard, p.settings.shards, r.shard.first,
                  p.sceneProbes);
    out += line;
  }
  double lo = 0, hi = 0, t00lo = 0, t00hi = 0;
  const size_t stride = size_t(r.channels) * size_t(r.bands * r.bands) * size_t(r.lightBands * r.lightBands);
  for (size_t k = 0; k < r.probes; ++k) {
    const double t00 = r.matrices[k * stride];
    t00lo = k == 0 ? t00 : std::min(t00lo, t00);
    t00hi = k == 0 ? t00 : std::max(t00hi, t00);
  }
  for (size_t k = 0; k < r.matrices.size(); ++k) {
    lo = k == 0 ? r.matrices[k] : std::min(lo, double(r.matrices[k]));
    hi = k == 0 ? r.matrices[k] : std::max(hi, double(r.matrices[k]));
  }
  std::snprintf(line, sizeof line, "values:       T_00 in [%.4g, %.4g] (1 in the open), all entries in [%.4g, %.4g]; %llu rays, %.2f s\n",
                t00lo, t00hi, lo, hi, static_cast<unsigned long long>(r.rays), r.seconds);
  out += line;
  if (r.cache.used) {
    std::snprintf(line, sizeof line, "cache:        %zu of %zu probes reused, %zu traced; about %.2f s saved\n", r.cache.reused, r.probes,
                  r.cache.traced, r.cache.secondsSaved);
    out += line;
  }
  for (const std::string& w : p.warnings) out += "warning:      " + w + "\n";
  return out;
}

bool runShadeProbes(const std::string& probesPath, const std::string& lightPath, const std::string& output, std::string* error,
                    std::string* summary) {
  *error = outputClobbersInputProblem({output, bufferPathFor(output)}, {probesPath, lightPath});
  if (error->empty()) *error = manifestNameProblem(output);
  if (!error->empty()) return false;
  StoredProbes probes;
  ShLight light;
  if (!readProbes(probesPath, &probes, error) || !readLight(lightPath, &light, error)) return false;
  LitProbes lit;
  lightProbes(probes.result, light, &lit);
  nlohmann::json j;
  j["format"] = "prtbake-lit-probes";
  j["version"] = 1;
  j["generator"] = generatorName();
  j["probes"] = fileName(probesPath);
  j["light"] = fileName(lightPath);
  j["bands"] = lit.bands;
  j["quantity"] = "radiance";
  j["frame"] = "world";
  j["up"] = "+y";
  j["basis"] = basisJson();
  j["count"] = lit.probes;
  if (probes.hasGrid) j["grid"] = {{"min", probes.grid.lo}, {"max", probes.grid.hi}, {"count", probes.grid.n}};
  j["positions"] = probes.positions;
  j["valid"] = probes.result.valid;
  const std::string bin = bufferPathFor(output);
  const size_t bytes = lit.rgb.size() * sizeof(float);
  j["buffer"] = {{"uri", fileName(bin)}, {"byteLength", bytes}, {"layout", "[probe][coefficient][rgb], float32, little-endian"}};
  const std::string text = j.dump(1) + "\n";
  if (!writeFilesAtomically({FileContent(bin, reinterpret_cast<const char*>(lit.rgb.data()), bytes), FileContent(output, text)}, error))
    return false;
  *summary = std::to_string(lit.probes) + " probes lit by " + fileName(lightPath) + " (" + std::to_string(lit.bands) +
             " bands, RGB radiance) -> " + output + "\n";
  return true;
}

namespace {
// The settings two probe shards (or bakes) must share, as text, "" when they agree.
std::string probeDifference(const StoredProbes& a, const StoredProbes& b) {
  const ProbeSettings &x = a.settings, &y = b.settings;
  if (a.input != b.input) return "input " + b.input + " differs from " + a.input;
  if (x.bands != y.bands || x.lightBands != y.lightBands || a.result.channels != b.result.channels)
    return "bands, lightBands or channels differ";
  if (x.samples != y.samples || x.seed != y.seed) return "samples or seed differ";
  if (x.bounces != y.bounces || (x.bounces > 0 && (x.vertexSamples != y.vertexSamples || x.albedo.source != y.albedo.source ||
                                                   x.albedo.constant != y.albedo.constant)))
    return "bounces, vertexSamples or albedo differ";
  if (a.hasGrid != b.hasGrid || (a.hasGrid && (a.grid.lo != b.grid.lo || a.grid.hi != b.grid.hi || a.grid.n != b.grid.n)))
    return "the grids differ";
  return {};
}
}  // namespace

bool mergeProbeShards(const std::string& output, const std::vector<std::string>& paths, std::string* error) {
  std::vector<StoredProbes> shards(paths.size());
  for (size_t k = 0; k < paths.size(); ++k) {
    if (!readProbes(paths[k], &shards[k], error)) return false;
    if (!shards[k].sharded) {
      *error = paths[k] + ": not a shard (no \"shard\" object)";
      return false;
    }
  }
  const StoredProbes& first = shards[0];
  const int n = first.settings.shards;
  std::vector<int> byIndex(size_t(n), -1);
  for (size_t k = 0; k < shards.size(); ++k) {
    const StoredProbes& s = shards[k];
    std::string bad = s.settings.shards != n ? "a shard of " + std::to_string(s.settings.shards) + ", not " + std::to_string(n)
                                             : probeDifference(first, s);
    if (bad.empty() && s.sceneProbes != first.sceneProbes) bad = "a bake of other probes";
    if (bad.empty() && byIndex[size_t(s.settings.shard)] >= 0) bad = "shard " + std::to_string(s.settings.shard) + " is given twice";
    if (!bad.empty()) {
      *error = paths[k] + ": " + bad;
      return false;
    }
    byIndex[size_t(s.settings.shard)] = int(k);
  }
  for (int i = 0; i < n; ++i)
    if (byIndex[size_t(i)] < 0) {
      *error = "shard " + std::to_string(i) + " of " + std::to_string(n) + " is missing";
      return false;
    }
  ProbeResult r;
  r.bands = first.result.bands;
  r.lightBands = first.result.lightBands;
  r.channels = first.result.channels;
  std::vector<std::array<double, 3>> positions;
  for (int i = 0; i < n; ++i) {
    const StoredProbes& s = shards[size_t(byIndex[size_t(i)])];
    r.matrices.insert(r.matrices.end(), s.result.matrices.begin(), s.result.matrices.end());
    r.valid.insert(r.valid.end(), s.result.valid.begin(), s.result.valid.end());
    r.filled.insert(r.filled.end(), s.result.filled.begin(), s.result.filled.end());
    positions.insert(positions.end(), s.positions.begin(), s.positions.end());
    r.invalidProbes += s.result.invalidProbes;
    r.filledProbes += s.result.filledProbes;
    r.rays += s.result.rays;
    r.seconds += s.result.seconds;
  }
  r.probes = positions.size();
  r.shard = {0, r.probes};
  ProbeSettings settings = first.settings;
  settings.shard = 0;
  settings.shards = 1;
  *error = outputClobbersInputProblem({output, bufferPathFor(output)}, paths);
  if (!error->empty()) return false;
  return writeProbes(output, first.input, settings, r, positions, first.hasGrid ? &first.grid : nullptr, first.warnings, error);
}

ProbeComparison compareProbes(const StoredProbes& a, const StoredProbes& b) {
  ProbeComparison c;
  const ProbeResult &x = a.result, &y = b.result;
  if (x.probes != y.probes)
    c.mismatch = std::to_string(x.probes) + " probes against " + std::to_string(y.probes);
  else if (x.bands != y.bands || x.lightBands != y.lightBands || x.channels != y.channels)
    c.mismatch = "bands, lightBands or channels differ";
  else if (a.positions != b.positions)
    c.mismatch = "the probes' positions differ";
  if (!c.mismatch.empty()) return c;
  const size_t stride = x.probes ? x.matrices.size() / x.probes : 0;
  double sum = 0.0;
  for (size_t k = 0; k < x.matrices.size(); ++k) {
    const double d = std::abs(double(x.matrices[k]) - double(y.matrices[k]));
    sum += d * d;
    if (d > c.maxAbs) {
      c.maxAbs = d;
      c.worstProbe = stride ? k / stride : 0;
    }
  }
  c.rms = x.matrices.empty() ? 0.0 : std::sqrt(sum / double(x.matrices.size()));
  return c;
}

std::string probeCompareText(const ProbeComparison& c, double maxAbs, double rms, size_t probes, const std::string& a, const std::string& b,
                             bool json) {
  const bool pass = c.maxAbs <= maxAbs && c.rms <= rms;
  if (json) {
    const nlohmann::json j = {{"a", a},
                              {"b", b},
                              {"comparable", true},
                              {"maxAbs", c.maxAbs},
                              {"rms", c.rms},
                              {"worstProbe", c.worstProbe},
                              {"tolerance", {{"maxAbs", maxAbs}, {"rms", rms}}},
                              {"pass", pass}};
    return j.dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  }
  char line[512];
  std::snprintf(line, sizeof line, "%zu probes: max-abs %.9g (tolerance %g, probe %zu), rms %.9g (tolerance %g)\n%s\n", probes, c.maxAbs,
                maxAbs, c.worstProbe, c.rms, rms, pass ? "PASS: within tolerance" : "FAIL: outside tolerance");
  return line;
}

}  // namespace prt
