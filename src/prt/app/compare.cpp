// compare.cpp - see compare.h.
#include "prt/app/compare.h"
#include "prt/scene/paths.h"
#include "prt/files/settings_json.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace prt {

namespace {
std::string g(double v) { return formatted("%.6g", v); }

// The lightmaps' texel-wise differences (compare.h) into r; false with r->mismatch if their layouts differ.
bool compareLightmapTexels(const StoredBake& a, const StoredBake& b, CompareReport* r) {
  if (a.result.lightmaps.size() != b.result.lightmaps.size()) {
    r->mismatch =
        "different lightmap counts: " + std::to_string(a.result.lightmaps.size()) + " vs " + std::to_string(b.result.lightmaps.size());
    return false;
  }
  double totalSq = 0;
  size_t totalValues = 0;
  for (size_t k = 0; k < a.result.lightmaps.size(); ++k) {
    const Lightmap &p = a.result.lightmaps[k], &q = b.result.lightmaps[k];
    const size_t n = size_t(p.channels) * size_t(p.coefficientCount);
    LightmapDifferenceRow row;
    row.instance = p.instance;
    double sq = 0;
    for (size_t t = 0; t < p.state.size(); ++t) {
      const bool pe = p.state[t] == uint8_t(TexelState::Empty), qe = q.state[t] == uint8_t(TexelState::Empty);
      if (pe != qe) ++row.stateMismatches;
      if (pe || qe) continue;
      ++row.texels;
      for (size_t i = 0; i < n; ++i) {
        const double d = std::abs(double(p.coefficients[t * n + i]) - double(q.coefficients[t * n + i]));
        row.maxAbs = std::max(row.maxAbs, d);
        sq += d * d;
      }
    }
    row.rms = row.texels ? std::sqrt(sq / double(row.texels * n)) : 0.0;
    totalSq += sq;
    totalValues += row.texels * n;
    r->lightmapMaxAbs = std::max(r->lightmapMaxAbs, row.maxAbs);
    r->lightmaps.push_back(row);
  }
  r->lightmapRms = totalValues ? std::sqrt(totalSq / double(totalValues)) : 0.0;
  return true;
}
}  // namespace

