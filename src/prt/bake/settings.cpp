// settings.cpp - see settings.h.
#include "prt/bake/settings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <type_traits>
#include <utility>

#include "prt/bake/lightmap.h"

namespace prt {

const char* toString(Projection p) { return p == Projection::Optimal ? "optimal" : p == Projection::Standard ? "standard" : "auto"; }
const char* toString(Frame f) { return f == Frame::Mesh ? "mesh" : "world"; }
const char* toString(Sampler s) { return s == Sampler::Sobol ? "sobol" : "random"; }
const char* toString(Fit f) { return f == Fit::Point ? "point" : f == Fit::LeastSquares ? "least-squares" : "filled"; }

BakeSettings resolved(BakeSettings s) {
  if (s.projection == Projection::Auto) s.projection = s.bounces > 0 ? Projection::Standard : Projection::Optimal;
  if (s.bounces > 0 && s.bounceSamples == 0) s.bounceSamples = std::min(kDefaultBounceSamples, s.samples);
  return s;
}

float rayLength(const BakeSettings& s) { return s.maxDistance > 0 ? float(s.maxDistance) : std::numeric_limits<float>::infinity(); }

uint64_t raysPerVertex(const BakeSettings& s) {
  const uint64_t passes = uint64_t(s.samples) + uint64_t(s.bounces) * uint64_t(s.bounces > 0 ? s.bounceSamples : 0);
  if (s.fit != Fit::LeastSquares) return passes;
  // The fit's points, and with bounces the vertex passes whose sum they gather (vertex_fit.h).
  return uint64_t(s.surfaceSamples) * uint64_t(s.samples) + (s.bounces > 0 ? passes : 0);
}

std::string settingText(int v) { return std::to_string(v); }
std::string settingText(uint64_t v) { return std::to_string(v); }
std::string settingText(bool v) { return v ? "true" : "false"; }
std::string settingText(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  // The shortest text that reads back as v (1e-05, not 1.0000000000000001e-05).
  for (int digits = 1; digits < 17; ++digits) {
    char shorter[40];
    std::snprintf(shorter, sizeof shorter, "%.*g", digits, v);
    if (std::strtod(shorter, nullptr) == v) return shorter;
  }
  return buf;
}

namespace {

// Each setting as (info, its value as text), in the list's order.
std::vector<std::pair<SettingInfo, std::string>> settingValues(const BakeSettings& s) {
  std::vector<std::pair<SettingInfo, std::string>> out;
  forEachSetting(s, [&](const SettingInfo& info, const auto& value) { out.emplace_back(info, settingText(value)); });
  return out;
}

// The list's range of one setting, as a message naming its option ("" when the value is inside it).
template <class T>
std::string rangeProblem(const SettingInfo& info, const T& value) {
  if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>) {
    const std::string name = info.option ? info.option : info.key;
    const double v = double(value);
    if (std::is_same_v<T, double> && !std::isfinite(v)) return name + " must be finite";
    if (v >= info.lo && v <= info.hi) return {};
    const bool open = info.hi == kUnbounded || info.hi >= double(INT32_MAX);
    if (open) return name + " must be " + (std::is_same_v<T, double> ? "finite and " : "") + ">= " + settingText(info.lo);
    return name + " must be between " + settingText(info.lo) + " and " + settingText(info.hi);
  }
  return {};
}

// The rules between settings (s resolved).
std::string combinationProblem(const BakeSettings& s) {
  if (s.regularization > 0.0 && s.projection != Projection::Optimal)
    return "--regularization applies to the optimal projection only (it would be ignored, and recorded)";
  if (s.shards < 1 || s.shard < 0 || s.shard >= s.shards) return "--shard must be I/N with 0 <= I < N";
  if (s.bounces > 0 && s.projection != Projection::Standard)
    return "--bounces needs --projection standard: the interreflected part is a function over the whole sphere, which the "
           "hemisphere's optimal fit does not describe (README, Bounces)";
  if (s.bounces > 0 && s.coherent) return "--coherent is not available with --bounces";
  if (s.bounces > 0 && s.bounceSamples > s.samples)
    return "--bounce-samples " + std::to_string(s.bounceSamples) + " is more than --samples " + std::to_string(s.samples) +
           ": the bounce passes trace the first of each vertex's rays";
  if (s.fit == Fit::LeastSquares && s.shards > 1)
    return "--fit least-squares needs the whole scene (the fit solves over it): not with --shard";
  if (s.fit == Fit::LeastSquares && s.coherent) return "--coherent does not apply to --fit least-squares";
  return lightmapSettingsProblem(s);
}

}  // namespace

std::string settingsProblem(const BakeSettings& settings) {
  const BakeSettings s = resolved(settings);
  std::string problem;
  forEachSetting(s, [&](const SettingInfo& info, const auto& value) {
    // The lightmap's size has its own message (lightmapSettingsProblem: --lightmap SIZE).
    if (problem.empty() && info.option) problem = rangeProblem(info, value);
  });
  return problem.empty() ? combinationProblem(s) : problem;
}

std::vector<SettingDifference> settingDifferences(const BakeSettings& a, const BakeSettings& b, unsigned flags) {
  const auto va = settingValues(a), vb = settingValues(b);
  std::vector<SettingDifference> out;
  for (size_t k = 0; k < va.size(); ++k)
    if ((va[k].first.flags & flags) == flags && va[k].second != vb[k].second) out.push_back({va[k].first.key, va[k].second, vb[k].second});
  return out;
}

std::string settingsDifference(const BakeSettings& a, const BakeSettings& b, unsigned flags) {
  const std::vector<SettingDifference> d = settingDifferences(a, b, flags);
  return d.empty() ? std::string() : d[0].key + " " + d[0].b + " differs from " + d[0].a;
}

std::string settingsText(const BakeSettings& s) {
  std::string out;
  forEachSetting(s, [&](const SettingInfo& info, const auto& value) {
    if (recorded(info, s, value)) out += (out.empty() ? "" : ", ") + std::string(info.key) + " " + settingText(value);
  });
  return out;
}

const char* transferQuantity(const BakeSettings& s) {
  return s.bounces > 0 ? "interreflected-diffuse-transfer" : "shadowed-diffuse-transfer";
}

}  // namespace prt
