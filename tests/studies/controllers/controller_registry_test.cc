#include "ampc/studies/controllers/registry.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/cli/cli.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"

namespace ampc {
namespace {

// --- A controller that exists only in this test --------------------------------------

// Lean PD inside a position PD, no estimator: enough to balance the robot for a while.
class TestPdCascade final : public CascadeController {
 public:
  TestPdCascade(double lean_kp, double lean_kd, double pos_kp, double limit, double ts)
      : lean_kp_(lean_kp), lean_kd_(lean_kd), pos_kp_(pos_kp), limit_(limit), ts_(ts) {}
  std::string_view name() const override { return "test_pd"; }
  CascadeOutput Step(const CascadeMeasurement& m) override {
    CascadeOutput out;
    out.theta_ref = std::clamp(pos_kp_ * (m.x_ref - m.x), -0.1, 0.1);
    const double e = out.theta_ref - m.theta;
    const double de = first_ ? 0.0 : (e - last_e_) / ts_;
    first_ = false;
    last_e_ = e;
    out.torque = std::clamp(lean_kp_ * e + lean_kd_ * de, -limit_, limit_);
    return out;
  }
  void Reset() override {
    first_ = true;
    last_e_ = 0.0;
  }

 private:
  double lean_kp_, lean_kd_, pos_kp_, limit_, ts_;
  bool first_ = true;
  double last_e_ = 0.0;
};

ControllerDefinition TestPdController() {
  ControllerDefinition d;
  d.name = "test_pd";
  d.label = "Test PD";
  d.settings.push_back(
      NumberSetting("lean.kp", -200.0, "lean gain, N·m/rad").Search(-2000, -20, true));
  d.settings.push_back(
      NumberSetting("lean.kd", -20.0, "lean rate gain").Search(-200, -2, true));
  d.settings.push_back(NumberSetting("position_kp", 0.0, "rad/m").Search(0.0, 1.0));
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    return std::unique_ptr<CascadeController>(
        std::make_unique<TestPdCascade>(s.Number("lean.kp"), s.Number("lean.kd"),
                                        s.Number("position_kp"), c.torque_limit, c.ts));
  };
  return d;
}

// Registered once for the whole test program (the table is process-wide).
void EnsureTestController() {
  static const bool done = [] {
    RegisterController(TestPdController());
    return true;
  }();
  (void)done;
}

Scenario ShortScenario(double duration) {
  Scenario s = PaperScenario();
  s.duration = duration;
  s.reference.points = {{0, 0}};
  s.payload.points = {{0, 0}};
  return s;
}

std::string ReadWholeFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int RunAmpcInProcess(std::vector<std::string> args) {
  args.insert(args.begin(), "ampc");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return RunAmpc(static_cast<int>(argv.size()), argv.data());
}

TEST(ControllerRegistryTest, ListsTheBuiltInControllersFirst) {
  const std::vector<std::string> names = RegisteredControllers();
  ASSERT_GE(names.size(), 5u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 5),
            PaperControllers());
  EXPECT_EQ(ControllerLabel("ampc_lqg"), "AMPC/LQG");
  EXPECT_EQ(ControllerLabel("mpc_lqg"), "MPC/LQG (fixed model)");
  EXPECT_EQ(ControllerLabel("unregistered"), "unregistered");
  EXPECT_EQ(FindController("nope"), nullptr);
  EXPECT_THROW(GetController("nope", "--controller"), InputError);
}

TEST(ControllerRegistryTest, ANewControllerNeedsNoStudySourceChange) {
  EnsureTestController();
  EXPECT_EQ(ControllerLabel("test_pd"), "Test PD");
  EXPECT_THROW(RegisterController(TestPdController()), std::invalid_argument);

  // The engine runs it.
  const ClosedLoopResult direct =
      RunController(DefaultSettings("test_pd"), ShortScenario(5.0), PlantParameters{});
  EXPECT_FALSE(direct.metrics.fell);
  EXPECT_EQ(direct.rows.size(), 500u);

  // The study configuration knows its section, the study runs it.
  const StudyConfig config = ParseStudyConfig(
      "scenario: {duration: 5, reference: [[0, 0]], payload: [[0, 0]]}\n"
      "controllers: [test_pd, pid_pid]\n"
      "test_pd: {lean: {kd: -25}, position_kp: 0.05}\n",
      "test.yaml");
  EXPECT_DOUBLE_EQ(config.Settings("test_pd").Number("lean.kd"), -25.0);
  const std::vector<StudyRun> runs = RunStudy(config);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_EQ(runs[0].name, "test_pd");
  EXPECT_FALSE(runs[0].result.metrics.fell);

  // `ampc simulate --controller test_pd` runs it, by the same engine.
  const auto dir = std::filesystem::temp_directory_path() / "ampc_registry_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "c.yaml") << "test_pd: {lean: {kd: -25}, position_kp: 0.05}\n"; }
  const std::filesystem::path csv = dir / "t.csv";
  ASSERT_EQ(RunAmpcInProcess({"simulate", "--plant", "full", "--controller", "test_pd",
                              "--config", (dir / "c.yaml").string(), "--duration", "5",
                              "--quiet", "--out", csv.string()}),
            0);
  std::istringstream lines(ReadWholeFile(csv));
  std::size_t n = 0;
  for (std::string line; std::getline(lines, line);) ++n;
  EXPECT_EQ(n, 1u + 500u);

  // The study's outputs name it by its label.
  StudyOutputOptions out;
  out.out_dir = dir / "study";
  out.figures = false;
  WriteStudyOutputs(config, runs, out);
  EXPECT_NE(ReadWholeFile(dir / "study" / "report.md").find("Test PD"),
            std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "study" / "traces" / "test_pd.csv"));
  std::filesystem::remove_all(dir);
}

