// The generic controllers lqg, mpc, ampc, nmpc and pid (generic_*.cc) on the test plants
// of support/test_plants_system.h, and the LPV model of a plant over a parameter.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/models/plants/plant_lpv.h"
#include "ampc/studies/controllers/registry.h"
#include "support/test_plants_system.h"

namespace ampc {
namespace {

using test::ContextOf;
using test::RunTestLoop;
using test::TestCartPole;
using test::TestMimo;

constexpr double kTs = 0.02;

// x reference: 0, then 0.5 m from t = 1 s; θ reference 0.
Eigen::VectorXd CartPoleReference(double t) {
  return Eigen::Vector2d(t >= 1.0 ? 0.5 : 0.0, 0.0);
}

class CartPoleTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CartPoleTest, StabilizesFromAnOffsetAndTracksAStep) {
  const auto plant = TestCartPole();
  const SystemContext c = ContextOf(plant, kTs);
  auto controller = DefaultSettings(GetParam()).BuildSystem(c);
  EXPECT_EQ(controller->name(), GetParam());
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  x0(2) = 0.1;  // rad off upright
  const test::TestRun run =
      RunTestLoop(*plant, *controller, kTs, 8.0, x0, CartPoleReference,
                  [&](double) { return c.parameters; }, {0});
  ASSERT_FALSE(run.failed);
  EXPECT_LT(run.max_abs_output(1), 0.5);
  const Eigen::VectorXd& y = run.y.back();
  EXPECT_NEAR(y(0), 0.5, 0.02);
  EXPECT_NEAR(y(1), 0.0, 0.01);
  // Before the step, the pole was back upright near x = 0 (t = 1 s: sample 49).
  EXPECT_NEAR(run.y[49](1), 0.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Generic, CartPoleTest,
                         ::testing::Values("lqg", "mpc", "ampc", "nmpc"));

TEST(GenericAmpcTest, ItsModelFollowsTheSchedulingValue) {
  const auto plant = TestCartPole();
  const SystemContext c = ContextOf(plant, kTs);
  auto ampc = DefaultSettings("ampc").BuildSystem(c);
  auto mpc = DefaultSettings("mpc").BuildSystem(c);
  // The pole mass steps from 0.2 to 0.8 kg at t = 3 s.
  const auto params = [&](double t) {
    Eigen::VectorXd p = c.parameters;
    if (t >= 3.0) p(0) = 0.8;
    return p;
  };
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(4);
  x0(2) = 0.1;
  const test::TestRun a =
      RunTestLoop(*plant, *ampc, kTs, 8.0, x0, CartPoleReference, params, {0});
  const test::TestRun m =
      RunTestLoop(*plant, *mpc, kTs, 8.0, x0, CartPoleReference, params, {0});
  ASSERT_FALSE(a.failed);
  ASSERT_FALSE(m.failed);
  // The same model at the nominal value: the same inputs until the step.
  const std::size_t step = 150;
  for (std::size_t k = 0; k < step; ++k) EXPECT_NEAR(a.u[k](0), m.u[k](0), 1e-9) << k;
  double diff = 0;
  for (std::size_t k = step + 1; k < a.u.size(); ++k) {
    diff = std::max(diff, std::abs(a.u[k](0) - m.u[k](0)));
  }
  EXPECT_GT(diff, 1e-3);  // the scheduled model differs once the mass changed
  EXPECT_NEAR(a.y.back()(0), 0.5, 0.02);
  EXPECT_NEAR(a.y.back()(1), 0.0, 0.01);
}

TEST(GenericPidTest, TracksStepsOnAStableMimoPlant) {
  const auto plant = TestMimo();
  const SystemContext c = ContextOf(plant, kTs);
  ControllerSettings s = DefaultSettings("pid");
  s.SetText("pairs", "y1:u1, y2:u2");
  s.SetNumbers("kp", {1.0});
  s.SetNumbers("ki", {2.0});
  auto pid = s.BuildSystem(c);
  const auto reference = [](double t) {
    return Eigen::Vector2d(t >= 1.0 ? 1.5 : 1.0, t >= 5.0 ? 0.7 : 1.0).eval();
  };
  const test::TestRun run =
      RunTestLoop(*plant, *pid, kTs, 12.0, Eigen::VectorXd::Ones(2), reference,
                  [&](double) { return c.parameters; }, {0});
  ASSERT_FALSE(run.failed);
  EXPECT_NEAR(run.y.back()(0), 1.5, 1e-2);
  EXPECT_NEAR(run.y.back()(1), 0.7, 1e-2);
  // Before the second step y1 had settled at its reference too.
  EXPECT_NEAR(run.y[249](0), 1.5, 2e-2);
  for (const Eigen::VectorXd& u : run.u) {
    EXPECT_GE(u.minCoeff(), 0.0);
    EXPECT_LE(u.maxCoeff(), 10.0);
  }
}

TEST(GenericLinearControllersTest, TrackTheMimoPlantOffsetFree) {
  const auto plant = TestMimo();
  const SystemContext c = ContextOf(plant, kTs);
  // The plant's k steps 1 → 1.5 at t = 4 s: a model error the integral action (lqg) or
  // the disturbance estimate (mpc, ampc) removes.
  const auto params = [&](double t) {
    Eigen::VectorXd p = c.parameters;
    if (t >= 4.0) p(0) = 1.5;
    return p;
  };
  const auto reference = [](double t) {
    return Eigen::Vector2d(t >= 1.0 ? 1.4 : 1.0, 1.2).eval();
  };
  for (const char* name : {"lqg", "mpc", "ampc", "nmpc"}) {
    SCOPED_TRACE(name);
    auto controller = DefaultSettings(name).BuildSystem(c);
    const test::TestRun run = RunTestLoop(
        *plant, *controller, kTs, 12.0, Eigen::VectorXd::Ones(2), reference, params, {0});
    ASSERT_FALSE(run.failed);
    EXPECT_NEAR(run.y.back()(0), 1.4, 1e-2);
    EXPECT_NEAR(run.y.back()(1), 1.2, 1e-2);
  }
}

TEST(GenericSettingsTest, ErrorsNameTheField) {
  const SystemContext cart = ContextOf(TestCartPole(), kTs);
  const auto field_of = [](const ControllerSettings& s, const SystemContext& c) {
    try {
      s.BuildSystem(c);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("no error");
  };
  ControllerSettings a = DefaultSettings("ampc");
  a.SetText("schedule", "length");  // a parameter, but not a stepping one
  EXPECT_EQ(field_of(a, cart), "schedule");
  a.SetText("schedule", "nope");
  EXPECT_EQ(field_of(a, cart), "schedule");
  EXPECT_EQ(field_of(DefaultSettings("ampc"), ContextOf(TestMimo(false), kTs)),
            "schedule");
  ControllerSettings p = DefaultSettings("pid");
  p.SetText("pairs", "x:force, speed:force");
  EXPECT_EQ(field_of(p, cart), "pairs");
  p.SetText("pairs", "x:torque");
  EXPECT_EQ(field_of(p, cart), "pairs");
  p.SetText("pairs", "x:force");
  p.SetNumbers("kp", {1.0, 2.0});  // two gains for one pair
  EXPECT_EQ(field_of(p, cart), "kp");
  ControllerSettings l = DefaultSettings("lqg");
  l.SetNumbers("output_weight", {1.0, 2.0, 3.0});  // the plant has two outputs
  EXPECT_EQ(field_of(l, cart), "output_weight");
  l = DefaultSettings("lqg");
  l.SetText("integral_outputs", "theta, x");  // two integrators, one input
  EXPECT_EQ(field_of(l, cart), "integral_outputs");
}

TEST(GenericRegistryTest, GenericRowsRunOnAnyPlantOnly) {
  for (const char* name : {"lqg", "mpc", "ampc", "nmpc", "pid"}) {
    SCOPED_TRACE(name);
    const auto row = GetController(name, "controller");
    EXPECT_FALSE(row->build);
    EXPECT_TRUE(row->build_system);
    EXPECT_GT(row->parameter_space().size(), 0u);
    EXPECT_THROW(DefaultSettings(name).Build(ControllerContext{}), InputError);
    EXPECT_THROW(RequireCascadeController(*row, "f.yaml", "controllers[0]"), InputError);
  }
  EXPECT_NO_THROW(RequireCascadeController(*GetController("lqg_lqg", "c"), "", "c"));
}

TEST(PlantLpvTest, LinearizesOverAParameterAtItsEquilibria) {
  const auto plant = TestMimo();
  const Eigen::VectorXd p = test::Defaults(*plant);
  const LpvModel lpv = LinearizeOverParameter(*plant, p, "k", {0.5, 1.0, 2.0});
  ASSERT_EQ(lpv.points().size(), 3u);
  EXPECT_EQ(lpv.parameter_name(), "k");
  for (const LpvPoint& pt : lpv.points()) {
    Eigen::VectorXd q = p;
    q(0) = pt.rho;
    EXPECT_EQ(pt.model.ts, 0.0);
    EXPECT_LT(plant->Derivative(pt.x_op, pt.u_op, q).norm(), 1e-12);
    // ∂f1/∂x1 = −k − 0.05 x2 at x = (1, 1).
    EXPECT_NEAR(pt.model.A(0, 0), -pt.rho - 0.05, 1e-12);
    EXPECT_EQ(pt.model.C, Eigen::MatrixXd::Identity(2, 2));
    EXPECT_EQ(pt.model.D, Eigen::MatrixXd::Zero(2, 2));
  }
  EXPECT_NE(lpv.points()[0].u_op(0), lpv.points()[2].u_op(0));
  EXPECT_THROW(LinearizeOverParameter(*plant, p, "nope", {1.0}), std::invalid_argument);
  EXPECT_THROW(LinearizeOverParameter(*plant, p, "k", {2.0, 1.0}), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
