// The MPC cascades on an LPV model file (`ampc_lqg: {lpv_file: lpv.yaml}`): the same
// controller as on the analytic model when the file is `ampc linearize`'s, and a
// mismatch between file and controller is an InputError naming the file and the field.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "support/run_ampc.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

std::string Temp(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// `ampc linearize --plant pendulum` over the paper's grid: the analytic design model.
std::string LinearizedPendulumFile() {
  const std::string path = Temp("lpv_pendulum.yaml");
  std::string log;
  EXPECT_EQ(ampc::testing::RunAmpcExe(
                "linearize --plant pendulum --rho 0.2,0.3,0.4 --out " + path, &log),
            0)
      << log;
  return path;
}

// Steps `a` and `b` on one measurement sequence (ρ sweeping the grid) and returns the
// largest torque difference.
double LargestTorqueDifference(CascadeController& a, CascadeController& b) {
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    CascadeMeasurement m;
    m.t = 0.01 * k;
    m.x_ref = k < 100 ? 0.0 : 1.0;
    m.x = 0.002 * k * std::sin(0.05 * k);
    m.theta = 0.05 * std::sin(0.2 * k) + 0.01 * std::cos(0.7 * k);
    m.rho = 0.2 + 0.2 * k / 399.0;
    const double ua = a.Step(m).torque, ub = b.Step(m).torque;
    worst = std::max(worst, std::abs(ua - ub));
  }
  return worst;
}

TEST(LpvFileControllerTest, OnTheLinearizeFileIsTheAnalyticController) {
  const std::string path = LinearizedPendulumFile();
  const ControllerContext context;  // default plant, ts 0.01 s, 15 N·m
  for (const char* name : {"ampc_lqg", "mpc_lqg"}) {
    ControllerSettings analytic = DefaultSettings(name);
    ControllerSettings on_file = analytic;
    on_file.SetText("lpv_file", path);
    const auto a = analytic.Build(context);
    const auto b = on_file.Build(context);
    double scale = 0.0;
    {
      const auto c = analytic.Build(context);
      CascadeMeasurement m;
      m.theta = 0.05;
      m.rho = 0.2;
      scale = std::abs(c->Step(m).torque);
    }
    ASSERT_GT(scale, 0.1) << name;  // the comparison is between non-trivial moves
    EXPECT_LT(LargestTorqueDifference(*a, *b), 1e-6) << name;
  }
}

TEST(LpvFileControllerTest, ConfigurationPathIsTakenFromTheConfigurationsFolder) {
  const fs::path dir = fs::path(Temp("lpv_cfg"));
  fs::create_directories(dir / "models");
  fs::copy_file(LinearizedPendulumFile(), dir / "models" / "lpv.yaml",
                fs::copy_options::overwrite_existing);
  const fs::path cfg = dir / "study.yaml";
  {
    std::ofstream f(cfg);
    f << "scenario: {duration: 3}\ncontrollers: [ampc_lqg]\n"
         "ampc_lqg: {lpv_file: models/lpv.yaml}\n";
  }
  const StudyConfig config = LoadStudyConfig(cfg);
  const std::string resolved = config.Settings("ampc_lqg").Text("lpv_file");
  EXPECT_TRUE(fs::path(resolved).is_absolute()) << resolved;
  EXPECT_TRUE(fs::equivalent(resolved, dir / "models" / "lpv.yaml")) << resolved;
  // It reads back the same from the YAML a tuned configuration is written as.
  const StudyConfig again = ParseStudyConfig(StudyConfigYaml(config), "<tuned>");
  EXPECT_EQ(again.Settings("ampc_lqg").Text("lpv_file"), resolved);
  // And the run on the file is the run on the analytic model.
  const ClosedLoopResult on_file =
      RunController(config.Settings("ampc_lqg"), config.scenario, config.plant);
  const ClosedLoopResult analytic =
      RunController(DefaultSettings("ampc_lqg"), config.scenario, config.plant);
  EXPECT_FALSE(on_file.metrics.fell);
  EXPECT_NEAR(on_file.metrics.iae_x, analytic.metrics.iae_x,
              1e-6 * analytic.metrics.iae_x);
}

// A hand-made file around the pendulum model, changed in one way per case.
LpvFile PendulumFile() { return ReadLpvFile(LinearizedPendulumFile()); }

std::string Write(const LpvFile& f, const std::string& name) {
  const std::string path = Temp(name);
  std::ofstream out(path);
  WriteLpvFile(out, f);
  return path;
}

// The field of the InputError building ampc_lqg on `f` raises (file checked too).
std::string MismatchField(const LpvFile& f, const std::string& name,
                          const char* controller = "ampc_lqg") {
  const std::string path = Write(f, name);
  ControllerSettings s = DefaultSettings(controller);
  s.SetText("lpv_file", path);
  try {
    s.Build(ControllerContext{});
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
    return e.field();
  }
  return "<no error>";
}

