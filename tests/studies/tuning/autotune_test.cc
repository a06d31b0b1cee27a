#include "ampc/studies/tuning/autotune.h"

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/engine/study_config.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

using ampc::testing::ReadText;

// A short tuning problem: 8 s with a position step, two noise seeds, a small budget
// (the smallest that holds the local stage of lqg_lqg's 14 parameters: 59).
StudyConfig SmallConfig() {
  return ParseStudyConfig(
      "scenario: {duration: 8, reference: [[0, 0], [2, 0.5]], payload: [[0, 0], [5, "
      "0.2]]}\n"
      "tuning: {budget: 60, seeds: [1, 2]}\n",
      "small.yaml");
}

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "ampc_autotune_test";
  fs::create_directories(dir);
  return dir / name;
}

TEST(AutotuneTest, CostGrowsTheEarlierTheRobotFalls) {
  TuningSettings t;
  RunMetrics m;
  m.iae_x = 2.0;
  m.iae_theta = 0.1;
  m.isci = 100.0;
  EXPECT_DOUBLE_EQ(ScenarioCost(m, 10.0, t), 2.0 + 10.0 * 0.1 + 0.01 * 100.0);
  m.fell = true;
  m.fell_at = 8.0;
  const double late = ScenarioCost(m, 10.0, t);
  m.fell_at = 2.0;
  const double early = ScenarioCost(m, 10.0, t);
  EXPECT_GT(early, late);
  EXPECT_GT(late, t.fall_penalty);
  EXPECT_LT(early, FailedCost(t));
}

TEST(AutotuneTest, TunedBeatsHandTunedAndDoesNotDependOnTheThreadCount) {
  const StudyConfig config = SmallConfig();
  std::string files[2];
  for (int threads : {1, 2}) {
    AutotuneOptions o;
    o.controller = "lqg_lqg";
    o.threads = threads;
    o.log = Scratch("threads" + std::to_string(threads) + ".csv");
    fs::remove(o.log);
    const AutotuneResult r = Autotune(config, o);
    EXPECT_LT(r.tuned_cost, r.hand_cost);
    EXPECT_EQ(r.evaluations, config.tuning.budget);
    files[threads - 1] = TunedConfigYaml(config, r);
    // The tuned file loads as a study configuration with the tuned section.
    const StudyConfig back = ParseStudyConfig(files[threads - 1], "tuned.yaml");
    EXPECT_TRUE(back.Settings("lqg_lqg") == r.tuned);
    EXPECT_DOUBLE_EQ(TuningCostOf(back, back.Settings("lqg_lqg")), r.tuned_cost);
  }
  EXPECT_EQ(files[0], files[1]);
}

TEST(AutotuneTest, AResumedRunEndsWhereAnUninterruptedOneWould) {
  const StudyConfig config = SmallConfig();
  AutotuneOptions o;
  o.controller = "pid_pid";
  o.log = Scratch("resume.csv");
  fs::remove(o.log);
  const std::string whole = TunedConfigYaml(config, Autotune(config, o));
  // Interrupted after 10 evaluations, in the middle of writing the 11th line.
  std::istringstream lines(ReadText(o.log));
  std::string kept, line;
  for (int i = 0; i < 4 + 10 && std::getline(lines, line); ++i) kept += line + "\n";
  std::getline(lines, line);
  kept += line.substr(0, line.size() / 2);
  std::ofstream(o.log, std::ios::binary) << kept;
  o.resume = true;
  const AutotuneResult resumed = Autotune(config, o);
  EXPECT_GE(resumed.reused, 10);
  EXPECT_EQ(TunedConfigYaml(config, resumed), whole);
  // A cost that is not a number is refused (it once read as 0), naming line and column.
  {
    std::istringstream all(ReadText(o.log));
    std::string text;
    for (int i = 0; i < 5 && std::getline(all, line); ++i) text += line + "\n";
    const std::size_t a = text.rfind('\n', text.size() - 2) + 1;  // the 5th line
    const std::size_t b = text.find(',', a) + 1, e = text.find(',', b);
    std::ofstream(o.log, std::ios::binary) << text.substr(0, b) + "abc" + text.substr(e);
    try {
      Autotune(config, o);
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& err) {
      EXPECT_EQ(err.file(), o.log.string());
      EXPECT_EQ(err.field(), "cost");
      EXPECT_EQ(err.problem(), "'abc' is not a finite number at line 5");
    }
  }
  // A log of another run is refused.
  AutotuneOptions other = o;
  other.controller = "lqg_lqg";
  EXPECT_THROW(Autotune(config, other), InputError);
}

