// Resource bounds (issue 40): every thread count, horizon, duration and size a user can
// ask for is checked against common/limits.h before anything is allocated, and refused
// with exit 2 and one line naming the field. Every case runs under a time limit, so a
// regression that crashes, allocates without end or hangs fails here instead of hanging.

#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

// The most seconds a refused case may take: each answers in well under one.
constexpr int kTimeLimitS = 20;

struct Answer {
  int status = -1;  // exit status; 124 or 137 when the time limit ended it
  std::string err;  // standard error (and output)
};

// Runs `ampc ARGS` in `dir` under `timeout`, standard output merged into the error.
Answer RunInDir(const fs::path& dir, const std::string& args) {
  const std::string cmd = "cd '" + dir.string() + "' && timeout -k 5 " +
                          std::to_string(kTimeLimitS) + " " + AMPC_EXE + " " + args +
                          " 2>&1";
  Answer a;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return a;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) a.err.append(buf, n);
  const int status = pclose(pipe);
  a.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return a;
}

// The names in `dir`, recursively.
std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    names.push_back(fs::relative(e.path(), dir).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

struct Case {
  std::string what;
  std::string file;    // written as in.yaml when not empty
  std::string args;    // the command line
  std::string naming;  // the message names this (the field or option)
};

// Runs `c` in a fresh folder and checks: exit 2, one line starting "ampc: " that names
// the field, within the time limit, and nothing left behind.
void ExpectRefused(const Case& c, int index) {
  const fs::path dir =
      fs::path(::testing::TempDir()) / ("ampc_bounds_" + std::to_string(index));
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (!c.file.empty()) std::ofstream(dir / "in.yaml") << c.file;
  const std::vector<std::string> before = Entries(dir);
  const auto start = std::chrono::steady_clock::now();
  const Answer a = RunInDir(dir, c.args);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  SCOPED_TRACE(c.what + ": ampc " + c.args);
  EXPECT_EQ(a.status, 2) << a.err << " (after " << seconds << " s)";
  EXPECT_EQ(a.err.rfind("ampc: ", 0), 0u) << a.err;
  EXPECT_EQ(std::count(a.err.begin(), a.err.end(), '\n'), 1) << a.err;
  EXPECT_NE(a.err.find(c.naming), std::string::npos) << a.err;
  EXPECT_EQ(Entries(dir), before);
  fs::remove_all(dir);
}

const char kRun[] = "plant: {model: cart_pole}\ncontrollers: [lqg]\n";
const char kSweep[] = "controllers: [pid_pid]\ngrid: {scenario.duration: [1, 2]}\n";

TEST(BoundsTest, NoThreadCountOutsideTheLimitCrashesOrHangsAnyCommand) {
  const std::vector<std::pair<std::string, std::string>> commands = {
      {"", "study paper --no-figures --quiet --seeds 1..2 --out out"},
      {"", "study fair --quiet --out out"},
      {kRun, "study run --no-figures --quiet --config in.yaml --out out"},
      {"", "autotune --controller lqg_lqg --quiet --out t.yaml"},
      {kSweep, "sweep --quiet --config in.yaml --out w.csv"},
  };
  int index = 0;
  for (const auto& [file, command] : commands) {
    for (const char* threads : {"0", "-1", "1e6", "1000000", "200000"}) {
      ExpectRefused({"threads " + std::string(threads), file,
                     command + " --threads " + threads, "--threads"},
                    index++);
    }
  }
}

TEST(BoundsTest, NoHorizonOrSizeOfABillionCrashesOrHangs) {
  const std::string paper = "study paper --no-figures --quiet --config in.yaml --out out";
  const std::string run = "study run --no-figures --quiet --config in.yaml --out out";
  const std::string cart = "plant: {model: cart_pole}\n";
  const std::vector<Case> cases = {
      {"robot MPC prediction horizon",
       "controllers: [ampc_lqg]\nampc_lqg: {prediction_horizon: 1000000000}\n", paper,
       "prediction_horizon"},
      {"robot MPC prediction horizon 2e9",
       "controllers: [ampc_lqg]\nampc_lqg: {prediction_horizon: 2000000000}\n", paper,
       "prediction_horizon"},
      {"robot MPC control horizon",
       "controllers: [mpc_lqg]\nmpc_lqg: {control_horizon: 1000000000}\n", paper,
       "control_horizon"},
      {"robot NMPC horizon", "controllers: [nmpc_lqg]\nnmpc_lqg: {horizon: 1000000000}\n",
       paper, "horizon"},
      {"robot NMPC substeps",
       "controllers: [nmpc_lqg]\nnmpc_lqg: {substeps: 1000000000}\n", paper, "substeps"},
      {"robot NMPC iterations",
       "controllers: [nmpc_lqg]\nnmpc_lqg: {max_iterations: 1000000000}\n", paper,
       "max_iterations"},
      {"robot scenario duration", "controllers: [pid_pid]\nscenario: {duration: 1e9}\n",
       paper, "scenario.duration"},
      {"robot scenario duration 1e7",
       "controllers: [pid_pid]\nscenario: {duration: 1e7}\n", paper, "scenario.duration"},
      {"robot scenario duration 1e300",
       "controllers: [pid_pid]\nscenario: {duration: 1e300}\n", paper,
       "scenario.duration"},
      {"generic MPC horizon",
       cart + "controllers: [mpc]\nmpc: {prediction_horizon: 1000000000}\n", run,
       "prediction_horizon"},
      {"generic NMPC horizon",
       cart + "controllers: [nmpc]\nnmpc: {horizon: 1000000000}\n", run, "horizon"},
      {"generic scenario duration",
       cart + "controllers: [lqg]\nscenario: {duration: 1e9}\n", run,
       "scenario.duration"},
      {"simulate duration", "",
       "simulate --plant rigid --controller none --duration 1e9 --out s.csv",
       "--duration"},
      {"qp-bench horizon", "",
       "qp-bench --mpc-scaling --quiet --p 1000000000 --out r.json", "--p"},
      {"qp-bench states", "",
       "qp-bench --mpc-scaling --quiet --nx 1000000000 --out r.json", "--nx"},
      {"qp-bench inputs", "",
       "qp-bench --mpc-scaling --quiet --nu 1000000000 --out r.json", "--nu"},
      {"qp-bench variables", "",
       "qp-bench --mpc-scaling --quiet --nx 1000 --nu 1000 --p 500 --out r.json", "--p"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    ExpectRefused(cases[i], 100 + static_cast<int>(i));
  }
}

TEST(BoundsTest, GridsAboveTheLimitAreRefusedBeforeTheDesign) {
  // An LPV grid of kMaxSettingListLength + 1 points in a setting, and in a file.
  std::string grid = "controllers: [ampc_lqg]\nampc_lqg: {rho_grid: [";
  for (std::size_t i = 0; i <= kMaxSettingListLength; ++i) {
    grid += (i ? ", " : "") + std::to_string(0.2 + 1e-5 * static_cast<double>(i));
  }
  grid += "]}\n";
  const std::string paper = "study paper --no-figures --quiet --config in.yaml --out out";
  ExpectRefused({"rho_grid", grid, paper, "rho_grid"}, 200);

  std::string sweep = "controllers: [pid_pid]\ngrid:\n";
  for (const char* key :
       {"scenario.duration", "scenario.torque_limit", "scenario.initial_deg.0"}) {
    sweep += std::string("  ") + key + ": [";
    for (int v = 1; v <= 1000; ++v) sweep += (v > 1 ? ", " : "") + std::to_string(v);
    sweep += "]\n";
  }
  ExpectRefused(
      {"sweep of 1e9 runs", sweep, "sweep --quiet --config in.yaml --out w.csv", "grid"},
      201);
}

TEST(BoundsTest, ScenariosPastTheSampleLimitAreRefusedInTheLibraryToo) {
  try {
    ParseStudyConfig("scenario: {duration: 1e7}\n", "c.yaml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.duration"), std::string::npos)
        << e.what();
  }
  // At the limit itself a scenario is valid (10⁶ samples of 10 ms).
  EXPECT_NO_THROW(ParseStudyConfig("scenario: {duration: 10000}\n", "c.yaml"));
}

}  // namespace
}  // namespace ampc
