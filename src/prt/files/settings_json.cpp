// settings_json.cpp - see settings_json.h.
#include "prt/files/settings_json.h"

#include <type_traits>

#include "prt/files/json_read.h"
#include "prt/scene/input_error.h"

namespace prt {

namespace {
using nlohmann::json;

// The object a key lives in and its name there: ("fit", "surfaceSamples") for "fit.surfaceSamples", ("", key).
std::pair<std::string, std::string> splitKey(const char* key) {
  const std::string k = key;
  const size_t dot = k.find('.');
  return dot == std::string::npos ? std::make_pair(std::string(), k) : std::make_pair(k.substr(0, dot), k.substr(dot + 1));
}

const json* objectOf(const json& o, const std::string& where) {
  if (where.empty()) return &o;
  const auto it = o.find(where);
  return it == o.end() ? nullptr : &*it;
}

template <class T>
void readValue(const json& o, const std::string& where, const std::string& name, const SettingInfo& info, T* value) {
  using namespace jsonread;
  const char* key = name.c_str();
  if constexpr (std::is_same_v<T, int>) {
    *value = int(integer(o, where, key, int64_t(info.lo), int64_t(info.hi)));
  } else if constexpr (std::is_same_v<T, uint64_t>) {
    *value = unsignedInteger(o, where, key, UINT64_MAX);
  } else if constexpr (std::is_same_v<T, double>) {
    *value = nonNegative(o, where, key);  // (every real setting's range starts at 0)
    if (*value > info.hi) throwInputError(info.key + std::string(" must be at most ") + settingText(info.hi));
  } else if constexpr (std::is_same_v<T, bool>) {
    *value = boolean(o, where, key);
  } else {
    std::vector<std::string> names = valueNames<T>();
    if constexpr (std::is_same_v<T, Projection>) names.pop_back();  // auto: resolved before anything is recorded
    fromString(oneOf(o, where, key, names), value);
  }
}
}  // namespace

void writeSettings(const BakeSettings& settings, json* o) {
  const BakeSettings s = resolved(settings);
  forEachSetting(s, [&](const SettingInfo& info, const auto& value) {
    if (!recorded(info, s, value)) return;
    const auto [where, name] = splitKey(info.key);
    json& target = where.empty() ? *o : (*o)[where];
    if constexpr (std::is_enum_v<std::decay_t<decltype(value)>>)
      target[name] = toString(value);
    else
      target[name] = value;
  });
}

void readSettings(const json& o, BakeSettings* s) {
  *s = BakeSettings();
  forEachSetting(*s, [&](const SettingInfo& info, auto& value) {
    if (!(info.flags & kIdentity)) return;
    const auto [where, name] = splitKey(info.key);
    const json* in = objectOf(o, where);
    if (in && in->is_object() && in->contains(name))
      readValue(*in, where, name, info, &value);
    else if (info.flags & kOmitZero)
      value = std::decay_t<decltype(value)>{};  // omitted because it was zero (whatever today's default)
  });
  // What applies must be there (read in a second pass: whether a setting applies depends on others).
  forEachSetting(*s, [&](const SettingInfo& info, const auto&) {
    if (!(info.flags & kRequired) || (info.applies && !info.applies(*s))) return;
    const auto [where, name] = splitKey(info.key);
    const json* in = objectOf(o, where);
    if (!in || !in->is_object() || !in->contains(name)) throwInputError(std::string(info.key) + " is missing");
  });
}

json basisJson() { return {{"type", "real-sh"}, {"phase", "condon-shortley"}, {"index", "l*(l+1)+m"}, {"normalization", "orthonormal"}}; }

std::string basisText() { return "real-sh/condon-shortley/l*(l+1)+m/orthonormal"; }

json instancesJson(const std::vector<InstanceRange>& instances) {
  json out = json::array();
  for (const InstanceRange& r : instances)
    out.push_back(
        {{"node", r.node}, {"mesh", r.mesh}, {"primitive", r.primitive}, {"firstVertex", r.firstVertex}, {"vertexCount", r.vertexCount}});
  return out;
}

std::string generatorName() { return std::string("prtbake ") + PRTBAKE_VERSION; }

}  // namespace prt
