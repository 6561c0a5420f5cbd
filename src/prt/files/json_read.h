// json_read.h - strict reading of the fields of prtbake's own JSON files (the bake manifest, the light
// file), which `info`, `compare`, `merge` and `render` read as untrusted input. Each field is read for its
// exact JSON type and range, with no conversions: nlohmann's get<> would read true as 1, 3.9 as 3,
// 2^32 + 3 as 3 and -1 as 2^64 - 1. Every function throws an InputError (scene/input_error.h) naming the field as
// "WHERE.KEY" (e.g. "stats.vertices 995.5 is not an integer in [0, 281474976710656]"); the caller prefixes
// the file. `where` is the path of the object o ("" for the document, "stats", "instances[3]").
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace prt {
namespace jsonread {

using nlohmann::json;

// o[key]; throws if o is not an object or has no such key.
const json& field(const json& o, const std::string& where, const char* key);
// An integer in [lo, hi] (JSON integers only: not 3.0, not true).
int64_t integer(const json& o, const std::string& where, const char* key, int64_t lo, int64_t hi);
// An integer in [0, hi], up to 2^64 - 1.
uint64_t unsignedInteger(const json& o, const std::string& where, const char* key, uint64_t hi);
// A number >= 0 (integer or not).
double nonNegative(const json& o, const std::string& where, const char* key);
bool boolean(const json& o, const std::string& where, const char* key);
std::string text(const json& o, const std::string& where, const char* key);
// A string that is one of `allowed` (the values this version writes, so the only ones it can interpret).
std::string oneOf(const json& o, const std::string& where, const char* key, std::initializer_list<const char*> allowed);
std::string oneOf(const json& o, const std::string& where, const char* key, const std::vector<std::string>& allowed);
std::vector<std::string> strings(const json& o, const std::string& where, const char* key);

// The document's "buffer" object and its file (a bake's or a probe bake's): componentType "float32", byteLength
// expectedBytes, a uri that names a file beside the manifest with exactly that many bytes, read into *values
// (not checked for finiteness: the caller names what a value is). Sets *uri and returns the file's path.
std::string floatBuffer(const json& document, const std::string& manifestPath, uint64_t expectedBytes, std::vector<float>* values,
                        std::string* uri);

}  // namespace jsonread
}  // namespace prt
