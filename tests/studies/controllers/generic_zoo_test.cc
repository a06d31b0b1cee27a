// The generic controllers on the built-in plants of the zoo: the cart-pole and the planar
// quadrotor (LQG, MPC, AMPC, NMPC stabilize and follow reference steps; the quadrotor
// also a payload step), and the quadruple tank (MPC and decentralized PID follow level
// steps in both phase settings).

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "ampc/models/plants/plant.h"
#include "ampc/studies/controllers/registry.h"
#include "support/test_plants_system.h"

namespace ampc {
namespace {

SystemContext ZooContext(const std::string& name, const std::string& fidelity,
                         double ts) {
  return test::ContextOf(GetPlant(name, fidelity, "plant"), ts);
}

// Indices of the stepping parameters in p (the scheduling values' order).
std::vector<int> SteppingIndices(const Plant& plant) {
  std::vector<int> out;
  for (std::size_t i = 0; i < plant.parameters().size(); ++i) {
    if (plant.parameters()[i].steps) out.push_back(static_cast<int>(i));
  }
  return out;
}

class ZooCartPoleTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ZooCartPoleTest, StabilizesAndFollowsAPositionStep) {
  const SystemContext c = ZooContext("cart_pole", "", 0.02);
  const Plant& plant = *c.plant;
  auto controller = DefaultSettings(GetParam()).BuildSystem(c);
  Eigen::VectorXd x0 = c.x_eq;
  x0(plant.StateIndex("theta")) = 0.1;
  const int ix = plant.OutputIndex("x"), ith = plant.OutputIndex("theta");
  const auto reference = [&](double t) {
    Eigen::VectorXd r = Eigen::VectorXd::Zero(plant.ny());
    r(ix) = t >= 1.0 ? 0.5 : 0.0;
    return r;
  };
  const test::TestRun run = test::RunTestLoop(
      plant, *controller, c.ts, 10.0, x0, reference, [&](double) { return c.parameters; },
      SteppingIndices(plant));
  ASSERT_FALSE(run.failed) << run.failure;
  EXPECT_NEAR(run.y.back()(ix), 0.5, 0.02);
  EXPECT_NEAR(run.y.back()(ith), 0.0, 0.01);
  EXPECT_LT(run.max_abs_output(ith), 0.4);
}

INSTANTIATE_TEST_SUITE_P(Generic, ZooCartPoleTest,
                         ::testing::Values("lqg", "mpc", "ampc", "nmpc"));

class ZooQuadrotorTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ZooQuadrotorTest, StabilizesFollowsStepsAndCarriesAPayload) {
  const SystemContext c = ZooContext("planar_quadrotor", "", 0.02);
  const Plant& plant = *c.plant;
  ControllerSettings s = DefaultSettings(GetParam());
  // Three outputs, two inputs: the LQG integrates the two positions (offset-free after
  // the payload step); the attitude follows from them.
  if (GetParam() == "lqg") s.SetText("integral_outputs", "x, y");
  auto controller = s.BuildSystem(c);
  Eigen::VectorXd x0 = c.x_eq;
  x0(plant.StateIndex("phi")) = 0.2;
  const int ix = plant.OutputIndex("x"), iy = plant.OutputIndex("y");
  const Eigen::VectorXd y_eq = plant.Outputs(c.x_eq, c.parameters);
  const auto reference = [&](double t) {
    Eigen::VectorXd r = y_eq;
    if (t >= 1.0) r(ix) += 0.5;
    if (t >= 3.0) r(iy) += 0.3;
    return r;
  };
  const int payload = plant.ParameterIndex("payload");
  const auto parameters = [&](double t) {
    Eigen::VectorXd p = c.parameters;
    if (t >= 6.0) p(payload) = 0.15;  // kg, about 30 % of the body's mass
    return p;
  };
  const test::TestRun run = test::RunTestLoop(
      plant, *controller, c.ts, 14.0, x0, reference, parameters, SteppingIndices(plant));
  ASSERT_FALSE(run.failed) << run.failure;
  EXPECT_NEAR(run.y.back()(ix), y_eq(ix) + 0.5, 0.02);
  EXPECT_NEAR(run.y.back()(iy), y_eq(iy) + 0.3, 0.02);
  EXPECT_NEAR(run.y.back()(plant.OutputIndex("phi")), 0.0, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Generic, ZooQuadrotorTest,
                         ::testing::Values("lqg", "mpc", "ampc", "nmpc"));

struct TankCase {
  std::string fidelity;
  std::string controller;
};

class ZooTankTest : public ::testing::TestWithParam<TankCase> {};

TEST_P(ZooTankTest, FollowsLevelSteps) {
  const TankCase& k = GetParam();
  const SystemContext c = ZooContext("quadruple_tank", k.fidelity, 1.0);
  const Plant& plant = *c.plant;
  ControllerSettings s = DefaultSettings(k.controller);
  const bool nmp = k.fidelity == "nonminimum_phase";
  if (k.controller == "mpc") {
    // Horizons over the tanks' time constants (about a minute; the non-minimum-phase
    // zero is slower still).
    s.SetNumber("prediction_horizon", 120);
    s.SetNumber("control_horizon", 10);
  }
  if (k.controller == "pid") {
    // Johansson's pairing: h1–v1, h2–v2 in the minimum-phase setting; crossed where the
    // valves send most of each pump's flow to the upper tank of the other side.
    s.SetText("pairs", nmp ? "h1:v2, h2:v1" : "h1:v1, h2:v2");
    s.SetNumbers("kp", {nmp ? 0.5 : 3.0});
    s.SetNumbers("ki", {nmp ? 0.005 : 0.1});
  }
  auto controller = s.BuildSystem(c);
  const Eigen::VectorXd y_eq = plant.Outputs(c.x_eq, c.parameters);
  const auto reference = [&](double t) {
    Eigen::VectorXd r = y_eq;
    if (t >= 50.0) r(0) += 1.0;
    if (t >= 600.0) r(1) -= 1.0;
    return r;
  };
  const double duration = 1500.0;
  const test::TestRun run = test::RunTestLoop(
      plant, *controller, c.ts, duration, c.x_eq, reference,
      [&](double) { return c.parameters; }, SteppingIndices(plant));
  ASSERT_FALSE(run.failed) << run.failure;
  EXPECT_NEAR(run.y[599](0), y_eq(0) + 1.0, 0.05);
  EXPECT_NEAR(run.y.back()(0), y_eq(0) + 1.0, 0.05);
  EXPECT_NEAR(run.y.back()(1), y_eq(1) - 1.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Generic, ZooTankTest,
                         ::testing::Values(TankCase{"minimum_phase", "mpc"},
                                           TankCase{"minimum_phase", "pid"},
                                                                TankCase{"nonminimum_phase", "pid"}),
                         [](const ::testing::TestParamInfo<TankCase>& info) {
                           return info.param.fidelity + "_" + info.param.controller;
                         });

}  // namespace
}  // namespace ampc