// The command killed with SIGKILL part-way, then resumed, writes the same file as an
// uninterrupted run.
TEST(AutotuneTest, KilledAndResumedCommandWritesTheSameFile) {
  const fs::path cfg = Scratch("kill.yaml");
  std::ofstream(cfg) << "scenario: {duration: 8, reference: [[0, 0], [2, 0.5]]}\n"
                        "tuning: {budget: 52}\n";
  const fs::path a = Scratch("kill_a.yaml"), b = Scratch("kill_b.yaml");
  for (const fs::path& p : {a, b}) {
    fs::remove(p);
    fs::remove(p.string() + ".evaluations.csv");
  }
  const std::string args =
      "autotune --controller fbl_lqg --quiet --config " + cfg.string();
  std::string out;
  ASSERT_EQ(ampc::testing::RunAmpcExe(args + " --out " + a.string(), &out), 0) << out;
  const std::string kill = "timeout -s KILL 0.4 " + std::string(AMPC_EXE) + " " + args +
                           " --out " + b.string();
  const int status = std::system(kill.c_str());
  (void)status;  // killed (137) or, on a fast machine, done
  ASSERT_EQ(ampc::testing::RunAmpcExe(args + " --resume --out " + b.string(), &out), 0)
      << out;
  EXPECT_EQ(ReadText(a), ReadText(b));
  EXPECT_EQ(ampc::testing::RunAmpcExe(args + " --budget 1 --out " + b.string(), &out), 2);
  EXPECT_NE(out.find("--budget"), std::string::npos) << out;
}

// `ampc study fair` end to end on a small problem: every cascade tuned, the tuned files
// load, the report judges the claims hand-tuned and tuned.
TEST(FairStudyTest, TunesEveryCascadeAndReportsBothSets) {
  const fs::path cfg = Scratch("fair.yaml");
  std::ofstream(cfg) << "scenario: {duration: 8, reference: [[0, 0], [2, 0.5]], "
                        "payload: [[0, 0], [5, 0.2]]}\n";
  const fs::path dir = Scratch("fair");
  fs::remove_all(dir);
  const std::string args =
      "study fair --quiet --budget-per-parameter 5 --seeds 2..3 --held-out-seeds 7 "
      "--no-figures --threads 2 --config " +
      cfg.string() + " --out " + dir.string();
  std::string out;
  ASSERT_EQ(ampc::testing::RunAmpcExe(args, &out), 0) << out;
  const std::string report = ReadText(dir / "report.md");
  EXPECT_NE(report.find("every cascade autotuned"), std::string::npos);
  EXPECT_NE(report.find("Held-out scenario"), std::string::npos);
  for (const char* name : {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg", "mpc_lqg"}) {
    const StudyConfig tuned =
        LoadStudyConfig(dir / "tuned" / (std::string(name) + ".yaml"));
    EXPECT_EQ(tuned.sections.count(name), 1u) << name;
  }
  EXPECT_TRUE(fs::exists(dir / "fair.json"));
  // A second run into the same folder without --resume would mix: refused.
  EXPECT_EQ(ampc::testing::RunAmpcExe(args, &out), 2);
  EXPECT_NE(out.find("--resume"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace ampc
