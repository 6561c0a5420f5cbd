// paths.h - the parts of a path and printf into a string, the one place each is written (every layer
// above uses them).
//
// Paths are split at their last '/' (POSIX; no normalisation, no file system access), so a path and the
// names built from it stay as the user wrote them in messages and manifests.
#pragma once

#include <string>

namespace prt {

// The last component of path: "out/a.json" -> "a.json", "a.json" -> "a.json", "out/" -> "".
std::string fileName(const std::string& path);

// The folder part of path with its '/', to put before a sibling's name: "out/a.json" -> "out/",
// "/a.json" -> "/", "a.json" -> "" (the current folder).
std::string folderOf(const std::string& path);

// printf into a std::string (any length).
std::string formatted(const char* format, ...) __attribute__((format(printf, 1, 2)));

}  // namespace prt
