// glb.h - the byte-level helpers of glTF files: the .glb container, little-endian u32, base64 (data: URIs).
#pragma once

#include <cstdint>
#include <string>

namespace prt {

// The little-endian uint32 at byte `at` of s (the caller checks at + 4 <= s.size()).
uint32_t readU32(const std::string& s, size_t at);

// Base64 (RFC 4648, with padding), as glTF data: URIs use it. base64Decode returns false on bad input.
std::string base64Encode(const std::string& bytes);
bool base64Decode(const std::string& text, std::string* bytes);

// A .glb container (glTF 2.0, 4.4 "Binary glTF Layout") from its JSON text, padded with spaces, and binary
// chunk, padded with zeros (bin may be empty: no BIN chunk).
std::string glbContainer(std::string json, const std::string& bin);

}  // namespace prt