CompareReport compareBakes(const StoredBake& a, const StoredBake& b, const CompareSettings& s) {
  CompareReport r;
  auto mismatch = [&](const std::string& what) {
    r.mismatch = what;
    return r;
  };
  if (a.sharded || b.sharded) return mismatch("a shard cannot be compared: merge the shards first (prtbake merge)");
  if (std::string(transferQuantity(a.settings)) != transferQuantity(b.settings))
    return mismatch(std::string("different quantity: ") + transferQuantity(a.settings) + " vs " + transferQuantity(b.settings));
  if (a.result.channels != b.result.channels) return mismatch("different channel counts");
  if (a.result.lightmaps.empty() != b.result.lightmaps.empty())
    return mismatch(std::string("only the ") + (a.result.lightmaps.empty() ? "second" : "first") + " bake has lightmaps");
  // The settings that define what the numbers mean (settings.h, kMeaning) must agree; the others are notes.
  for (const SettingDifference& d : settingDifferences(a.settings, b.settings, kMeaning))
    return mismatch("different " + d.key + ": " + d.a + " vs " + d.b);
  if (a.result.instances.size() != b.result.instances.size())
    return mismatch("different instance counts: " + std::to_string(a.result.instances.size()) + " vs " +
                    std::to_string(b.result.instances.size()));
  for (size_t i = 0; i < a.result.instances.size(); ++i) {
    const InstanceRange &x = a.result.instances[i], &y = b.result.instances[i];
    if (x.node != y.node || x.mesh != y.mesh || x.primitive != y.primitive || x.vertexCount != y.vertexCount)
      return mismatch("instance " + std::to_string(i) + " differs: node " + std::to_string(x.node) + " mesh " + std::to_string(x.mesh) +
                      " primitive " + std::to_string(x.primitive) + " with " + std::to_string(x.vertexCount) + " vertices vs node " +
                      std::to_string(y.node) + " mesh " + std::to_string(y.mesh) + " primitive " + std::to_string(y.primitive) + " with " +
                      std::to_string(y.vertexCount) + " vertices");
  }
  if (a.result.coefficients.size() != b.result.coefficients.size()) return mismatch("different buffer sizes");
  if (!compareLightmapTexels(a, b, &r)) return r;
  if (a.input != b.input) r.notes.push_back("inputs differ: " + a.input + " vs " + b.input);
  for (const SettingDifference& d : settingDifferences(a.settings, b.settings))
    r.notes.push_back(d.key + " differs: " + d.a + " vs " + d.b);
  if (a.generator != b.generator) r.notes.push_back("generators differ: " + a.generator + " vs " + b.generator);

  const size_t per = size_t(a.result.coefficientCount) * size_t(a.result.channels);
  std::vector<VertexDifference> vertices;
  double totalSq = 0;
  size_t totalValues = 0;
  for (size_t i = 0; i < a.result.instances.size(); ++i) {
    const InstanceRange& ir = a.result.instances[i];
    InstanceDifference d;
    d.range = ir;
    double sq = 0;
    for (size_t v = 0; v < ir.vertexCount; ++v) {
      const size_t gv = ir.firstVertex + v;
      VertexDifference vd;
      vd.vertex = gv;
      vd.instance = i;
      vd.localVertex = v;
      for (size_t c = 0; c < per; ++c) {
        const double x = a.result.coefficients[gv * per + c], y = b.result.coefficients[gv * per + c];
        // NaN anywhere is an infinite difference, so it never passes.
        const double diff = (std::isnan(x) || std::isnan(y)) ? INFINITY : std::abs(x - y);
        sq += diff * diff;
        if (diff > vd.absDiff) {
          vd.absDiff = diff;
          vd.coefficient = int(c);
          vd.a = x;
          vd.b = y;
        }
      }
      d.maxAbs = std::max(d.maxAbs, vd.absDiff);
      if (vd.absDiff > 0) vertices.push_back(vd);
    }
    const size_t values = ir.vertexCount * per;
    d.rms = values ? std::sqrt(sq / double(values)) : 0.0;
    totalSq += sq;
    totalValues += values;
    r.maxAbs = std::max(r.maxAbs, d.maxAbs);
    r.instances.push_back(d);
  }
  r.rms = totalValues ? std::sqrt(totalSq / double(totalValues)) : 0.0;
  const size_t k = std::min(vertices.size(), size_t(std::max(0, s.worstVertices)));
  std::partial_sort(vertices.begin(), vertices.begin() + std::ptrdiff_t(k), vertices.end(),
                    [](const VertexDifference& x, const VertexDifference& y) {
                      return x.absDiff != y.absDiff ? x.absDiff > y.absDiff : x.vertex < y.vertex;
                    });
  r.worst.assign(vertices.begin(), vertices.begin() + std::ptrdiff_t(k));
  r.withinTolerance = r.maxAbs <= s.maxAbs && r.rms <= s.rms && r.lightmapMaxAbs <= s.maxAbs && r.lightmapRms <= s.rms;
  return r;
}

std::string compareText(const CompareReport& r, const CompareSettings& s, const std::string& nameA, const std::string& nameB) {
  std::string out = "compare " + nameA + " " + nameB + "\n";
  if (!r.mismatch.empty()) return out + "not comparable: " + r.mismatch + "\n";
  for (const std::string& n : r.notes) out += "note: " + n + "\n";
  out += "instance  node  mesh  prim  vertices        max-abs            rms\n";
  for (size_t i = 0; i < r.instances.size(); ++i) {
    const InstanceDifference& d = r.instances[i];
    char line[160];
    std::snprintf(line, sizeof line, "%8zu %5d %5d %5d %9zu %14.6g %14.6g\n", i, d.range.node, d.range.mesh, d.range.primitive,
                  d.range.vertexCount, d.maxAbs, d.rms);
    out += line;
  }
  out += "overall: max-abs " + g(r.maxAbs) + " (tolerance " + g(s.maxAbs) + "), rms " + g(r.rms) + " (tolerance " + g(s.rms) + ")\n";
  if (!r.worst.empty()) {
    out += "worst vertices:\n";
    for (const VertexDifference& v : r.worst) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "  vertex %zu (instance %zu, vertex %zu of its primitive): coefficient %d: %.9g vs %.9g, |diff| %.6g\n", v.vertex,
                    v.instance, v.localVertex, v.coefficient, v.a, v.b, v.absDiff);
      out += line;
    }
  }
  if (!r.lightmaps.empty()) {
    out += "lightmap  instance     texels  mismatched        max-abs            rms\n";
    for (size_t k = 0; k < r.lightmaps.size(); ++k) {
      const LightmapDifferenceRow& d = r.lightmaps[k];
      char line[160];
      std::snprintf(line, sizeof line, "%8zu %9zu %10zu %11zu %14.6g %14.6g\n", k, d.instance, d.texels, d.stateMismatches, d.maxAbs,
                    d.rms);
      out += line;
    }
    out += "lightmaps: max-abs " + g(r.lightmapMaxAbs) + ", rms " + g(r.lightmapRms) + " (over texels baked or filled in both)\n";
  }
  out += r.withinTolerance ? "PASS: within tolerance\n" : "FAIL: outside tolerance\n";
  return out;
}

