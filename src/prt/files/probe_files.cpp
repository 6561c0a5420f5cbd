// probe_files.cpp - see probe_files.h.
#include "prt/files/probe_files.h"

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "prt/files/output.h"
#include "prt/files/settings_json.h"
#include "prt/scene/input_file.h"
#include "prt/scene/paths.h"

namespace prt {

using nlohmann::json;

bool writeProbes(const std::string& manifestPath, const std::string& inputName, const ProbeSettings& s, const ProbeResult& r,
                 const std::vector<std::array<double, 3>>& points, const ProbeGrid* grid, const std::vector<std::string>& warnings,
                 std::string* error) {
  *error = manifestNameProblem(manifestPath);
  if (!error->empty()) return false;
  const std::string binPath = bufferPathFor(manifestPath);
  const size_t bytes = r.matrices.size() * sizeof(float);
  json j;
  j["format"] = "prtbake-probes";
  j["version"] = kProbeManifestVersion;
  j["generator"] = generatorName();
  j["input"] = inputName;
  j["basis"] = basisJson();
  j["frame"] = "world";
  j["up"] = "+y";
  j["quantity"] = "radiance-transfer";
  j["bands"] = r.bands;
  j["lightBands"] = r.lightBands;
  j["channels"] = r.channels;
  j["samples"] = s.samples;
  j["seed"] = s.seed;
  j["bounces"] = s.bounces;
  if (s.bounces > 0) {
    j["vertexSamples"] = s.vertexSamples;
    j["albedo"] = {{"source", toString(s.albedo.source)}};
    if (s.albedo.source == AlbedoSource::Constant) j["albedo"]["constant"] = s.albedo.constant;
  }
  j["probes"] = r.probes;
  if (grid) j["grid"] = {{"min", grid->lo}, {"max", grid->hi}, {"count", grid->n}};
  json positions = json::array();
  for (size_t k = 0; k < r.probes; ++k) positions.push_back(points[r.shard.first + k]);
  j["positions"] = std::move(positions);
  j["valid"] = r.valid;
  j["filled"] = r.filled;
  j["buffer"] = {{"uri", fileName(binPath)},
                 {"byteLength", bytes},
                 {"componentType", "float32"},
                 {"layout", "probe-major: [probe][channel][i][j], i the incident radiance's coefficient, j the light's, little-endian"}};
  j["stats"] = {{"rays", r.rays}, {"seconds", r.seconds}, {"invalidProbes", r.invalidProbes}, {"filledProbes", r.filledProbes}};
  if (s.shards > 1) j["shard"] = {{"index", s.shard}, {"count", s.shards}, {"firstProbe", r.shard.first}, {"sceneProbes", points.size()}};
  j["warnings"] = warnings;
  const std::string text = j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  return writeFilesAtomically(
      {FileContent(binPath, reinterpret_cast<const char*>(r.matrices.data()), bytes), FileContent(manifestPath, text)}, error);
}

bool readProbePoints(const std::string& path, std::vector<std::array<double, 3>>* points, std::string* error) {
  std::string data;
  if (!readInputFile(path, "--points", kMaxPointsFileBytes, &data, error)) return false;
  const json j = json::parse(data, nullptr, false);
  if (j.is_discarded()) {
    *error = path + ": not JSON";
    return false;
  }
  if (!j.is_array() || j.empty()) {
    *error = path + ": not a non-empty JSON array of [x, y, z] points";
    return false;
  }
  if (j.size() > kMaxProbes) {
    *error = path + ": " + std::to_string(j.size()) + " points, over the limit of " + std::to_string(kMaxProbes);
    return false;
  }
  points->clear();
  for (size_t k = 0; k < j.size(); ++k) {
    const json& p = j[k];
    bool ok = p.is_array() && p.size() == 3;
    std::array<double, 3> x{};
    for (size_t a = 0; ok && a < 3; ++a) {
      ok = p[a].is_number() && std::isfinite(p[a].get<double>());
      if (ok) x[a] = p[a].get<double>();
    }
    if (!ok) {
      *error = path + ": point " + std::to_string(k) + " is not [x, y, z] of finite numbers";
      return false;
    }
    points->push_back(x);
  }
  return true;
}

}  // namespace prt
