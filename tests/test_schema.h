// test_schema.h - a check of JSON values against the schemas of extensions/ (apart from test_util.h, which most test
// files include: this one brings nlohmann-json with it).
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <string>

namespace testutil {

// The subset of JSON Schema that the schemas of extensions/ use (type, enum, minimum, maximum, minItems,
// required, properties, items, additionalProperties false): "" if v satisfies schema, else the first problem.
inline std::string schemaProblem(const nlohmann::json& v, const nlohmann::json& schema, const std::string& at) {
  const std::string type = schema.value("type", "");
  if ((type == "object" && !v.is_object()) || (type == "array" && !v.is_array()) || (type == "integer" && !v.is_number_integer()) ||
      (type == "string" && !v.is_string()) || (type == "number" && !v.is_number()))
    return at + ": not of type " + type;
  if (schema.contains("enum") && std::find(schema["enum"].begin(), schema["enum"].end(), v) == schema["enum"].end())
    return at + ": not one of " + schema["enum"].dump();
  if (schema.contains("minimum") && v.is_number() && v.get<double>() < schema["minimum"].get<double>()) return at + ": below the minimum";
  if (schema.contains("maximum") && v.is_number() && v.get<double>() > schema["maximum"].get<double>()) return at + ": above the maximum";
  if (schema.contains("minItems") && v.is_array() && v.size() < schema["minItems"].get<size_t>()) return at + ": too few items";
  if (v.is_array() && schema.contains("items"))
    for (size_t k = 0; k < v.size(); ++k) {
      const std::string p = schemaProblem(v[k], schema["items"], at + "[" + std::to_string(k) + "]");
      if (!p.empty()) return p;
    }
  if (!v.is_object()) return "";
  for (const auto& name : schema.value("required", nlohmann::json::array()))
    if (!v.contains(name.get<std::string>())) return at + ": no " + name.get<std::string>();
  const nlohmann::json properties = schema.value("properties", nlohmann::json::object());
  for (const auto& [key, value] : v.items()) {
    if (!properties.contains(key)) {
      if (schema.value("additionalProperties", true) == false) return at + ": " + key + " is not in the schema";
      continue;
    }
    const std::string p = schemaProblem(value, properties[key], at + "." + key);
    if (!p.empty()) return p;
  }
  return "";
}

}  // namespace testutil
