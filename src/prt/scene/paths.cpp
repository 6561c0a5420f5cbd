// paths.cpp - see paths.h.
#include "prt/scene/paths.h"

#include <cstdarg>
#include <cstdio>

namespace prt {

std::string fileName(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

std::string folderOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

std::string formatted(const char* format, ...) {
  char small[256];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(small, sizeof small, format, args);
  va_end(args);
  if (n < 0) return std::string();
  if (size_t(n) < sizeof small) return std::string(small, size_t(n));
  std::string out(size_t(n), '\0');
  va_start(args, format);
  std::vsnprintf(&out[0], out.size() + 1, format, args);
  va_end(args);
  return out;
}

}  // namespace prt
