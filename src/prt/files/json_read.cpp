// json_read.cpp - see json_read.h.
#include "prt/files/json_read.h"
#include "prt/scene/input_error.h"
#include "prt/scene/paths.h"

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace prt {
namespace jsonread {

namespace {
std::string name(const std::string& where, const char* key) { return (where.empty() ? "" : where + ".") + key; }
// The value as written, short, valid UTF-8 (for the message).
std::string shown(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  return s.size() > 40 ? s.substr(0, 37) + "..." : s;
}
}  // namespace

const json& field(const json& o, const std::string& where, const char* key) {
  if (!o.is_object()) throwInputError((where.empty() ? "the document" : where) + " is not an object");
  const auto it = o.find(key);
  if (it == o.end()) throwInputError(name(where, key) + " is missing");
  return *it;
}

int64_t integer(const json& o, const std::string& where, const char* key, int64_t lo, int64_t hi) {
  const json& v = field(o, where, key);
  bool ok = v.is_number_integer();
  int64_t x = 0;
  if (ok && v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    ok = u <= uint64_t(INT64_MAX);
    x = int64_t(u);
  } else if (ok) {
    x = v.get<int64_t>();
  }
  if (!ok || x < lo || x > hi)
    throwInputError(name(where, key) + " " + shown(v) + " is not an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

uint64_t unsignedInteger(const json& o, const std::string& where, const char* key, uint64_t hi) {
  const json& v = field(o, where, key);
  if (!v.is_number_unsigned() || v.get<uint64_t>() > hi)
    throwInputError(name(where, key) + " " + shown(v) + " is not an integer in [0, " + std::to_string(hi) + "]");
  return v.get<uint64_t>();
}

double nonNegative(const json& o, const std::string& where, const char* key) {
  const json& v = field(o, where, key);
  if (!v.is_number() || !(v.get<double>() >= 0.0)) throwInputError(name(where, key) + " " + shown(v) + " is not a number >= 0");
  return v.get<double>();
}

bool boolean(const json& o, const std::string& where, const char* key) {
  const json& v = field(o, where, key);
  if (!v.is_boolean()) throwInputError(name(where, key) + " " + shown(v) + " is not true or false");
  return v.get<bool>();
}

std::string text(const json& o, const std::string& where, const char* key) {
  const json& v = field(o, where, key);
  if (!v.is_string()) throwInputError(name(where, key) + " " + shown(v) + " is not a string");
  return v.get<std::string>();
}

std::string oneOf(const json& o, const std::string& where, const char* key, std::initializer_list<const char*> allowed) {
  return oneOf(o, where, key, std::vector<std::string>(allowed.begin(), allowed.end()));
}

std::string oneOf(const json& o, const std::string& where, const char* key, const std::vector<std::string>& allowed) {
  const json& v = field(o, where, key);
  std::string list;
  for (const std::string& a : allowed) {
    if (v.is_string() && v.get<std::string>() == a) return a;
    list += (list.empty() ? "\"" : " or \"") + a + "\"";
  }
  throwInputError(name(where, key) + " " + shown(v) + " is not " + list);
}

std::vector<std::string> strings(const json& o, const std::string& where, const char* key) {
  const json& v = field(o, where, key);
  std::vector<std::string> list;
  bool ok = v.is_array();
  for (const json& w : ok ? v : json::array()) {
    ok = ok && w.is_string();
    if (ok) list.push_back(w.get<std::string>());
  }
  if (!ok) throwInputError(name(where, key) + " is not an array of strings");
  return list;
}

std::string floatBuffer(const json& document, const std::string& manifestPath, uint64_t expectedBytes, std::vector<float>* values,
                        std::string* uri) {
  const json& buf = field(document, "", "buffer");
  oneOf(buf, "buffer", "componentType", {"float32"});
  const uint64_t byteLength = unsignedInteger(buf, "buffer", "byteLength", UINT64_MAX);
  if (byteLength != expectedBytes)
    throwInputError("buffer.byteLength " + std::to_string(byteLength) + " should be " + std::to_string(expectedBytes));
  *uri = text(buf, "buffer", "uri");
  if (uri->empty() || uri->find('/') != std::string::npos || uri->find('\0') != std::string::npos)
    throwInputError("buffer.uri must be a file name beside the manifest");
  const std::string binPath = folderOf(manifestPath) + *uri;
  std::error_code ec;
  if (std::filesystem::exists(binPath, ec) && !std::filesystem::is_regular_file(binPath, ec))
    throwInputError("the buffer " + binPath + " is not a file");
  std::ifstream b(binPath, std::ios::binary | std::ios::ate);
  if (!b) throwInputError("cannot open the buffer " + binPath);
  if (uint64_t(b.tellg()) != byteLength)
    throwInputError("the buffer " + binPath + " has " + std::to_string(uint64_t(b.tellg())) + " bytes, not " + std::to_string(byteLength));
  b.seekg(0);
  values->resize(byteLength / 4);
  if (byteLength && !b.read(reinterpret_cast<char*>(values->data()), std::streamsize(byteLength)))
    throwInputError("cannot read the buffer " + binPath);
  return binPath;
}

}  // namespace jsonread
}  // namespace prt
