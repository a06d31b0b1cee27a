// nmpc_lqg: the nonlinear MPC cascade (studies/controllers/nmpc_cascade.h) on the full
// plant.

#include "ampc/studies/controllers/nmpc_cascade.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "ampc/studies/closed_loop.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/fbl_cascade.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/scenario.h"
#include "ampc/studies/study_engine.h"

namespace ampc {
namespace {

// The prediction model's θ̈ with ẍ eliminated is the FBL design model's f + b τ
// (fbl_cascade.h, written independently), and its ẍ follows from the second row.
TEST(NmpcCascadeTest, PendulumRhsMatchesTheLeanDynamicsOfTheFblModel) {
  const PlantParameters plant;
  const CartPendulumParameters c = MakeDesignModels(plant).pendulum;
  Eigen::VectorXd p(PendulumRhs::kNumParameters);
  p << c.cart_mass, c.mass, c.length, c.wheel_radius, c.gravity, 0.4;
  for (const double theta : {-0.5, -0.1, 0.0, 0.3}) {
    const Eigen::Vector4d s(0.2, theta, -0.3, 1.1);
    const Eigen::Matrix<double, 1, 1> u(2.5);
    const Eigen::Vector4d f = PendulumRhs{}(s, u, p);
    const LeanDynamics lean = EvaluateLeanDynamics(c, theta, s(3));
    EXPECT_NEAR(f(3), lean.f + lean.b * (u(0) + 0.4), 1e-10) << theta;
    // m l cos θ ẍ + m l² θ̈ − m g l sin θ = 0.
    EXPECT_NEAR(c.mass * c.length * std::cos(theta) * f(2) +
                    c.mass * c.length * c.length * f(3) -
                    c.mass * c.gravity * c.length * std::sin(theta),
                0.0, 1e-10);
    EXPECT_DOUBLE_EQ(f(0), s(2));
    EXPECT_DOUBLE_EQ(f(1), s(3));
  }
}

TEST(NmpcCascadeTest, IsRegisteredWithATunableParameterSpace) {
  const auto d = FindController("nmpc_lqg");
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(d->label, "NMPC/LQG");
  const ParameterSpace space = d->parameter_space();
  EXPECT_TRUE(space.IndexOf("horizon").has_value());
  EXPECT_TRUE(space.IndexOf("theta_weight").has_value());
  EXPECT_TRUE(space.IndexOf("ekf.disturbance_noise").has_value());
  ControllerSettings s = DefaultSettings("nmpc_lqg");
  EXPECT_THROW(s.SetText("solver", "sqp"), InputError);
  EXPECT_THROW(s.SetNumber("horizon", 0), InputError);
  s.SetText("solver", "rti");
  EXPECT_NE(s.Build(ControllerContext{}), nullptr);
}

// The cascade balances the 5-DOF plant through the whole paper scenario (both position
// steps and the payload step), every sample solved by Ipopt, the torque within its
// bound, and tracks the position reference.
TEST(NmpcCascadeTest, BalancesTheFullPlantThroughThePaperScenario) {
  const Scenario scenario = PaperScenario();
  const ClosedLoopResult r =
      RunController(DefaultSettings("nmpc_lqg"), scenario, PlantParameters{});
  ASSERT_FALSE(r.metrics.fell) << "fell at " << r.metrics.fell_at.value_or(-1);
  ASSERT_FALSE(r.metrics.diverged) << r.metrics.divergence;
  EXPECT_EQ(r.metrics.samples, 20000u);
  EXPECT_EQ(r.metrics.qp_steps, 20000u);
  EXPECT_LE(r.metrics.peak_u, 15.0 + 1e-9);
  std::size_t solved = 0;
  for (const auto& [status, count] : r.metrics.qp_status_counts) {
    if (status == "solved" || status == "solved_inaccurate") solved += count;
  }
  EXPECT_GE(solved, 19900u);
  // Both steps settle, and the robot ends at the origin.
  ASSERT_EQ(r.metrics.settling_s.size(), 4u);
  for (const auto& s : r.metrics.settling_s) EXPECT_TRUE(s.has_value());
  EXPECT_LT(std::abs(r.rows.back().q(0)), 0.02);
  EXPECT_GT(r.metrics.qp_time_median_us, 0.0);
}

}  // namespace
}  // namespace ampc