// For every registered controller: defaults → vector → controller → YAML → the same
// numbers.
TEST(ControllerRegistryTest, EveryParameterSpaceRoundTrips) {
  EnsureTestController();
  for (const std::string& name : RegisteredControllers()) {
    // Rows other tests of this program register for their own ends (one whose design
    // fails on purpose) are theirs to check; the built-in rows and this test's are ours.
    if (name != "test_pd" && name.rfind("test_", 0) == 0) continue;
    // `exported` runs an export folder: no tunable numbers, and no build without one
    // (tests/codegen/exported_controller_test.cc builds it).
    if (name == "exported") continue;
    SCOPED_TRACE(name);
    const ControllerSettings defaults = DefaultSettings(name);
    const ParameterSpace space = defaults.definition().parameter_space();
    ASSERT_GT(space.size(), 0u);
    const Eigen::VectorXd v = defaults.Parameters();
    EXPECT_EQ(v, space.Defaults());
    for (std::size_t i = 0; i < space.size(); ++i) {
      const Parameter& p = space.parameters()[i];
      EXPECT_LE(p.lower, v(static_cast<Eigen::Index>(i))) << p.name;
      EXPECT_GE(p.upper, v(static_cast<Eigen::Index>(i))) << p.name;
    }

    // A controller built from the vector of its defaults.
    ControllerSettings s = DefaultSettings(name);
    s.SetParameters({}, v);
    EXPECT_TRUE(s == defaults);
    ControllerContext context;
    if (s.definition().build) {
      EXPECT_NE(s.Build(context), nullptr);
    } else {  // a generic row (generic_*_test.cc build them on test plants)
      EXPECT_THROW(s.Build(context), InputError);
    }

    // A point elsewhere in the space goes through the YAML of a study configuration and
    // comes back the same.
    Eigen::VectorXd unit(v.size());
    for (Eigen::Index i = 0; i < unit.size(); ++i) unit(i) = 0.1 + 0.8 * (i % 7) / 7.0;
    Eigen::VectorXd w = space.FromUnit(unit);
    ControllerSettings moved = DefaultSettings(name);
    try {
      moved.SetParameters({}, w);
      moved.Validate();
    } catch (const InputError&) {
      // Fields that constrain each other (control_horizon ≤ prediction_horizon):
      // keep the defaults of the pair, the rest moved.
      for (const char* key : {"control_horizon", "prediction_horizon"}) {
        if (auto i = space.IndexOf(key)) {
          w(static_cast<Eigen::Index>(*i)) = v(static_cast<Eigen::Index>(*i));
        }
      }
      moved = DefaultSettings(name);
      moved.SetParameters({}, w);
    }
    StudyConfig config;
    // A robot study lists cascades only; a generic row's section is read all the same.
    if (s.definition().build) config.controllers = {name};
    config.sections.insert_or_assign(name, moved);
    const StudyConfig back = ParseStudyConfig(StudyConfigYaml(config), "round_trip.yaml");
    EXPECT_EQ(back.Settings(name).Parameters(), w);
    EXPECT_TRUE(back.Settings(name) == moved);
    EXPECT_EQ(space.FromUnit(space.ToUnit(w)), w);
  }
}