TEST(LpvFileControllerTest, MismatchesNameTheFileAndTheField) {
  const LpvFile good = PendulumFile();
  EXPECT_EQ(MismatchField(good, "good.yaml"), "<no error>");

  LpvFile f = good;
  f.parameter = "payload";
  EXPECT_EQ(MismatchField(f, "param.yaml"), "parameter");

  f = good;  // two inputs
  f.inputs = {"tau_w", "tau_1"};
  for (LpvFilePoint& p : f.points) {
    for (auto* m : {&p.continuous, &p.discrete}) {
      Eigen::MatrixXd b(4, 2), d(2, 2);
      b << (*m)->B, (*m)->B;
      d.setZero();
      **m = MakeStateSpace((*m)->A, b, (*m)->C, d, (*m)->ts);
    }
    p.u_op = Eigen::VectorXd::Zero(2);
  }
  EXPECT_EQ(MismatchField(f, "inputs.yaml"), "inputs");

  f = good;
  f.outputs = {"x", "theta0"};
  EXPECT_EQ(MismatchField(f, "outputs.yaml"), "outputs");

  f = good;  // discrete only, at another sample time
  f.ts = 0.02;
  for (LpvFilePoint& p : f.points) {
    p.discrete = DiscretizeZoh(*p.continuous, 0.02);
    p.continuous.reset();
  }
  EXPECT_EQ(MismatchField(f, "ts.yaml"), "ts");
  // With its continuous models the controller discretizes them itself.
  f = good;
  f.ts = 0.02;
  for (LpvFilePoint& p : f.points) p.discrete = DiscretizeZoh(*p.continuous, 0.02);
  EXPECT_EQ(MismatchField(f, "ts_continuous.yaml"), "<no error>");

  f = good;  // the fixed MPC needs the nominal ρ (0.2 kg) inside a grid of several
  f.points.erase(f.points.begin());
  EXPECT_EQ(MismatchField(f, "grid.yaml", "mpc_lqg"), "grid");

  f = good;
  f.points[1].discrete->D(1, 0) = 0.5;
  EXPECT_EQ(MismatchField(f, "feedthrough.yaml"), "points[1].discrete.D");

  ControllerSettings s = DefaultSettings("ampc_lqg");
  s.SetText("lpv_file", Temp("missing.yaml"));
  EXPECT_THROW(s.Build(ControllerContext{}), InputError);
}

// Each point's model is checked for the controller's use: the robot's (unstable, its
// position unseen in theta_cog) is accepted; one the torque cannot stabilize, or whose
// growing mode theta_cog does not show, names the point.
TEST(LpvFileControllerTest, UnstabilizableOrUndetectablePointsAreRefused) {
  const LpvFile good = PendulumFile();
  EXPECT_EQ(MismatchField(good, "robot.yaml"), "<no error>");

  LpvFile f = good;  // the torque reaches nothing at the second point
  for (auto* m : {&f.points[1].continuous, &f.points[1].discrete}) {
    (*m)->B.setZero();
  }
  EXPECT_EQ(MismatchField(f, "unstabilizable.yaml"), "points[1]");

  f = good;  // theta_cog shows nothing at the first point
  for (auto* m : {&f.points[0].continuous, &f.points[0].discrete}) {
    (*m)->C.row(1).setZero();
  }
  EXPECT_EQ(MismatchField(f, "undetectable.yaml"), "points[0]");
}

// A log whose payload never changed gives a one-point model: the AMPC uses it whatever
// ρ (not scheduled, so a ρ off its single point is no error, and not clamped): stepped
// with ρ sweeping far beyond the point, it moves as one told the point's own ρ.
TEST(LpvFileControllerTest, OnePointModelIsUsedWhateverRho) {
  LpvFile f = PendulumFile();
  f.points.resize(1);
  const double point = f.points.front().rho;
  ControllerSettings s = DefaultSettings("ampc_lqg");
  s.SetText("lpv_file", Write(f, "one_point.yaml"));
  const auto at_point = s.Build(ControllerContext{});
  const auto sweeping = s.Build(ControllerContext{});
  double largest = 0.0;
  for (int k = 0; k < 200; ++k) {
    CascadeMeasurement m;
    m.t = 0.01 * k;
    m.x_ref = k < 50 ? 0.0 : 0.5;
    m.theta = 0.05 * std::sin(0.2 * k);
    m.rho = point;
    const CascadeOutput a = at_point->Step(m);
    m.rho = 0.05 + 0.01 * k;  // 0.05 … 2.04 kg, the point 0.2 kg
    CascadeOutput b;
    ASSERT_NO_THROW(b = sweeping->Step(m)) << "step " << k << ", rho " << m.rho;
    EXPECT_FALSE(b.rho_clamped) << "step " << k;
    EXPECT_FALSE(b.fallback) << "step " << k;
    ASSERT_EQ(a.torque, b.torque) << "step " << k << ", rho " << m.rho;
    largest = std::max(largest, std::abs(a.torque));
  }
  EXPECT_GT(largest, 0.1);  // the comparison is between non-trivial moves
}

