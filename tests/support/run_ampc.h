#pragma once

// Test helper: runs the ampc executable of this build (AMPC_EXE) through the shell.

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace ampc::testing {

/// Runs `ampc ARGS` with standard error merged into standard output; returns the exit
/// status (−1 when it could not run or was killed) and stores the output if asked.
inline int RunAmpcExe(const std::string& args, std::string* output = nullptr) {
  const std::string cmd = std::string(AMPC_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace ampc::testing
