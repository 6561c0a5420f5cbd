// probe_files.cpp - see probe_files.h.
#include "prt/files/probe_files.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "prt/files/json_read.h"
#include "prt/scene/input_error.h"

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
  if (r.cache.used) j["stats"]["cache"] = {{"reused", r.cache.reused}, {"traced", r.cache.traced}, {"secondsSaved", r.cache.secondsSaved}};
  if (s.shards > 1) j["shard"] = {{"index", s.shard}, {"count", s.shards}, {"firstProbe", r.shard.first}, {"sceneProbes", points.size()}};
  j["warnings"] = warnings;
  const std::string text = j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  return writeFilesAtomically(
      {FileContent(binPath, reinterpret_cast<const char*>(r.matrices.data()), bytes), FileContent(manifestPath, text)}, error);
}

namespace {

std::array<double, 3> point3(const json& p, const std::string& where) {
  if (!p.is_array() || p.size() != 3) throwInputError(where + " is not [x, y, z]");
  std::array<double, 3> x{};
  for (size_t a = 0; a < 3; ++a) {
    if (!p[a].is_number() || !std::isfinite(p[a].get<double>())) throwInputError(where + " is not [x, y, z] of finite numbers");
    x[a] = p[a].get<double>();
  }
  return x;
}

std::vector<uint8_t> flags(const json& j, const char* key, size_t count) {
  const json& a = jsonread::field(j, "", key);
  if (!a.is_array() || a.size() != count) throwInputError(std::string(key) + " must be an array of " + std::to_string(count) + " 0 or 1");
  std::vector<uint8_t> out;
  for (const json& v : a) {
    if (!v.is_number_integer() || (v.get<int64_t>() != 0 && v.get<int64_t>() != 1))
      throwInputError(std::string(key) + " must be an array of " + std::to_string(count) + " 0 or 1");
    out.push_back(uint8_t(v.get<int64_t>()));
  }
  return out;
}

void readProbeManifest(const json& j, StoredProbes* out) {
  using namespace jsonread;
  if (!j.is_object() || !j.contains("format") || j["format"] != "prtbake-probes") throwInputError("not a prtbake-probes manifest");
  if (integer(j, "", "version", 0, INT32_MAX) != kProbeManifestVersion) throwInputError("probe manifest version not supported");
  out->generator = text(j, "", "generator");
  out->input = text(j, "", "input");
  oneOf(j, "", "frame", {"world"});
  oneOf(j, "", "quantity", {"radiance-transfer"});
  if (field(j, "", "basis") != basisJson()) throwInputError("basis is not " + basisText());
  ProbeSettings& s = out->settings;
  ProbeResult& r = out->result;
  s.bands = r.bands = int(integer(j, "", "bands", 1, kMaxBands));
  s.lightBands = r.lightBands = int(integer(j, "", "lightBands", 1, kMaxBands));
  r.channels = int(integer(j, "", "channels", 1, 3));
  s.samples = int(integer(j, "", "samples", 1, kMaxProbeSamples));
  s.seed = unsignedInteger(j, "", "seed", UINT64_MAX);
  s.bounces = int(integer(j, "", "bounces", 0, kMaxBounces));
  if (r.channels == 2 || (r.channels == 3 && s.bounces == 0)) throwInputError("channels must be 1, or 3 with bounces");
  if (s.bounces > 0) {
    s.vertexSamples = int(integer(j, "", "vertexSamples", 1, kMaxSamples));
    const json& a = field(j, "", "albedo");
    fromString(oneOf(a, "albedo", "source", valueNames<AlbedoSource>()), &s.albedo.source);
    if (s.albedo.source == AlbedoSource::Constant) s.albedo.constant = nonNegative(a, "albedo", "constant");
  }
  r.probes = size_t(integer(j, "", "probes", 0, int64_t(kMaxProbes)));
  const json& pos = field(j, "", "positions");
  if (!pos.is_array() || pos.size() != r.probes) throwInputError("positions must hold probes (" + std::to_string(r.probes) + ") points");
  for (size_t k = 0; k < pos.size(); ++k) out->positions.push_back(point3(pos[k], "positions[" + std::to_string(k) + "]"));
  r.valid = flags(j, "valid", r.probes);
  r.filled = flags(j, "filled", r.probes);
  for (size_t k = 0; k < r.probes; ++k) {
    if (r.filled[k] && r.valid[k]) throwInputError("probe " + std::to_string(k) + " is valid and filled");
    r.invalidProbes += r.valid[k] ? 0 : 1;
    r.filledProbes += r.filled[k];
  }
  if (j.contains("grid")) {
    const json& g = j["grid"];
    out->hasGrid = true;
    out->grid.lo = point3(field(g, "grid", "min"), "grid.min");
    out->grid.hi = point3(field(g, "grid", "max"), "grid.max");
    const json& n = field(g, "grid", "count");
    if (!n.is_array() || n.size() != 3) throwInputError("grid.count is not [nx, ny, nz]");
    for (size_t a = 0; a < 3; ++a) {
      if (!n[a].is_number_integer() || n[a].get<int64_t>() < 1 || n[a].get<int64_t>() > 4096)
        throwInputError("grid.count is not [nx, ny, nz]");
      out->grid.n[a] = int(n[a].get<int64_t>());
    }
  }
  out->sceneProbes = r.probes;
  r.shard = {0, r.probes};
  if (j.contains("shard")) {
    const json& sh = j["shard"];
    out->sharded = true;
    s.shards = int(integer(sh, "shard", "count", 1, INT32_MAX));
    s.shard = int(integer(sh, "shard", "index", 0, s.shards - 1));
    out->sceneProbes = size_t(integer(sh, "shard", "sceneProbes", 0, int64_t(kMaxProbes)));
    r.shard.first = size_t(integer(sh, "shard", "firstProbe", 0, int64_t(out->sceneProbes)));
    if (r.shard.first + r.probes > out->sceneProbes || shardRange(out->sceneProbes, s.shard, s.shards).first != r.shard.first ||
        shardRange(out->sceneProbes, s.shard, s.shards).count != r.probes)
      throwInputError("the shard's probe range is not shard " + std::to_string(s.shard) + " of " + std::to_string(s.shards));
  }
  if (out->hasGrid && uint64_t(out->grid.n[0]) * uint64_t(out->grid.n[1]) * uint64_t(out->grid.n[2]) != out->sceneProbes)
    throwInputError("grid.count does not multiply to the probes");
  const json& st = field(j, "", "stats");
  r.rays = unsignedInteger(st, "stats", "rays", UINT64_MAX);
  if (r.rays != uint64_t(r.probes) * uint64_t(s.samples)) throwInputError("stats.rays is not probes x samples");
  r.seconds = nonNegative(st, "stats", "seconds");
  if (st.contains("cache")) {
    const json& c = field(st, "stats", "cache");
    r.cache.used = true;
    r.cache.reused = size_t(unsignedInteger(c, "stats.cache", "reused", r.probes));
    r.cache.traced = size_t(unsignedInteger(c, "stats.cache", "traced", r.probes));
    r.cache.secondsSaved = nonNegative(c, "stats.cache", "secondsSaved");
    if (r.cache.reused + r.cache.traced != r.probes) throwInputError("stats.cache's reused and traced do not add up to the probes");
  }
  out->warnings = strings(j, "", "warnings");
}

void readProbeBuffer(const json& j, const std::string& manifestPath, StoredProbes* out) {
  using namespace jsonread;
  ProbeResult& r = out->result;
  const uint64_t expected =
      uint64_t(r.probes) * uint64_t(r.channels) * uint64_t(r.bands * r.bands) * uint64_t(r.lightBands * r.lightBands) * 4;
  std::string uri;
  const std::string binPath = floatBuffer(j, manifestPath, expected, &r.matrices, &uri);
  for (size_t k = 0; k < r.matrices.size(); ++k)
    if (!std::isfinite(r.matrices[k])) throwInputError("the buffer " + binPath + " holds a non-finite value at float " + std::to_string(k));
}

}  // namespace

bool readProbes(const std::string& manifestPath, StoredProbes* out, std::string* error) {
  *out = StoredProbes();
  std::string data;
  if (!readInputFile(manifestPath, "a probe manifest", kMaxPointsFileBytes, &data, error)) return false;
  try {
    const json j = json::parse(data);
    readProbeManifest(j, out);
    readProbeBuffer(j, manifestPath, out);
  } catch (const InputError& e) {
    *error = manifestPath + ": " + e.message;
    return false;
  } catch (const std::exception& e) {
    *error = manifestPath + ": " + e.what();
    return false;
  }
  return true;
}

std::string manifestFormat(const std::string& path) {
  std::string data, error;
  if (!readInputFile(path, "a manifest", kMaxPointsFileBytes, &data, &error)) return {};
  const json j = json::parse(data, nullptr, false);
  return j.is_object() && j.contains("format") && j["format"].is_string() ? j["format"].get<std::string>() : std::string();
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