TEST(ControllerRegistryTest, ASubsetOfParametersIsReplacedByName) {
  ControllerSettings s = DefaultSettings("ampc_lqg");
  s.SetParameters({"prediction_horizon", "outer.q.1"}, Eigen::Vector2d(14.6, 3.5));
  EXPECT_EQ(s.Integer("prediction_horizon"), 15);  // integers are rounded
  EXPECT_EQ(s.Numbers("outer.q"), (std::vector<double>{0.1, 3.5}));
  EXPECT_EQ(s.Parameters({"outer.q.1", "prediction_horizon"}), Eigen::Vector2d(3.5, 15));
  EXPECT_DOUBLE_EQ(s.Number("output_weight"), 100.0);  // the rest stays
  EXPECT_THROW(s.SetParameters({"theta_bound"}, Eigen::VectorXd::Ones(1)), InputError);
  EXPECT_THROW(s.SetParameters({"output_weight"}, Eigen::Vector2d(1, 2)), InputError);
  EXPECT_THROW(s.SetParameters({"output_weight"}, Eigen::VectorXd::Constant(1, -1)),
               InputError);
  EXPECT_THROW(s.SetNumber("formulation", 1.0), InputError);
  EXPECT_THROW(s.SetText("formulation", "dense"), InputError);
}

TEST(ControllerRegistryTest, ParameterSpacesOfTheCascadesCoverBothLoops) {
  const auto names = [](const std::string& controller) {
    std::vector<std::string> n;
    const ParameterSpace space =
        DefaultSettings(controller).definition().parameter_space();
    for (const Parameter& p : space.parameters()) n.push_back(p.name);
    return n;
  };
  const auto has = [](const std::vector<std::string>& v, const char* n) {
    return std::find(v.begin(), v.end(), n) != v.end();
  };
  const auto pid = names("pid_pid");
  EXPECT_TRUE(has(pid, "inner.kp") && has(pid, "outer.kd"));
  const auto lqg = names("lqg_lqg");
  EXPECT_TRUE(has(lqg, "inner.q.0") && has(lqg, "inner.qn.1") && has(lqg, "outer.rn"));
  const auto fbl = names("fbl_lqg");
  EXPECT_TRUE(has(fbl, "k") && has(fbl, "alpha") && has(fbl, "outer.qi"));
  const auto ampc = names("ampc_lqg");
  EXPECT_TRUE(has(ampc, "prediction_horizon") && has(ampc, "slack_weight") &&
              has(ampc, "output_weight") && has(ampc, "outer.r"));
  const ParameterSpace s = DefaultSettings("ampc_lqg").definition().parameter_space();
  const Parameter& p = s.parameters()[*s.IndexOf("prediction_horizon")];
  EXPECT_TRUE(p.integer);
  EXPECT_FALSE(p.log_scale);
  EXPECT_TRUE(s.parameters()[*s.IndexOf("output_weight")].log_scale);
}

TEST(ControllerRegistryTest, TheEngineIsSafeFromSeveralThreads) {
  const Scenario scenario = ShortScenario(3.0);
  const std::vector<std::string> names = {"lqg_lqg", "ampc_lqg"};
  std::vector<ClosedLoopResult> alone;
  for (const std::string& n : names) {
    alone.push_back(RunController(DefaultSettings(n), scenario, PlantParameters{}));
  }
  std::vector<ClosedLoopResult> together(names.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < names.size(); ++i) {
    threads.emplace_back([&, i] {
      together[i] = RunController(DefaultSettings(names[i]), scenario, PlantParameters{});
    });
  }
  for (std::thread& t : threads) t.join();
  for (std::size_t i = 0; i < names.size(); ++i) {
    SCOPED_TRACE(names[i]);
    ASSERT_EQ(alone[i].rows.size(), together[i].rows.size());
    for (std::size_t k = 0; k < alone[i].rows.size(); ++k) {
      ASSERT_EQ(alone[i].rows[k].u, together[i].rows[k].u) << "sample " << k;
    }
    EXPECT_EQ(alone[i].metrics.iae_x, together[i].metrics.iae_x);
  }
}

TEST(ParameterSpaceTest, RejectsBoundsThatDoNotHoldTheDefault) {
  EXPECT_THROW(ParameterSpace({{"a", 5.0, 0.0, 1.0, false, false}}),
               std::invalid_argument);
  EXPECT_THROW(ParameterSpace({{"a", 0.5, -1.0, 1.0, true, false}}),
               std::invalid_argument);
  EXPECT_THROW(ParameterSpace({{"a", 0.5, 0.0, 1.0}, {"a", 0.5, 0.0, 1.0}}),
               std::invalid_argument);
  const ParameterSpace s({{"w", 10.0, 1.0, 100.0, true, false}});
  EXPECT_NEAR(s.ToUnit(Eigen::VectorXd::Constant(1, 10.0))(0), 0.5, 1e-15);
  EXPECT_NEAR(s.FromUnit(Eigen::VectorXd::Constant(1, 1.0))(0), 100.0, 1e-12);
}

}  // namespace
}  // namespace ampc
