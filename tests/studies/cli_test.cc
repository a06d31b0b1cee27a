#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

namespace {

// Runs the ampc executable through the shell; returns its exit status.
int RunAmpcExe(const std::string& args, std::string* output = nullptr) {
  const std::string cmd = std::string(AMPC_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliTest, HelpAndVersionExitZero) {
  std::string out;
  EXPECT_EQ(RunAmpcExe("--help", &out), 0);
  EXPECT_NE(out.find("solvers"), std::string::npos);
  EXPECT_EQ(RunAmpcExe("--version", &out), 0);
  EXPECT_NE(out.find("ampc 0."), std::string::npos);
}

TEST(CliTest, BadUsageExitsTwo) {
  EXPECT_EQ(RunAmpcExe("no-such-command"), 2);
  EXPECT_EQ(RunAmpcExe(""), 2);
}

TEST(CliTest, SolversListsTheRegistry) {
  std::string out;
  EXPECT_EQ(RunAmpcExe("solvers", &out), 0);
  EXPECT_NE(out.find("admm"), std::string::npos);
  EXPECT_NE(out.find("ipopt"), std::string::npos);
}

}  // namespace
