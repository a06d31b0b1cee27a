#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "support/run_ampc.h"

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
  // A repeated seed would count one noise realization twice: refused, naming it.
  EXPECT_EQ(RunAmpcExe("study paper --no-figures --seeds 1,2,2 --out " + dir, &out), 2);
  EXPECT_NE(out.find("--seeds"), std::string::npos) << out;
  EXPECT_NE(out.find("seed 2 is repeated"), std::string::npos) << out;
}

// A study folder is replaced whole: a new run never mixes with an old one, a failed run
// leaves the old one, and a folder holding anything else is not touched.
TEST(CliTest, StudyReplacesItsFolderWholeOrNotAtAll) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "ampc_cli_replace";
  fs::remove_all(dir);
  const std::string base = "study paper --no-figures --quiet --out " + dir.string();
  std::string out;
  ASSERT_EQ(RunAmpcExe(base + " --controllers pid_pid,lqg_lqg", &out), 0) << out;
  EXPECT_TRUE(fs::exists(dir / "traces" / "lqg_lqg.csv"));
  EXPECT_TRUE(fs::exists(dir / "config.yaml"));
  ASSERT_EQ(RunAmpcExe(base + " --controllers pid_pid", &out), 0) << out;
  EXPECT_FALSE(fs::exists(dir / "traces" / "lqg_lqg.csv"));  // not mixed in
  // A run that fails (rho outside the grid) leaves the previous output as it was.
  const fs::path config = fs::path(::testing::TempDir()) / "ampc_cli_replace.yaml";
  std::ofstream(config) << "ampc_lqg: {rho_grid: [0.2, 0.3]}\n";
  EXPECT_EQ(
      RunAmpcExe(base + " --controllers ampc_lqg --config " + config.string(), &out), 1);
  EXPECT_NE(out.find("outside the grid"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "traces" / "pid_pid.csv"));
  EXPECT_FALSE(fs::exists(dir / "traces" / "ampc_lqg.csv"));
  for (const fs::directory_entry& e : fs::directory_iterator(dir.parent_path())) {
    EXPECT_EQ(e.path().filename().string().find("ampc_cli_replace.partial"),
              std::string::npos);
  }
  // A folder with other files is refused before any work, and kept.
  std::ofstream(dir / "notes.txt") << "mine\n";
  EXPECT_EQ(RunAmpcExe(base + " --controllers pid_pid", &out), 2);
  EXPECT_NE(out.find("notes.txt"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_EQ(RunAmpcExe("study paper --out /nonexistent/dir/study", &out), 2);
  EXPECT_NE(out.find("parent folder"), std::string::npos) << out;
  fs::remove_all(dir);
}

// Both `ampc study paper` spellings of the paper study give the same metrics.
TEST(CliTest, DefaultsAndTheShippedConfigGiveIdenticalMetrics) {
  namespace fs = std::filesystem;
  const fs::path a = fs::path(::testing::TempDir()) / "ampc_cli_defaults_a";
  const fs::path b = fs::path(::testing::TempDir()) / "ampc_cli_defaults_b";
  fs::remove_all(a);
  fs::remove_all(b);
  std::string out;
  ASSERT_EQ(RunAmpcExe("study paper --no-figures --quiet --out " + a.string(), &out), 0)
      << out;
  ASSERT_EQ(
      RunAmpcExe("study paper --no-figures --quiet --config " AMPC_SOURCE_DIR_FOR_TESTS
                 "/studies/paper_study.yaml --out " +
                     b.string(),
                 &out),
      0)
      << out;
  const auto read = [](const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  const std::string metrics = read(a / "metrics.json");
  EXPECT_EQ(metrics, read(b / "metrics.json"));
  for (const char* name : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    EXPECT_NE(metrics.find(std::string("\"") + name + "\""), std::string::npos) << name;
  }
  fs::remove_all(a);
  fs::remove_all(b);
}

}  // namespace
