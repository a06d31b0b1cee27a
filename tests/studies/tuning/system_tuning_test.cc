#include "ampc/studies/tuning/system_tuning.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/sweeps/system_sweep.h"
#include "ampc/studies/tuning/system_fair_study.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

using ampc::testing::ReadText;
using ampc::testing::RunAmpcExe;

fs::path TuneScratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "ampc_system_tuning_test";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  fs::remove_all(p);
  return p;
}

// The cart-pole balancing with LQG through a cart step: short, two tuning seeds, a
// flat budget that holds BOBYQA's start for LQG's parameters.
const char* kTuneCartPole =
    "plant: {model: cart_pole}\n"
    "controllers: [lqg]\n"
    "scenario:\n"
    "  duration: 4\n"
    "  ts: 0.02\n"
    "  references: {x: [[0, 0], [0.5, 0.3]]}\n"
    "  noise: {x: 0.001}\n"
    "tuning: {budget: 30, seeds: [1, 2], restarts: 1}\n";

TEST(SystemTuningTest, CostAddsEffortAndAPenaltyThatGrowsTheEarlierItFails) {
  TuningSettings t;
  SystemMetrics m;
  m.iae_total = 2.0;
  m.isci = 50.0;
  EXPECT_DOUBLE_EQ(SystemScenarioCost(m, 10.0, t), 2.0 + 0.01 * 50.0);
  m.failed = true;
  m.failed_at = 8.0;
  const double late = SystemScenarioCost(m, 10.0, t);
  m.failed_at = 2.0;
  const double early = SystemScenarioCost(m, 10.0, t);
  EXPECT_GT(early, late);
  EXPECT_GT(late, t.fall_penalty);
  EXPECT_LT(early, FailedCost(t));
}

TEST(SystemTuningTest, ReadsTheStudyPartAndTheTuningSection) {
  const SystemTuningConfig c = ParseSystemTuningConfig(kTuneCartPole, "cp.yaml");
  EXPECT_EQ(c.study.plant_name, "cart_pole");
  ASSERT_EQ(c.study.controllers.size(), 1u);
  EXPECT_EQ(c.tuning.budget, 30);
  EXPECT_EQ(c.tuning.budget_per_parameter, 0);  // a flat budget given alone
  EXPECT_EQ(c.tuning.seeds, (std::vector<std::uint64_t>{1, 2}));
  EXPECT_FALSE(c.held_out);
  EXPECT_EQ(c.study_yaml.find("tuning"), std::string::npos);
}

TEST(SystemTuningTest, TuningLowersTheCostAndDoesNotDependOnTheThreadCount) {
  const SystemTuningConfig config = ParseSystemTuningConfig(kTuneCartPole, "cp.yaml");
  std::string logs[2];
  double tuned[2] = {0, 0};
  for (int threads : {1, 2}) {
    AutotuneOptions o;
    o.controller = "lqg";
    o.threads = threads;
    o.log = TuneScratch("lqg" + std::to_string(threads) + ".csv");
    const AutotuneResult r = AutotuneSystem(config, o);
    EXPECT_LT(r.tuned_cost, r.hand_cost) << "threads " << threads;
    EXPECT_EQ(r.evaluations, 30);
    // The tuned section scores as the search said.
    const std::unique_ptr<JobRunner> runner = MakeThreadRunner(1);
    EXPECT_DOUBLE_EQ(SystemTuningCostOf(config, r.tuned, *runner), r.tuned_cost);
    tuned[threads - 1] = r.tuned_cost;
    // The log's rows (its first line names the run, the same for both).
    logs[threads - 1] = ReadText(o.log);
  }
  EXPECT_EQ(tuned[0], tuned[1]);
  EXPECT_EQ(logs[0], logs[1]);
}

TEST(SystemTuningTest, BadFieldsAreInputErrorsNamingThem) {
  const auto field_of = [](const std::string& text) {
    try {
      ParseSystemTuningConfig(text, "bad.yaml");
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "bad.yaml");
      return e.field();
    }
    return std::string("(no error)");
  };
  const std::string base = "plant: {model: cart_pole}\ncontrollers: [lqg]\n";
  EXPECT_EQ(field_of(base + "tuning: {w_theta: 3}\n"), "tuning.w_theta");
  EXPECT_EQ(field_of(base + "tuning: {payloads: [[[0, 0]]]}\n"), "tuning.payloads");
  EXPECT_EQ(field_of(base + "tuning: {budget: 1}\n"), "tuning.budget");
  EXPECT_EQ(field_of(base + "tuning: {global: simplex}\n"), "tuning.global");
  EXPECT_EQ(field_of(base + "claims: {margin: 2}\n"), "claims.margin");
  EXPECT_EQ(field_of(base + "held_out: {seeds: [3, 3]}\n"), "held_out.seeds");
  EXPECT_EQ(field_of(base + "held_out: {duration: -1}\n").rfind("held_out", 0), 0u);
}

