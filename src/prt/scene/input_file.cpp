// input_file.cpp - see input_file.h.
#include "prt/scene/input_file.h"

#include <filesystem>

namespace prt {

std::string inputFileProblem(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status)) return path + ": is a directory, not " + what;
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) return path + ": not a regular file";
  return std::string();
}

}  // namespace prt