TEST(LpvFileControllerTest, StudyExitsWithStatusTwoNamingTheFile) {
  LpvFile f = PendulumFile();
  f.parameter = "payload";
  const std::string lpv = Write(f, "study_bad.yaml");
  const std::string cfg = Temp("study_bad_cfg.yaml");
  {
    std::ofstream out(cfg);
    out << "scenario: {duration: 1}\ncontrollers: [ampc_lqg]\nampc_lqg: {lpv_file: "
        << lpv << "}\n";
  }
  std::string log;
  EXPECT_EQ(ampc::testing::RunAmpcExe(
                "study paper --quiet --config " + cfg + " --out " + Temp("study_bad_out"),
                &log),
            2)
      << log;
  EXPECT_NE(log.find(lpv), std::string::npos) << log;
  EXPECT_NE(log.find("parameter"), std::string::npos) << log;
}

// The pendulum file with the grey-box fit figures of the analytic pendulum at each ρ
// (M_t = M_e + m, m l, J = m l²), as `ampc identify --model greybox` writes them.
LpvFile AnalyticGreyBoxFile() {
  LpvFile f = PendulumFile();
  for (LpvFilePoint& p : f.points) {
    PlantParameters plant;
    plant.payload = plant.PayloadFor(p.rho);
    const CartPendulumParameters c = MakeDesignModels(plant).pendulum;
    p.fit["total_mass"] = c.cart_mass + c.mass;
    p.fit["mass_length"] = c.mass * c.length;
    p.fit["inertia"] = c.mass * c.length * c.length;
  }
  return f;
}

// lqg_lqg and fbl_lqg on a grey-box file are designed on its identified pendulum: on the
// analytic pendulum's parameters, the analytic controllers.
TEST(LpvFileControllerTest, LqgAndFblOnAGreyBoxFileAreDesignedOnItsPendulum) {
  const std::string path = Write(AnalyticGreyBoxFile(), "greybox_analytic.yaml");
  const ControllerContext context;
  for (const char* name : {"lqg_lqg", "fbl_lqg"}) {
    ControllerSettings analytic = DefaultSettings(name);
    ControllerSettings on_file = analytic;
    on_file.SetText("lpv_file", path);
    const auto a = analytic.Build(context);
    const auto b = on_file.Build(context);
    EXPECT_LT(LargestTorqueDifference(*a, *b), 1e-9) << name;
  }
  // A different identified pendulum gives a different controller.
  LpvFile heavier = AnalyticGreyBoxFile();
  for (LpvFilePoint& p : heavier.points) p.fit["inertia"] *= 1.3;
  ControllerSettings s = DefaultSettings("lqg_lqg");
  s.SetText("lpv_file", Write(heavier, "greybox_heavier.yaml"));
  const auto a = DefaultSettings("lqg_lqg").Build(context);
  const auto b = s.Build(context);
  EXPECT_GT(LargestTorqueDifference(*a, *b), 1e-3);
  // The pendulum between two identified points is interpolated.
  PlantParameters plant;
  plant.payload = 0.05;  // ρ = 0.25 kg
  const CartPendulumParameters mid = GreyBoxPendulumFromFile(path, plant.rho(), plant);
  const LpvFile g = AnalyticGreyBoxFile();
  EXPECT_NEAR(
      mid.mass * mid.length,
      0.5 * (g.points[0].fit.at("mass_length") + g.points[1].fit.at("mass_length")),
      1e-12);
}

TEST(LpvFileControllerTest, LqgAndFblNeedTheGreyBoxParameters) {
  for (const char* name : {"lqg_lqg", "fbl_lqg"}) {
    // A linearized (or black-box) file has no physical parameters.
    EXPECT_EQ(MismatchField(PendulumFile(), "no_greybox.yaml", name), "points[].fit")
        << name;
    LpvFile f = AnalyticGreyBoxFile();  // not a pendulum on a cart
    for (LpvFilePoint& p : f.points) p.fit["total_mass"] = 0.01;
    EXPECT_EQ(MismatchField(f, "greybox_bad.yaml", name), "points[].fit") << name;
    f = AnalyticGreyBoxFile();  // the nominal ρ (0.2 kg) outside the identified grid
    f.points.erase(f.points.begin());
    EXPECT_EQ(MismatchField(f, "greybox_grid.yaml", name), "grid") << name;
    f.points.resize(1);  // one identified point is used whatever ρ
    EXPECT_EQ(MismatchField(f, "greybox_one.yaml", name), "<no error>") << name;
  }
}

}  // namespace
}  // namespace ampc
