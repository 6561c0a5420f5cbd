// input_file.cpp - see input_file.h.
#include "prt/scene/input_file.h"

#include <filesystem>
#include <fstream>

namespace prt {

std::string inputFileProblem(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status)) return path + ": is a directory, not " + what;
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) return path + ": not a regular file";
  return std::string();
}

bool readInputFile(const std::string& path, const std::string& what, uint64_t limit, std::string* data, std::string* error) {
  *error = inputFileProblem(path, what);
  if (!error->empty()) return false;
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) {
    *error = path + ": cannot open the file";
    return false;
  }
  const std::streamoff size = f.tellg();
  if (size < 0) {
    *error = path + ": cannot read the file";
    return false;
  }
  if (uint64_t(size) > limit) {
    *error = path + ": the file is " + std::to_string(size) + " bytes, over the limit of " + std::to_string(limit);
    return false;
  }
  data->resize(size_t(size));
  f.seekg(0);
  if (size > 0 && !f.read(&(*data)[0], size)) {
    *error = path + ": cannot read the file";
    return false;
  }
  return true;
}

}  // namespace prt
