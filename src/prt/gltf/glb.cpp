// glb.cpp - see glb.h.
#include "prt/gltf/glb.h"

#include <cstring>

namespace prt {

namespace {

void putU32(std::string& s, uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);  // glTF is little-endian, as every platform prtbake builds on
  s.append(b, 4);
}

}  // namespace

uint32_t readU32(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

bool glbChunks(const std::string& data, GlbChunks* chunks, std::string* problem) {
  *chunks = GlbChunks();
  if (data.size() < 20) {
    *problem = "truncated .glb: no room for the JSON chunk header";
    return false;
  }
  const uint64_t jsonLength = readU32(data, 12);
  if (readU32(data, 16) != 0x4E4F534Au) {
    *problem = ".glb: the first chunk is not of type JSON";
    return false;
  }
  if (jsonLength > data.size() - 20) {
    *problem =
        "truncated .glb: the JSON chunk says " + std::to_string(jsonLength) + " bytes, " + std::to_string(data.size() - 20) + " follow";
    return false;
  }
  chunks->jsonBegin = 20;
  chunks->jsonLength = size_t(jsonLength);
  // The chunks after the JSON one: at most one BIN chunk (glTF 2.0, 4.4.3.3), whose size buffers[0] is
  // checked against (tinygltf's own messages name neither). Unknown chunks are skipped, as the spec says.
  for (size_t at = 20 + size_t(jsonLength); at + 8 <= data.size();) {
    const uint64_t length = readU32(data, at), type = readU32(data, at + 4);
    if (length > data.size() - at - 8) {
      *problem = "truncated .glb: a chunk at byte " + std::to_string(at) + " says " + std::to_string(length) + " bytes, " +
                 std::to_string(data.size() - at - 8) + " follow";
      return false;
    }
    if (type == 0x004E4942u) {
      if (chunks->binLength >= 0) {
        *problem = ".glb: a second BIN chunk at byte " + std::to_string(at) + " (a .glb has at most one)";
        return false;
      }
      chunks->binBegin = int64_t(at + 8);
      chunks->binLength = int64_t(length);
    }
    at += 8 + size_t(length);
  }
  return true;
}

int componentBytes(int componentType) {
  switch (componentType) {
    case 5120:  // BYTE
    case 5121:  // UNSIGNED_BYTE
      return 1;
    case 5122:  // SHORT
    case 5123:  // UNSIGNED_SHORT
      return 2;
    case 5125:  // UNSIGNED_INT
    case 5126:  // FLOAT
      return 4;
    default:
      return 0;
  }
}

int typeComponents(const std::string& type) {
  static const char* const kTypes[] = {"SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4"};
  static const int kComponents[] = {1, 2, 3, 4, 4, 9, 16};
  for (size_t i = 0; i < 7; ++i)
    if (type == kTypes[i]) return kComponents[i];
  return 0;
}

std::string base64Encode(const std::string& in) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (uint32_t(uint8_t(in[i])) << 16) | (uint32_t(uint8_t(in[i + 1])) << 8) | uint8_t(in[i + 2]);
    for (int k = 3; k >= 0; --k) out.push_back(kAlphabet[(v >> (6 * k)) & 63]);
  }
  if (i < in.size()) {
    uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    if (i + 1 < in.size()) v |= uint32_t(uint8_t(in[i + 1])) << 8;
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

bool base64Decode(const std::string& text, std::string* bytes) {
  bytes->clear();
  bytes->reserve(text.size() / 4 * 3);
  uint32_t acc = 0;
  int bits = 0;
  size_t i = 0;
  for (; i < text.size() && text[i] != '='; ++i) {
    const char c = text[i];
    int v;
    if (c >= 'A' && c <= 'Z')
      v = c - 'A';
    else if (c >= 'a' && c <= 'z')
      v = c - 'a' + 26;
    else if (c >= '0' && c <= '9')
      v = c - '0' + 52;
    else if (c == '+')
      v = 62;
    else if (c == '/')
      v = 63;
    else
      return false;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      bytes->push_back(char((acc >> bits) & 0xff));
    }
  }
  for (; i < text.size(); ++i)
    if (text[i] != '=') return false;
  return true;
}

std::string glbContainer(std::string text, const std::string& bin) {
  while (text.size() % 4) text.push_back(' ');
  std::string out;
  const size_t binPadded = (bin.size() + 3) / 4 * 4;
  const size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + binPadded);
  putU32(out, 0x46546C67u);  // "glTF"
  putU32(out, 2);
  putU32(out, uint32_t(total));
  putU32(out, uint32_t(text.size()));
  putU32(out, 0x4E4F534Au);  // "JSON"
  out += text;
  if (!bin.empty()) {
    putU32(out, uint32_t(binPadded));
    putU32(out, 0x004E4942u);  // "BIN\0"
    out += bin;
    out.append(binPadded - bin.size(), '\0');
  }
  return out;
}

}  // namespace prt
