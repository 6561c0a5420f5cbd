// input_file.h - the check every reader makes on the file it is given, before opening it, and the read of a
// whole file up to a size limit.
#pragma once

#include <cstdint>
#include <string>

namespace prt {

// Empty, or why path cannot be read as an input (`what`: "a glTF file", "a manifest", ...): "PATH: is a
// directory, not WHAT", or "PATH: not a regular file" (a FIFO, whose open would wait for a writer for ever,
// or a device). A path that does not exist is left to the caller's open, which says so. (The image module,
// scene/image_io.cpp, has its own copy: it is a separate shared object.)
std::string inputFileProblem(const std::string& path, const std::string& what);

// The whole file into *data, after inputFileProblem(path, what), if it has at most `limit` bytes. False with
// *error "PATH: ..." otherwise ("cannot open the file", "the file is N bytes, over the limit of L", "cannot
// read the file", or inputFileProblem's).
bool readInputFile(const std::string& path, const std::string& what, uint64_t limit, std::string* data, std::string* error);

}  // namespace prt
