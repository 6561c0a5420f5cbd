// input_file.h - the check every reader makes on the file it is given, before opening it.
#pragma once

#include <string>

namespace prt {

// Empty, or why path cannot be read as an input (`what`: "a glTF file", "a manifest", ...): "PATH: is a
// directory, not WHAT", or "PATH: not a regular file" (a FIFO, whose open would wait for a writer for ever,
// or a device). A path that does not exist is left to the caller's open, which says so. (The image module,
// scene/image_io.cpp, has its own copy: it is a separate shared object.)
std::string inputFileProblem(const std::string& path, const std::string& what);

}  // namespace prt
