// asset_uri.cpp - see asset_uri.h.
#include "prt/gltf/asset_uri.h"

#include <cassert>
#include <filesystem>
#include <system_error>

namespace prt {

namespace fs = std::filesystem;

namespace {

bool isHex(char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }
int hexValue(char c) { return c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10; }
bool isAlpha(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }

// The scheme of a URI (RFC 3986, 3.1), or "" for a relative reference.
std::string scheme(const std::string& uri) {
  if (uri.empty() || !isAlpha(uri[0])) return "";
  for (size_t i = 1; i < uri.size(); ++i) {
    const char c = uri[i];
    if (c == ':') return uri.substr(0, i);
    if (!isAlpha(c) && !(c >= '0' && c <= '9') && c != '+' && c != '-' && c != '.') return "";
  }
  return "";
}

// The real path of p: realpath(3) of the longest existing prefix, the rest resolved lexically.
std::string realPath(const fs::path& p, std::error_code& ec) { return fs::weakly_canonical(fs::absolute(p, ec), ec).string(); }

}  // namespace

std::string percentDecode(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && isHex(s[i + 1]) && isHex(s[i + 2])) {
      out += char((hexValue(s[i + 1]) << 4) | hexValue(s[i + 2]));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

bool badPercentEscape(const std::string& s) {
  for (size_t i = 0; i < s.size(); ++i)
    if (s[i] == '%' && (i + 2 >= s.size() || !isHex(s[i + 1]) || !isHex(s[i + 2]) || (s[i + 1] == '0' && s[i + 2] == '0'))) return true;
  return false;
}

bool insideRoot(const std::string& path, const std::string& realRoot) {
  const fs::path p(path), r(realRoot);
  auto pi = p.begin();
  for (auto ri = r.begin(); ri != r.end(); ++ri, ++pi) {
    if (ri->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *ri) return false;
  }
  return true;
}

bool assetRoot(const std::string& baseDir, const std::string& root, std::string* realRoot, std::string* problem) {
  std::error_code ec;
  const std::string dir = baseDir.empty() ? std::string(".") : baseDir;
  const std::string base = fs::canonical(dir, ec).string();
  if (ec) {
    *problem = "cannot resolve the folder " + dir + " of the glTF file: " + ec.message();
    return false;
  }
  if (root.empty()) {
    *realRoot = base;
    return true;
  }
  const std::string r = fs::canonical(root, ec).string();
  if (ec || !fs::is_directory(r, ec)) {
    *problem = "the asset root " + root + " (--asset-root) is not an existing directory";
    return false;
  }
  if (!insideRoot(base, r)) {
    *problem = "the glTF file is not inside the asset root " + root + " (--asset-root)";
    return false;
  }
  *realRoot = r;
  return true;
}

bool assetFile(const std::string& uri, const std::string& baseDir, const std::string& realRoot, std::string* path, std::string* problem) {
  assert(!realRoot.empty() && "assetRoot() gives the root; an empty one would admit every file");
  const std::string quoted = "its uri \"" + uri + "\"";
  const std::string s = scheme(uri);
  if (!s.empty()) {
    *problem = quoted + " has the scheme \"" + s + ":\": only relative file references and data: URIs are read";
    return false;
  }
  if (badPercentEscape(uri)) {
    *problem = quoted + " has a malformed percent-escape ('%' must be followed by two hex digits, and not encode NUL)";
    return false;
  }
  const std::string name = percentDecode(uri);
  if (name.find('\0') != std::string::npos) {  // a JSON "\u0000": the kernel would read a shorter name
    *problem = quoted + " holds a NUL character, which no file name holds";
    return false;
  }
  if (!name.empty() && name[0] == '/') {
    *problem = quoted + " is an absolute path: only paths relative to the glTF file are read";
    return false;
  }
  const fs::path joined = fs::path(baseDir.empty() ? std::string(".") : baseDir) / name;
  std::error_code ec;
  const std::string real = realPath(joined, ec);
  if (ec) {
    *problem = quoted + ": cannot resolve " + joined.string() + ": " + ec.message();
    return false;
  }
  if (!insideRoot(real, realRoot)) {
    // Say which way it left: by ".." alone, or through a symbolic link.
    const std::string lexical = fs::absolute(joined, ec).lexically_normal().string();
    const std::string lexicalRoot = fs::absolute(baseDir.empty() ? std::string(".") : baseDir, ec).lexically_normal().string();
    const bool byLink = insideRoot(lexical, lexicalRoot) || insideRoot(lexical, realRoot);
    *problem = quoted + (byLink ? " passes through a symbolic link to " : " resolves to ") + real + ", outside the asset root " + realRoot +
               " (files outside it are not read; --asset-root DIR widens it)";
    return false;
  }
  *path = real;
  return true;
}

}  // namespace prt
