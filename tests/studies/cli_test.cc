#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "run_ampc.h"

namespace {

using ampc::testing::RunAmpcExe;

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

namespace {

TEST(CliTest, StudyWritesItsOutputsAndRejectsBadConfig) {
  const std::string dir = ::testing::TempDir() + "/ampc_cli_study";
  const std::string config = ::testing::TempDir() + "/ampc_cli_study.yaml";
  {
    std::FILE* f = std::fopen(config.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("scenario: {duration: 5}\ncontrollers: [pid_pid, ampc_lqg]\n", f);
    std::fclose(f);
  }
  std::string out;
  ASSERT_EQ(
      RunAmpcExe("study paper --no-figures --quiet --config " + config + " --out " + dir,
                 &out),
      0)
      << out;
  EXPECT_NE(out.find("report.md"), std::string::npos);
  for (const char* file : {"/metrics.json", "/timing.json", "/report.md",
                           "/traces/pid_pid.csv", "/traces/ampc_lqg.csv"}) {
    std::FILE* f = std::fopen((dir + file).c_str(), "r");
    EXPECT_NE(f, nullptr) << file;
    if (f != nullptr) std::fclose(f);
  }
  {
    std::FILE* f = std::fopen(config.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs("scenario: {duration: 5, plant: moon}\n", f);
    std::fclose(f);
  }
  EXPECT_EQ(
      RunAmpcExe("study paper --no-figures --config " + config + " --out " + dir, &out),
      2);
  EXPECT_NE(out.find(config), std::string::npos) << out;
  EXPECT_NE(out.find("scenario"), std::string::npos) << out;
  EXPECT_EQ(RunAmpcExe("study paper --controllers pid_pid,nope --out " + dir, &out), 2);
}

}  // namespace
