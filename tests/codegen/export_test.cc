// The C export end to end: `ampc export` writes C99 that compiles strictly and calls
// nothing but libm, and the `exported` controller runs it in the toolkit's closed loop
// with the torques of the toolkit's own controller (double) or the same metrics within
// 1 % (float). In one program (the export spans codegen/ and studies/).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/controllers/exported_cascade.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/export/export_controller.h"
#include "ampc/studies/tuning/autotune.h"
#include "support/read_text.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

// A fresh folder under the temporary directory, removed at the end of the test.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& name)
      : path_(fs::temp_directory_path() /
              ("ampc_export_test_" + name + "_" + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchFolder() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// The paper scenario on the rigid plant (the controllers' figures of merit alike; the
// full plant only slower).
StudyConfig PaperOnRigid() {
  StudyConfig config;
  config.scenario.plant = "rigid";
  return config;
}

// `config` with the controller `exported` reading `dir` (exported from `name`).
StudyConfig WithExported(StudyConfig config, const std::string& name,
                         const fs::path& dir) {
  ControllerSettings s = DefaultSettings("exported");
  s.SetText("controller", name);
  s.SetText("source", dir.string());
  config.sections.insert_or_assign("exported", s);
  return config;
}

ClosedLoopResult RunNamed(const StudyConfig& config, const std::string& name) {
  return RunController(config.Settings(name), config.scenario, config.plant,
                       config.integration);
}

struct Comparison {
  double max_torque_difference = 0.0;  // N·m, over the samples
  std::size_t samples = 0;
};

Comparison CompareTorques(const ClosedLoopResult& a, const ClosedLoopResult& b) {
  Comparison c;
  c.samples = std::min(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < c.samples; ++k) {
    c.max_torque_difference =
        std::max(c.max_torque_difference, std::abs(a.rows[k].u - b.rows[k].u));
  }
  return c;
}

// The scalar metrics a study reports, by name.
std::vector<std::pair<std::string, double>> Metrics(const RunMetrics& m) {
  return {{"iae_x", m.iae_x},
          {"ise_x", m.ise_x},
          {"mae_x", m.mae_x},
          {"iae_theta", m.iae_theta},
          {"ise_theta", m.ise_theta},
          {"mae_theta", m.mae_theta},
          {"isci", m.isci},
          {"peak_u", m.peak_u},
          {"peak_theta", m.peak_theta},
          {"payload_iae_x", m.payload_iae_x},
          {"payload_peak_x", m.payload_peak_x}};
}

void ExpectExportMatches(const StudyConfig& config, const std::string& name,
                         const std::string& tag) {
  ScratchFolder dir(tag);
  const fs::path out = dir.path() / "c";
  ExportController(config, name, CPrecision::kDouble, out);
  const StudyConfig with = WithExported(config, name, out);
  const ClosedLoopResult toolkit = RunNamed(with, name);
  const ClosedLoopResult exported = RunNamed(with, "exported");
  ASSERT_FALSE(toolkit.metrics.fell);
  ASSERT_EQ(toolkit.rows.size(), exported.rows.size());
  const Comparison c = CompareTorques(toolkit, exported);
  std::printf("[ figures ] %s double: %zu samples, max |Δτ| = %.3g N·m\n", tag.c_str(),
              c.samples, c.max_torque_difference);
  EXPECT_LE(c.max_torque_difference, 1e-9);
  for (std::size_t k = 0; k < toolkit.rows.size(); ++k) {
    ASSERT_NEAR(toolkit.rows[k].theta_ref, exported.rows[k].theta_ref, 1e-9) << k;
  }
  for (const auto& [metric, value] : Metrics(toolkit.metrics)) {
    double other = 0.0;
    for (const auto& [m2, v2] : Metrics(exported.metrics))
      if (m2 == metric) other = v2;
    EXPECT_NEAR(value, other, 1e-9 * std::max(1.0, std::abs(value))) << metric;
  }
  EXPECT_EQ(exported.metrics.fell, toolkit.metrics.fell);
  // The MPC's report: the same fallbacks and clamped samples.
  EXPECT_EQ(exported.metrics.fallbacks, toolkit.metrics.fallbacks);
  EXPECT_EQ(exported.metrics.rho_clamped_samples, toolkit.metrics.rho_clamped_samples);
}

void ExpectFloatWithinOnePercent(const StudyConfig& config, const std::string& name,
                                 const std::string& tag) {
  ScratchFolder dir(tag);
  const fs::path out = dir.path() / "c";
  ExportController(config, name, CPrecision::kFloat, out);
  EXPECT_NE(testing::ReadText(out / "ampc_config.h").find("#define AMPC_REAL float"),
            std::string::npos);
  const StudyConfig with = WithExported(config, name, out);
  const ClosedLoopResult toolkit = RunNamed(with, name);
  const ClosedLoopResult exported = RunNamed(with, "exported");
  ASSERT_FALSE(exported.metrics.fell) << "the float export lets the robot fall";
  ASSERT_EQ(exported.rows.size(), toolkit.rows.size());
  const Comparison c = CompareTorques(toolkit, exported);
  std::printf("[ figures ] %s float: max |Δτ| = %.3g N·m\n", tag.c_str(),
              c.max_torque_difference);
  const auto other = Metrics(exported.metrics);
  const auto mine = Metrics(toolkit.metrics);
  for (std::size_t i = 0; i < mine.size(); ++i) {
    const double rel = std::abs(other[i].second - mine[i].second) /
                       std::max(std::abs(mine[i].second), 1e-12);
    std::printf("[ figures ] %s float: %s %.6g vs %.6g (%.3g %%)\n", tag.c_str(),
                mine[i].first.c_str(), other[i].second, mine[i].second, 100 * rel);
    EXPECT_LE(rel, 0.01) << mine[i].first;
  }
}

TEST(ExportTest, LqgLqgInDoubleGivesTheToolkitsTorques) {
  ExpectExportMatches(PaperOnRigid(), "lqg_lqg", "lqg_double");
}

TEST(ExportTest, PidPidInDoubleGivesTheToolkitsTorques) {
  ExpectExportMatches(PaperOnRigid(), "pid_pid", "pid_double");
}

TEST(ExportTest, LqgLqgOnTheFullPlantGivesTheToolkitsTorques) {
  ExpectExportMatches(StudyConfig{}, "lqg_lqg", "lqg_full");
}

// The adaptive MPC cascade over the paper scenario on the study's (full) plant: the
// exported C (condensed QP, dense active-set solver, time-varying Kalman filter) gives
// the toolkit's torques to 1e-9 N·m at every sample.
TEST(ExportTest, AmpcLqgOnThePaperScenarioGivesTheToolkitsTorques) {
  ExpectExportMatches(StudyConfig{}, "ampc_lqg", "ampc_full");
}

TEST(ExportTest, MpcLqgOnThePaperScenarioGivesTheToolkitsTorques) {
  ExpectExportMatches(StudyConfig{}, "mpc_lqg", "mpc_full");
}

// float (QP tolerance kFloatQpEpsAbs = 1e-4): balances, metrics within 1 %.
TEST(ExportTest, AmpcLqgInFloatBalancesWithinOnePercent) {
  ExpectFloatWithinOnePercent(StudyConfig{}, "ampc_lqg", "ampc_float");
}

TEST(ExportTest, MpcLqgInFloatBalancesWithinOnePercent) {
  ExpectFloatWithinOnePercent(StudyConfig{}, "mpc_lqg", "mpc_float");
}

int Shell(const std::string& command, std::string* out);

// The export's memory estimate (the budget's) against the C compiler's sizeof.
TEST(ExportTest, TheMemoryEstimateOfTheAmpcMatchesTheCompiler) {
  ScratchFolder dir("memory");
  const fs::path out = dir.path() / "c";
  ExportController(StudyConfig{}, "ampc_lqg", CPrecision::kDouble, out);
  const ExportedMemory m = ExportMemoryOf(
      DescribeCascadeForExport(StudyConfig{}, "ampc_lqg"), CPrecision::kDouble);
  {
    std::ofstream(out / "size.c")
        << "#include <stdio.h>\n#include \"ampc_cascade_data.h\"\n"
           "int main(void) { printf(\"%zu %zu\", sizeof(ampc_inner_data) + "
           "sizeof(ampc_outer_data), sizeof(ampc_controller)); return 0; }\n";
  }
  std::string log;
  ASSERT_EQ(
      Shell("cc -std=c99 -O2 -o " + (dir.path() / "size").string() + " " +
                (out / "size.c").string() + " " + (out / "ampc_data.c").string() + " -lm",
            &log),
      0)
      << log;
  ASSERT_EQ(Shell((dir.path() / "size").string(), &log), 0) << log;
  std::size_t data = 0, state = 0;
  std::istringstream(log) >> data >> state;
  std::printf(
      "[ figures ] ampc_lqg double: data %zu B (estimate %zu), state %zu B "
      "(estimate %zu)\n",
      data, m.data, state, m.state);
  EXPECT_NEAR(static_cast<double>(m.data), static_cast<double>(data), 0.05 * data);
  EXPECT_NEAR(static_cast<double>(m.state), static_cast<double>(state), 0.05 * state);
  EXPECT_LE(m.data + m.state, kExportRamBudgetBytes);
}

TEST(ExportTest, LqgLqgInFloatBalancesWithinOnePercent) {
  ExpectFloatWithinOnePercent(PaperOnRigid(), "lqg_lqg", "lqg_float");
}

TEST(ExportTest, PidPidInFloatBalancesWithinOnePercent) {
  ExpectFloatWithinOnePercent(PaperOnRigid(), "pid_pid", "pid_float");
}

// A file `ampc autotune` wrote (a short budget) exports the tuned section: the tuned
// numbers are in the data and the closed loops agree.
void ExpectTunedExportMatches(const std::string& name, const std::string& key,
                              int budget) {
  ScratchFolder dir("tuned_" + name);
  StudyConfig config = ParseStudyConfig(
      "scenario: {plant: rigid, duration: 20, reference: [[0, 0], [2, 0.5]],\n"
      "           payload: [[0, 0]]}\n"
      "tuning: {plant: rigid, budget: " +
          std::to_string(budget) + ", restarts: 1, global: none}\n",
      "tuning.yaml");
  AutotuneOptions o;
  o.controller = name;
  o.log = dir.path() / "tuned.yaml.evaluations.csv";
  const AutotuneResult r = Autotune(config, o);
  ASSERT_FALSE(r.tuned == r.hand) << "the search moved nothing";
  { std::ofstream(dir.path() / "tuned.yaml") << TunedConfigYaml(config, r); }
  const StudyConfig tuned = LoadStudyConfig(dir.path() / "tuned.yaml");
  ASSERT_TRUE(tuned.Settings(name) == r.tuned);
  const fs::path out = dir.path() / "c";
  ExportController(tuned, name, CPrecision::kDouble, out);
  if (!key.empty()) {
    const std::string data = testing::ReadText(out / "ampc_data.c");
    EXPECT_NE(data.find(NumberText(r.tuned.Number(key))), std::string::npos) << key;
  }
  const StudyConfig with = WithExported(tuned, name, out);
  const Comparison c = CompareTorques(RunNamed(with, name), RunNamed(with, "exported"));
  std::printf("[ figures ] tuned %s double: max |Δτ| = %.3g N·m\n", name.c_str(),
              c.max_torque_difference);
  EXPECT_LE(c.max_torque_difference, 1e-9);
}

TEST(ExportTest, ATunedFileExportsTheTunedController) {
  ExpectTunedExportMatches("pid_pid", "inner.kp", 30);
}

TEST(ExportTest, ATunedAmpcLqgFileExportsTheTunedController) {
  ExpectTunedExportMatches("ampc_lqg", "", 36);
}

// Runs `command`; its exit status, its output in *out.
int Shell(const std::string& command, std::string* out) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[4096];
  out->clear();
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out->append(buf, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Strict C99 and no call but libm's: every object's undefined symbols (nm -u).
TEST(ExportTest, SourcesAreStrictC99AndCallOnlyLibm) {
  const std::set<std::string> libm = {"sqrt", "sqrtf", "fabs",  "fabsf",
                                      "exp",  "expf",  "floor", "floorf",
                                      "ceil", "ceilf", "hypot", "hypotf"};
  for (const char* name : {"pid_pid", "lqg_lqg", "ampc_lqg", "mpc_lqg"}) {
    for (CPrecision p : {CPrecision::kDouble, CPrecision::kFloat}) {
      SCOPED_TRACE(std::string(name) + " " + std::string(to_string(p)));
      ScratchFolder dir(std::string("strict_") + name);
      const fs::path out = dir.path() / "c";
      ExportController(StudyConfig{}, name, p, out);
      std::string log, objects;
      for (const auto& entry : fs::directory_iterator(out)) {
        if (entry.path().extension() != ".c") continue;
        const fs::path object = dir.path() / (entry.path().stem().string() + ".o");
        // -fno-tree-loop-distribute-patterns: GCC would otherwise turn the MPC's plain
        // loops into memset/memcpy calls (ampc_mpc.h, docs/export.md).
        ASSERT_EQ(Shell("cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 "
                        "-fno-tree-loop-distribute-patterns -c " +
                            entry.path().string() + " -o " + object.string(),
                        &log),
                  0)
            << log;
        objects += " " + object.string();
      }
      // Linked into one relocatable object: what is left undefined comes from outside.
      const fs::path all = dir.path() / "all.o";
      ASSERT_EQ(Shell("ld -r -o " + all.string() + objects, &log), 0) << log;
      ASSERT_EQ(Shell("nm -u " + all.string(), &log), 0) << log;
      std::istringstream lines(log);
      for (std::string line; std::getline(lines, line);) {
        const std::string symbol = line.substr(line.find_last_of(' ') + 1);
        EXPECT_TRUE(libm.count(symbol) != 0 || symbol.empty()) << "calls " << symbol;
      }
    }
  }
}

// The cascade's MPC lean-loop branch compiles strictly against the MPC runtime with the
// paper's AMPC/LQG sizes given by hand, in double and float.
TEST(ExportTest, TheMpcLeanLoopBranchCompilesAgainstTheMpcRuntime) {
  ScratchFolder dir("mpc_branch");
  const fs::path runtime = fs::path(AMPC_TEST_DATA_DIR) / ".." / "codegen" / "runtime";
  {
    std::ofstream(dir.path() / "ampc_config.h")
        << "#ifndef AMPC_CONFIG_H\n#define AMPC_CONFIG_H\n"
           "#define AMPC_CONTROLLER_NAME \"ampc_lqg\"\n"
           "#define AMPC_CONTROLLER_KIND AMPC_KIND_AMPC_LQG\n"
           "#define AMPC_OUTER_LOOP AMPC_LOOP_LQG\n#define AMPC_INNER_LOOP "
           "AMPC_LOOP_MPC\n"
           "#define AMPC_TS 0.01\n#define AMPC_TORQUE_LIMIT 15\n"
           "#define AMPC_OUTER_OUTPUT_SCALE 1\n#define AMPC_LQG_MAX_NX 2\n"
           "#define AMPC_MPC_NX 5\n#define AMPC_MPC_NU 1\n#define AMPC_MPC_NY 1\n"
           "#define AMPC_MPC_P 10\n#define AMPC_MPC_NB 2\n#define AMPC_MPC_NGRID 3\n"
           "#define AMPC_MPC_NS 10\n#define AMPC_MPC_NC 32\n#endif\n";
  }
  std::string log;
  for (const char* real : {"double", "float"}) {
    for (const char* unit : {"ampc_cascade.c", "ampc_mpc.c", "ampc_qp_dense.c"}) {
      EXPECT_EQ(Shell("cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -DAMPC_REAL=" +
                          std::string(real) + " -I " + dir.path().string() + " -I " +
                          runtime.string() + " -c " + (runtime / unit).string() + " -o " +
                          (dir.path() / "unit.o").string(),
                      &log),
                0)
          << real << " " << unit << ": " << log;
    }
  }
}

TEST(ExportTest, RefusesWhatItCannotExportAndWritesNothing) {
  ScratchFolder dir("refuse");
  const fs::path out = dir.path() / "c";
  for (const char* name : {"nmpc_lqg", "fbl_lqg", "ampc_est_lqg", "exported", "lqg"}) {
    SCOPED_TRACE(name);
    try {
      ExportController(StudyConfig{}, name, CPrecision::kDouble, out);
      ADD_FAILURE() << "exported";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "--controller");
      EXPECT_NE(e.problem().find(name), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(out));
  }
  // A grid too large for the memory budget (kExportRamBudgetBytes): refused, naming it.
  StudyConfig big;
  ControllerSettings s = big.Settings("ampc_lqg");
  std::vector<double> grid;
  for (int i = 0; i < 60; ++i) grid.push_back(0.2 + 0.005 * i);
  s.SetNumbers("rho_grid", grid);
  big.sections.insert_or_assign("ampc_lqg", s);
  try {
    ExportController(big, "ampc_lqg", CPrecision::kDouble, out);
    ADD_FAILURE() << "exported a 60-point grid";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--controller");
    EXPECT_NE(e.problem().find("memory budget"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::directory_iterator(dir.path()), fs::directory_iterator());
}

TEST(ExportTest, TheCommandWritesTheFolderAndRefusesBadInput) {
  ScratchFolder dir("cli");
  const fs::path out = dir.path() / "c";
  std::string text;
  ASSERT_EQ(
      testing::RunAmpcExe(
          "export --controller lqg_lqg --precision float --out " + out.string(), &text),
      0)
      << text;
  EXPECT_TRUE(fs::exists(out / "ampc_controller.h"));
  EXPECT_TRUE(fs::exists(out / "ampc_lqg_loop.c"));
  EXPECT_FALSE(fs::exists(out / "ampc_pid.c"));
  // Again over its own output: replaced.
  EXPECT_EQ(testing::RunAmpcExe(
                "export --controller pid_pid --quiet --out " + out.string(), &text),
            0)
      << text;
  EXPECT_TRUE(fs::exists(out / "ampc_pid.c"));
  EXPECT_FALSE(fs::exists(out / "ampc_lqg_loop.c"));

  const fs::path other = dir.path() / "other";
  EXPECT_EQ(
      testing::RunAmpcExe("export --controller nmpc_lqg --out " + other.string(), &text),
      2);
  EXPECT_EQ(text.rfind("ampc: ", 0), 0u) << text;
  EXPECT_NE(text.find("nmpc_lqg"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  { std::ofstream(dir.path() / "not_a_study.yaml") << "columns: [a, b]\nrows: 3\n"; }
  EXPECT_EQ(testing::RunAmpcExe("export --controller lqg_lqg --config " +
                                    (dir.path() / "not_a_study.yaml").string() +
                                    " --out " + other.string(),
                                &text),
            2)
      << text;
  EXPECT_EQ(text.rfind("ampc: ", 0), 0u) << text;
  EXPECT_EQ(
      testing::RunAmpcExe(
          "export --controller lqg_lqg --precision half --out " + other.string(), &text),
      2)
      << text;
  // A grid too large for the memory budget: exit 2, one line naming it.
  {
    std::ofstream big(dir.path() / "big.yaml");
    big << "ampc_lqg: {rho_grid: [";
    for (int i = 0; i < 60; ++i) big << (i ? ", " : "") << NumberText(0.2 + 0.005 * i);
    big << "]}\n";
  }
  EXPECT_EQ(testing::RunAmpcExe("export --controller ampc_lqg --config " +
                                    (dir.path() / "big.yaml").string() + " --out " +
                                    other.string(),
                                &text),
            2)
      << text;
  EXPECT_NE(text.find("memory budget"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  EXPECT_FALSE(fs::exists(other));
}

// The exported controller in a study file, beside the toolkit's, and its refusals.
TEST(ExportTest, AStudyFileRunsTheExportBesideTheToolkitsController) {
  ScratchFolder dir("study");
  ExportController(PaperOnRigid(), "lqg_lqg", CPrecision::kDouble, dir.path() / "c");
  {
    std::ofstream(dir.path() / "study.yaml")
        << "scenario: {plant: rigid, duration: 30}\n"
           "controllers: [lqg_lqg, exported]\n"
           "exported: {controller: lqg_lqg, source: c}\n";
  }
  const StudyConfig config = LoadStudyConfig(dir.path() / "study.yaml");
  const std::vector<StudyRun> runs = RunStudy(config);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_LE(CompareTorques(runs[0].result, runs[1].result).max_torque_difference, 1e-9);

  // The wrong name, another sample time, sources that do not compile: InputError
  // naming the folder.
  ControllerContext context;
  ControllerSettings s = DefaultSettings("exported");
  s.SetText("source", (dir.path() / "c").string());
  s.SetText("controller", "pid_pid");
  EXPECT_THROW(s.Build(context), InputError);
  s.SetText("controller", "lqg_lqg");
  context.ts = 0.02;
  EXPECT_THROW(s.Build(context), InputError);
  context.ts = 0.01;
  EXPECT_NE(s.Build(context), nullptr);
  { std::ofstream(dir.path() / "c" / "ampc_data.c", std::ios::app) << "int oops = ;\n"; }
  try {
    (void)s.Build(context);
    ADD_FAILURE() << "built";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir.path() / "c").string());
    EXPECT_NE(e.problem().find("do not compile"), std::string::npos) << e.what();
  }
  s.SetText("source", dir.path().string());
  EXPECT_THROW(s.Build(context), InputError);  // no export in it
}

}  // namespace
}  // namespace ampc
