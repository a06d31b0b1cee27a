#pragma once

// Runs a shell command for the codegen tests (compilers, nm, ld). Test helper.

#include <array>
#include <cstdio>
#include <string>

namespace ampc::testing {

// Runs `command` with its standard error joined to its output; returns the exit status
// (0: success) and the output in `*out`.
inline int RunCommand(const std::string& command, std::string* out) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 512> buffer{};
  out->clear();
  while (fgets(buffer.data(), buffer.size(), pipe) != nullptr) *out += buffer.data();
  return pclose(pipe);
}

}  // namespace ampc::testing
