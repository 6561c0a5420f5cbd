// glb.h - the byte-level helpers of glTF files: the .glb container, little-endian u32, base64 (data: URIs), the
// sizes of components and accessor types.
#pragma once

#include <cstdint>
#include <string>

namespace prt {

// The little-endian uint32 at byte `at` of s (the caller checks at + 4 <= s.size()).
uint32_t readU32(const std::string& s, size_t at);

// Base64 (RFC 4648, with padding), as glTF data: URIs use it. base64Decode returns false on bad input.
std::string base64Encode(const std::string& bytes);
bool base64Decode(const std::string& text, std::string* bytes);

// The chunks of a .glb (glTF 2.0, 4.4 "Binary glTF Layout") after its 12-byte header (whose magic, version and
// length the caller has checked): the JSON chunk first, then at most one BIN chunk; other chunks are skipped,
// as the spec says. The one walk of a .glb's chunks (the loader's pre-pass; tinygltf has its own).
struct GlbChunks {
  size_t jsonBegin = 0, jsonLength = 0;
  int64_t binBegin = -1, binLength = -1;  // -1: no BIN chunk
};
// Returns false with *problem ("truncated .glb: ...", without the file name) when a chunk does not fit the
// file, the first is not JSON, or there is a second BIN chunk.
bool glbChunks(const std::string& data, GlbChunks* chunks, std::string* problem);

// The bytes of one component of glTF componentType 5120 (BYTE) to 5126 (FLOAT), 0 for any other value; the
// components of accessor type "SCALAR" ... "MAT4", 0 for any other.
int componentBytes(int componentType);
int typeComponents(const std::string& type);

// A .glb container (glTF 2.0, 4.4 "Binary glTF Layout") from its JSON text, padded with spaces, and binary
// chunk, padded with zeros (bin may be empty: no BIN chunk).
std::string glbContainer(std::string json, const std::string& bin);

}  // namespace prt