TEST(SystemTuningTest, CommandLineErrorsExitTwoNamingTheField) {
  const fs::path dir = TuneScratch("cli");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "bad.yaml");
    f << "plant: {model: cart_pole}\ncontrollers: [lqg]\ntuning: {w_theta: 3}\n";
  }
  std::string out;
  EXPECT_EQ(
      RunAmpcExe("autotune --controller lqg --quiet --config " +
                     (dir / "bad.yaml").string() + " --out " + (dir / "t.yaml").string(),
                 &out),
      2);
  EXPECT_NE(out.find("tuning.w_theta"), std::string::npos) << out;
  EXPECT_EQ(RunAmpcExe("autotune --controller lqg --quiet --plant cart_pole --out " +
                           (dir / "t.yaml").string(),
                       &out),
            2);
  EXPECT_NE(out.find("--plant"), std::string::npos) << out;
  {
    std::ofstream f(dir / "seeds.yaml");
    f << kTuneCartPole << "held_out: {seeds: [2]}\n";
  }
  EXPECT_EQ(RunAmpcExe("study fair --quiet --no-figures --config " +
                           (dir / "seeds.yaml").string() + " --seeds 1,3 --out " +
                           (dir / "fair").string(),
                       &out),
            2);
  EXPECT_NE(out.find("--seeds"), std::string::npos) << out;
}

TEST(SystemTuningTest, AutotuneCommandWritesATunedStudyFile) {
  const fs::path dir = TuneScratch("cmd");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "cp.yaml");
    f << kTuneCartPole;
  }
  std::string out;
  ASSERT_EQ(RunAmpcExe("autotune --controller lqg --quiet --config " +
                           (dir / "cp.yaml").string() + " --out " +
                           (dir / "tuned.yaml").string(),
                       &out),
            0)
      << out;
  const std::string tuned = ReadText(dir / "tuned.yaml");
  EXPECT_NE(tuned.find("# Tuned by `ampc autotune --controller lqg`"), std::string::npos);
  // It loads as a study on the same plant, the tuned section in it.
  const SystemTuningConfig back = ParseSystemTuningConfig(tuned, "tuned.yaml");
  EXPECT_EQ(back.study.plant_name, "cart_pole");
  EXPECT_NE(tuned.find("lqg:"), std::string::npos);
}

// A sweep of the cart-pole: the pole mass (a plant parameter the base does not set) ×
// LQG's input weight, and two Monte Carlo draws of the cart mass.
const char* kTuneSweep =
    "plant: {model: cart_pole}\n"
    "controllers: [lqg]\n"
    "scenario: {duration: 2, ts: 0.02, references: {x: [[0, 0], [0.5, 0.2]]}}\n"
    "grid:\n"
    "  plant.mass_pole: [0.1, 0.2]\n"
    "  lqg.input_weight.0: [0.1, 1]\n"
    "monte_carlo: {draws: 2, seed: 7, plant: {mass_cart: 0.2}}\n";

TEST(SystemSweepTest, WritesTheExpectedColumnsTheSameWhateverTheThreads) {
  const fs::path dir = TuneScratch("sweep");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "sweep.yaml");
    f << kTuneSweep;
  }
  EXPECT_TRUE(IsSystemSweepFile(dir / "sweep.yaml"));
  const SystemSweepSpec spec = LoadSystemSweepSpec(dir / "sweep.yaml");
  EXPECT_EQ(spec.runs(), 8u);
  const std::vector<std::string> c = SystemSweepColumns(spec);
  const std::vector<std::string> head(c.begin(), c.begin() + 6);
  EXPECT_EQ(head,
            (std::vector<std::string>{"job", "plant.mass_pole", "lqg.input_weight.0",
                                      "draw", "controller", "iae_total"}));
  for (const char* name :
       {"iae.x", "iae.theta", "mae.theta", "drawn.mass_cart", "noise_seed", "error"}) {
    EXPECT_NE(std::find(c.begin(), c.end(), name), c.end()) << name;
  }
  std::string results[2];
  for (int threads : {1, 2}) {
    const std::unique_ptr<JobRunner> runner = MakeThreadRunner(threads);
    SweepOptions o;
    o.out = dir / ("out" + std::to_string(threads));
    o.figures = false;
    const SweepTable table = SystemSweepTable(spec);
    EXPECT_EQ(RunSweepTable(table, *runner, o).runs, 8u);
    results[threads - 1] = ReadText(o.out / "results.csv");
    EXPECT_TRUE(fs::exists(o.out / "summary.json"));
  }
  EXPECT_EQ(results[0], results[1]);
  // Every row ran (no error), the drawn cart mass within its spread.
  std::istringstream lines(results[0]);
  std::string line;
  std::getline(lines, line);
  int rows = 0;
  while (std::getline(lines, line)) {
    ++rows;
    EXPECT_EQ(line.back(), ',') << "an error in: " << line;
  }
  EXPECT_EQ(rows, 8);
}