std::string compareJson(const CompareReport& r, const CompareSettings& s, const std::string& nameA, const std::string& nameB) {
  using nlohmann::json;
  json j;
  j["a"] = nameA;
  j["b"] = nameB;
  j["tolerance"] = {{"maxAbs", s.maxAbs}, {"rms", s.rms}};
  if (!r.mismatch.empty()) {
    j["comparable"] = false;
    j["mismatch"] = r.mismatch;
    j["pass"] = false;
    return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  }
  // JSON has no infinity: a NaN in a bake is reported as null.
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  j["comparable"] = true;
  j["notes"] = r.notes;
  json inst = json::array();
  for (const InstanceDifference& d : r.instances)
    inst.push_back({{"node", d.range.node},
                    {"mesh", d.range.mesh},
                    {"primitive", d.range.primitive},
                    {"vertexCount", d.range.vertexCount},
                    {"maxAbs", num(d.maxAbs)},
                    {"rms", num(d.rms)}});
  j["instances"] = inst;
  j["maxAbs"] = num(r.maxAbs);
  j["rms"] = num(r.rms);
  json worst = json::array();
  for (const VertexDifference& v : r.worst)
    worst.push_back({{"vertex", v.vertex},
                     {"instance", v.instance},
                     {"localVertex", v.localVertex},
                     {"coefficient", v.coefficient},
                     {"a", num(v.a)},
                     {"b", num(v.b)},
                     {"absDiff", num(v.absDiff)}});
  j["worstVertices"] = worst;
  if (!r.lightmaps.empty()) {
    json maps = json::array();
    for (const LightmapDifferenceRow& d : r.lightmaps)
      maps.push_back({{"instance", d.instance},
                      {"texels", d.texels},
                      {"stateMismatches", d.stateMismatches},
                      {"maxAbs", num(d.maxAbs)},
                      {"rms", num(d.rms)}});
    j["lightmaps"] = {{"maps", maps}, {"maxAbs", num(r.lightmapMaxAbs)}, {"rms", num(r.lightmapRms)}};
  }
  j["pass"] = r.withinTolerance;
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

namespace {
// The lightmaps' part of bakeInfo.
std::string lightmapInfo(const StoredBake& b) {
  if (b.result.lightmaps.empty()) return {};
  std::string out = "lightmaps:    " + std::to_string(b.result.lightmaps.size()) + " of " + std::to_string(b.settings.lightmap.width) +
                    "x" + std::to_string(b.settings.lightmap.height) + " texels, " + std::to_string(b.result.texelRays) +
                    " texel rays (in stats' rays)\n";
  out += "lightmap  instance  covered   buried   filled     t0 min     t0 mean      t0 max  file\n";
  const size_t per = size_t(b.result.coefficientCount) * size_t(b.result.channels);
  for (size_t k = 0; k < b.result.lightmaps.size(); ++k) {
    const Lightmap& m = b.result.lightmaps[k];
    double lo = 0, hi = 0, sum = 0;
    size_t n = 0, filled = 0;
    for (size_t t = 0; t < m.state.size(); ++t) {
      filled += m.state[t] == uint8_t(TexelState::Filled);
      if (m.state[t] != uint8_t(TexelState::Baked)) continue;
      const double t0 = m.coefficients[t * per];
      lo = n ? std::min(lo, t0) : t0;
      hi = n ? std::max(hi, t0) : t0;
      sum += t0;
      ++n;
    }
    char line[300];
    std::snprintf(line, sizeof line, "%8zu %9zu %8zu %8zu %8zu %10.5f %11.5f %11.5f  %s\n", k, m.instance, m.coveredTexels, m.buriedTexels,
                  filled, lo, n ? sum / double(n) : 0.0, hi, k < b.lightmapUris.size() ? b.lightmapUris[k].c_str() : "-");
    out += line;
  }
  return out;
}
}  // namespace

std::string bakeInfo(const StoredBake& b, const std::string& manifestPath) {
  std::string out;
  out += manifestPath + ": prtbake-transfer version " + std::to_string(b.version) + ", written by " + b.generator + "\n";
  out += "input:        " + b.input + "\n";
  out += "basis:        " + basisText() + ", " + std::to_string(b.result.bands) + " bands = " + std::to_string(b.result.coefficientCount) +
         " coefficients, " + std::to_string(b.result.channels) + " channel(s)\n";
  out += "quantity:     " + std::string(transferQuantity(b.settings)) + "\n";
  out += "settings:     " + settingsText(b.settings) + "\n";
  out += "stats:        " + std::to_string(b.result.instances.size()) + " instances, " + std::to_string(b.result.vertices) + " vertices, " +
         std::to_string(b.result.rays) + " rays, " + formatted("%.3f", b.result.seconds) + " s, " +
         std::to_string(b.result.unbakeableVertices) + " unbakeable vertices\n";
  if (b.result.cache.used)
    out += "cache:        " + std::to_string(b.result.cache.reused) + " of " +
           std::to_string(b.result.cache.reused + b.result.cache.traced) + " instances reused, " + std::to_string(b.result.cache.traced) +
           " traced (" + formatted("%.3f", b.result.cache.secondsSaved) + " s of their first bakes saved)\n";
  out += "buffer:       " + b.bufferUri + ", " + std::to_string(b.bufferBytes) + " bytes\n";
  if (b.sharded)
    out += "shard:        " + std::to_string(b.shard.index) + "/" + std::to_string(b.shard.count) + ": vertices " +
           std::to_string(b.shard.firstVertex) + ".." + std::to_string(b.shard.firstVertex + b.shard.vertexCount) + " of " +
           std::to_string(b.shard.sceneVertices) + " (merge the shards with prtbake merge)\n";
  const size_t per = size_t(b.result.coefficientCount) * size_t(b.result.channels);
  out += "instance  node  mesh  prim  firstVertex  vertices     t0 min     t0 mean      t0 max\n";
  for (size_t i = 0; i < b.result.instances.size(); ++i) {
    const InstanceRange& r = b.result.instances[i];
    double lo = 0, hi = 0, sum = 0;
    size_t n = 0;
    for (size_t v = 0; v < r.vertexCount; ++v) {
      // A shard's buffer holds only its own vertices.
      const size_t gv = r.firstVertex + v;
      const size_t first = b.sharded ? b.shard.firstVertex : 0;
      if (gv < first || gv - first >= b.result.vertices) continue;
      const double t0 = b.result.coefficients[(gv - first) * per];
      lo = n ? std::min(lo, t0) : t0;
      hi = n ? std::max(hi, t0) : t0;
      sum += t0;
      ++n;
    }
    char line[200];
    if (n)
      std::snprintf(line, sizeof line, "%8zu %5d %5d %5d %12zu %9zu %10.5f %11.5f %11.5f\n", i, r.node, r.mesh, r.primitive, r.firstVertex,
                    r.vertexCount, lo, sum / double(n), hi);
    else
      std::snprintf(line, sizeof line, "%8zu %5d %5d %5d %12zu %9zu %10s %11s %11s\n", i, r.node, r.mesh, r.primitive, r.firstVertex,
                    r.vertexCount, "-", "-", "-");
    out += line;
  }
  out += "(t0 = sqrt(pi)/2 = 0.88623 for an unoccluded vertex with the standard projection";
  out += b.result.channels == 3 ? "; t0 of the first channel, R)\n" : ")\n";
  out += lightmapInfo(b);
  for (const std::string& w : b.warnings) out += "warning:      " + w + "\n";
  return out;
}

}  // namespace prt
