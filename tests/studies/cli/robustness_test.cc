// Robustness of the study engine and the `ampc` command (issue 16): numerical trouble is
// data, design failures are named, output paths are checked before the work, and an
// interrupted command keeps what is complete and replaces nothing.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/log_data.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/tuning/autotune.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

extern char** environ;

namespace ampc {
namespace {

namespace fs = std::filesystem;
using ampc::testing::RunAmpcExe;

// Balances for `good_steps` samples like a stiff PD, then returns NaN.
class NanAfterCascade final : public CascadeController {
 public:
  explicit NanAfterCascade(int good_steps) : good_steps_(good_steps) {}
  std::string_view name() const override { return "test_nan"; }
  CascadeOutput Step(const CascadeMeasurement& m) override {
    CascadeOutput out;
    out.torque = steps_++ < good_steps_ ? -200.0 * (0.0 - m.theta)
                                        : std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  void Reset() override { steps_ = 0; }

 private:
  int good_steps_;
  int steps_ = 0;
};

// A controller whose design fails as a Riccati solver does.
ControllerDefinition BrokenDesignController() {
  ControllerDefinition d;
  d.name = "test_broken_design";
  d.label = "Broken design";
  d.settings.push_back(NumberSetting("q", 1.0, "weight").Search(0.1, 10, true));
  d.build = [](const ControllerSettings&,
               const ControllerContext&) -> std::unique_ptr<CascadeController> {
    throw std::runtime_error("SolveDare: the doubling iteration diverged");
  };
  return d;
}

void EnsureBrokenController() {
  static const bool done = [] {
    RegisterController(BrokenDesignController());
    return true;
  }();
  (void)done;
}

Scenario Short(double duration) {
  Scenario s = PaperScenario();
  s.duration = duration;
  s.plant = "rigid";
  s.reference.points = {{0, 0}};
  s.payload.points = {{0, 0}};
  return s;
}

TEST(RobustnessTest, ADivergingRunStopsWithTheStepAndTheState) {
  NanAfterCascade controller(25);
  const ClosedLoopResult r = RunClosedLoop(PlantParameters{}, Short(2.0), controller);
  EXPECT_TRUE(r.metrics.diverged);
  ASSERT_TRUE(r.metrics.diverged_at.has_value());
  EXPECT_NEAR(*r.metrics.diverged_at, 0.25, 1e-12);
  EXPECT_EQ(r.rows.size(), 25u);  // the failing sample is not logged
  EXPECT_NE(r.metrics.divergence.find("step 25"), std::string::npos)
      << r.metrics.divergence;
  EXPECT_NE(r.metrics.divergence.find("torque nan"), std::string::npos);
  EXPECT_NE(r.metrics.divergence.find("state q = ["), std::string::npos);
  // No silent NaN metric: the metrics cover the samples before.
  EXPECT_TRUE(std::isfinite(r.metrics.iae_x));
  EXPECT_TRUE(std::isfinite(r.metrics.iae_theta));
  EXPECT_TRUE(std::isfinite(r.metrics.isci));
}

TEST(RobustnessTest, ARunThatStaysFiniteIsNotDiverged) {
  NanAfterCascade controller(1 << 30);
  const ClosedLoopResult r = RunClosedLoop(PlantParameters{}, Short(0.5), controller);
  EXPECT_FALSE(r.metrics.diverged);
  EXPECT_TRUE(r.metrics.divergence.empty());
}

TEST(RobustnessTest, ADesignFailureNamesTheReasonAndTheParameters) {
  EnsureBrokenController();
  const ControllerSettings s(FindController("test_broken_design"));
  ControllerContext context;
  try {
    s.Build(context);
    FAIL() << "no DesignError";
  } catch (const DesignError& e) {
    EXPECT_EQ(e.reason(), "SolveDare: the doubling iteration diverged");
    EXPECT_EQ(e.parameters(), "q = 1");
    EXPECT_NE(std::string(e.what()).find("controller test_broken_design: design failed"),
              std::string::npos)
        << e.what();
  }
}

TEST(RobustnessTest, TheTunerScoresAFailedDesignAsFailedAndSaysWhy) {
  EnsureBrokenController();
  StudyConfig config;
  config.scenario = Short(1.0);
  config.tuning.seeds = {1, 2};
  const ControllerSettings s(FindController("test_broken_design"));
  std::string why;
  EXPECT_EQ(TuningCostOf(config, s, 1, &why), FailedCost(config.tuning));
  EXPECT_NE(why.find("design failed: SolveDare"), std::string::npos) << why;
  EXPECT_NE(why.find("q = 1"), std::string::npos) << why;
}

TEST(RobustnessTest, AnInterruptIsNotSwallowedByTheEngine) {
  ClearInterrupt();
  InterruptHandler handler;
  ::raise(SIGTERM);
  EXPECT_EQ(InterruptSignal(), SIGTERM);
  NanAfterCascade controller(1 << 30);
  try {
    RunClosedLoop(PlantParameters{}, Short(0.5), controller);
    FAIL() << "not interrupted";
  } catch (const Interrupted& e) {
    EXPECT_EQ(e.exit_status(), 143);
    EXPECT_EQ(e.signal_name(), "SIGTERM");
  }
  ClearInterrupt();
}

TEST(RobustnessTest, OutputPathsAreCheckedBeforeTheWork) {
  const fs::path dir = fs::path(::testing::TempDir()) / "ampc_robust_out";
  fs::remove_all(dir);
  fs::create_directories(dir / "a_folder.csv");
  EXPECT_THROW(CheckOutputFile(dir / "a_folder.csv"), InputError);
  EXPECT_THROW(CheckOutputFile(dir / "missing" / "x.csv"), InputError);
  EXPECT_NO_THROW(CheckOutputFile(dir / "x.csv"));
  EXPECT_THROW(CheckOutputFile("/proc/1/x.csv"), InputError);
  EXPECT_THROW(OutputFolder::Check(dir / "missing" / "study", {}), InputError);
  EXPECT_NO_THROW(OutputFolder::Check(dir / "new_study/", {}));
  // Also at write time, not only before: never "filesystem error: cannot rename".
  EXPECT_THROW(WriteFileAtomically(dir / "a_folder.csv", [](std::ostream& o) { o << 1; }),
               InputError);
  for (const fs::directory_entry& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
    EXPECT_EQ(e.path().filename().string().find(".ampc-probe"), std::string::npos);
  }
}

TEST(RobustnessTest, TheCommandAnswersAnOutputFolderAsOutWithOneLine) {
  const fs::path dir = fs::path(::testing::TempDir()) / "ampc_robust_cli";
  fs::remove_all(dir);
  fs::create_directories(dir / "r.json");
  std::string out;
  EXPECT_EQ(RunAmpcExe("qp-bench --quiet --suite " AMPC_DATA_DIR
                       "/maros_meszaros --problems HS21 --out " +
                           (dir / "r.json").string(),
                       &out),
            2)
      << out;
  EXPECT_EQ(out, "ampc: " + (dir / "r.json").string() + ": is a folder\n");
  EXPECT_EQ(RunAmpcExe("simulate --plant rigid --controller none --duration 0.1 --out " +
                           (dir / "no" / "s.csv").string(),
                       &out),
            2);
  EXPECT_NE(out.find("parent folder does not exist"), std::string::npos) << out;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

// Starts `ampc ARGS` with standard error to `err`; returns its pid.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& err) {
  std::vector<std::string> all = {AMPC_EXE};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  if (posix_spawn(&pid, AMPC_EXE, &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

int WaitExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -100 - WTERMSIG(status);
}

using ampc::testing::ReadText;

// Entries of `dir` whose names hold `part` (staging folders, temporary files).
int CountNamed(const fs::path& dir, const std::string& part) {
  int n = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().filename().string().find(part) != std::string::npos) ++n;
  }
  return n;
}

TEST(RobustnessTest, AnInterruptedStudyLeavesThePreviousOutputInPlace) {
  const fs::path root = fs::path(::testing::TempDir()) / "ampc_robust_sigint";
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path study = root / "study";
  std::string out;
  const fs::path config = root / "short.yaml";
  std::ofstream(config) << "scenario: {duration: 10}\n";
  ASSERT_EQ(
      RunAmpcExe("study paper --no-figures --quiet --controllers pid_pid --config " +
                     config.string() + " --out " + study.string(),
                 &out),
      0)
      << out;
  // A complete previous study; the next run is long (the paper's 200 s, three
  // controllers) and stopped a second and a half in.
  const std::string metrics = ReadText(study / "metrics.json");
  const std::string report = ReadText(study / "report.md");
  ASSERT_FALSE(metrics.empty());
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path err = root / "stderr.txt";
    const pid_t pid = Spawn({"study", "paper", "--no-figures", "--quiet", "--controllers",
                             "lqg_lqg,fbl_lqg,ampc_lqg", "--out", study.string()},
                            err);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    ::kill(pid, sig);
    EXPECT_EQ(WaitExit(pid), 128 + sig) << ReadText(err);
    const std::string message = ReadText(err);
    EXPECT_NE(
        message.find(sig == SIGINT ? "interrupted by SIGINT" : "interrupted by SIGTERM"),
        std::string::npos)
        << message;
    EXPECT_NE(message.find("rerun"), std::string::npos) << message;
    EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
    EXPECT_EQ(ReadText(study / "metrics.json"), metrics);
    EXPECT_EQ(ReadText(study / "report.md"), report);
    EXPECT_EQ(CountNamed(root, ".partial."), 0);
    EXPECT_EQ(CountNamed(root, ".tmp."), 0);
  }
}

TEST(RobustnessTest, AnInterruptedTuningKeepsItsLogAndSaysHowToResume) {
  const fs::path root = fs::path(::testing::TempDir()) / "ampc_robust_tune";
  fs::remove_all(root);
  fs::create_directories(root);
  const fs::path tuned = root / "tuned.yaml";
  const fs::path err = root / "stderr.txt";
  const pid_t pid = Spawn({"autotune", "--controller", "lqg_lqg", "--budget", "400",
                           "--quiet", "--out", tuned.string()},
                          err);
  ASSERT_GT(pid, 0);
  // Until the log holds a few evaluations (the hand-tuned point first).
  const fs::path log = root / "tuned.yaml.evaluations.csv";
  for (int i = 0; i < 600; ++i) {
    const std::string text = ReadText(log);
    if (std::count(text.begin(), text.end(), '\n') >= 6) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ::kill(pid, SIGTERM);
  EXPECT_EQ(WaitExit(pid), 143) << ReadText(err);
  const std::string message = ReadText(err);
  EXPECT_NE(message.find("--resume"), std::string::npos) << message;
  EXPECT_NE(message.find(log.string()), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(tuned));  // nothing half-done in place of the result
  const std::string text = ReadText(log);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n');  // whole evaluations only
  EXPECT_GE(std::count(text.begin(), text.end(), '\n'), 5);
  EXPECT_EQ(CountNamed(root, ".tmp."), 0);
}

// Every input that once crashed a fuzz target (fuzz/regressions/TARGET/) is answered
// now as the command answers bad input: a result or an InputError, nothing else.
TEST(RobustnessTest, InputsTheFuzzersFoundAreAnsweredAsBadInput) {
  const fs::path root = fs::path(AMPC_SOURCE_DIR_FOR_TESTS) / "fuzz" / "regressions";
  int inputs = 0;
  for (const fs::directory_entry& target : fs::directory_iterator(root)) {
    const std::string name = target.path().filename().string();
    for (const fs::directory_entry& input : fs::directory_iterator(target.path())) {
      SCOPED_TRACE(input.path().string());
      ++inputs;
      const std::string text = ReadText(input.path());
      try {
        if (name == "study_config") {
          ParseStudyConfig(text, input.path().string());
        } else if (name == "plant_parameters") {
          ParsePlantParameters(text, input.path().string());
        } else if (name == "lpv_file") {
          ParseLpvFile(text, input.path().string());
        } else if (name == "log_csv") {
          std::istringstream in(text);
          ParseLogCsv(in, input.path().string());
        } else if (name == "qp_mat") {
          ReadQpMatFile(input.path());
        } else {
          ADD_FAILURE() << "no reader for fuzz/regressions/" << name;
        }
      } catch (const InputError&) {
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
      }
    }
  }
  EXPECT_GE(inputs, 1);
}

}  // namespace
}  // namespace ampc