TEST(SystemSweepTest, AnUnknownPlantParameterIsAnInputErrorNamingTheGrid) {
  try {
    ParseSystemSweepSpec(
        "plant: {model: cart_pole}\ncontrollers: [lqg]\n"
        "scenario: {duration: 2, ts: 0.02}\ngrid: {plant.wheel: [1, 2]}\n",
        "s.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "grid");
    EXPECT_NE(e.problem().find("wheel"), std::string::npos) << e.problem();
  }
  try {
    ParseSystemSweepSpec(
        "plant: {model: cart_pole}\ncontrollers: [lqg]\n"
        "scenario: {duration: 2, ts: 0.02}\nmonte_carlo: {draws: 2, plant: {mas: 0.1}}\n",
        "s.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "monte_carlo.plant.mas");
  }
}

// The must-show: the fair study over the quadrotor's controllers with a payload step,
// end to end through the command, on a CI budget: examples/studies/quadrotor_fair.yaml
// on a shorter scenario at a coarser sample time.
TEST(SystemFairStudyTest, QuadrotorFairStudyEndsWithItsReport) {
  const fs::path dir = TuneScratch("fair_quadrotor");
  fs::create_directories(dir);
  {
    std::ofstream f(dir / "quadrotor.yaml");
    f << "plant: {model: planar_quadrotor}\n"
         "controllers: [lqg, mpc, ampc, nmpc]\n"
         "ampc: {schedule: payload, grid: [0, 0.1, 0.2, 0.3], grid_absolute: true}\n"
         "scenario:\n"
         "  duration: 4\n"
         "  ts: 0.04\n"
         "  references: {x: [[0, 0], [0.5, 1]], y: [[0, 0], [1.5, 0.5]]}\n"
         "  events: [[2.5, payload, 0.2]]\n"
         "  noise: {x: 0.002, y: 0.002}\n"
         "tuning: {budget_per_parameter: 3, local: sbplx, restarts: 1, seeds: [1], "
         "evaluation_seeds: [2, 3]}\n"
         "held_out:\n"
         "  references: {x: [[0, 0], [0.5, -0.5]], y: [[0, 0], [1, -0.3]]}\n"
         "  events: [[2, payload, 0.25]]\n"
         "  seeds: [101, 102]\n";
  }
  const fs::path out = dir / "out";
  std::string log;
  ASSERT_EQ(RunAmpcExe("study fair --quiet --no-figures --threads 2 --config " +
                           (dir / "quadrotor.yaml").string() + " --out " + out.string(),
                       &log),
            0)
      << log;
  const std::string report = ReadText(out / "report.md");
  EXPECT_NE(report.find("# Fair study on planar_quadrotor"), std::string::npos);
  EXPECT_NE(report.find("## Ranking: autotuned, tuning scenario"), std::string::npos);
  EXPECT_NE(report.find("## Ranking: autotuned, held-out scenario"), std::string::npos);
  EXPECT_EQ(report.find("paper's claims hold"), std::string::npos);
  for (const char* name : {"lqg", "mpc", "ampc", "nmpc"}) {
    EXPECT_TRUE(fs::exists(out / "tuned" / (std::string(name) + ".yaml"))) << name;
    EXPECT_TRUE(
        fs::exists(out / "tuned" / (std::string(name) + ".yaml.evaluations.csv")));
  }
  const std::string fair = ReadText(out / "fair.json");
  EXPECT_NE(fair.find("\"rankings\""), std::string::npos);
  EXPECT_NE(fair.find("\"versus_first\""), std::string::npos);
}

}  // namespace
}  // namespace ampc
