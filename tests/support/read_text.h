#pragma once

// Test helper: the whole content of a file as a string.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace ampc::testing {

/// The bytes of the file at `path`; empty when it cannot be read.
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace ampc::testing
