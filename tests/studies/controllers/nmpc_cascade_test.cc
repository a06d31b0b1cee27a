// nmpc_lqg: the nonlinear MPC cascade (studies/controllers/nmpc_cascade.h) on the full
// plant.

#include "ampc/studies/controllers/nmpc_cascade.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "ampc/models/robot_models.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/fbl_cascade.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {
namespace {

// The prediction model's θ̈ with ẍ eliminated is the FBL design model's f + b τ
// (fbl_cascade.h, written independently), and its ẍ follows from the second row.
TEST(NmpcCascadeTest, PendulumRhsMatchesTheLeanDynamicsOfTheFblModel) {
  const PlantParameters plant;
  const CartPendulumParameters c = MakeDesignModels(plant).pendulum;
  Eigen::VectorXd p(PendulumRhs::kNumParameters);
  p << c.cart_mass, c.mass, c.length, c.wheel_radius, c.gravity, 0.4, 0.0, 0.0, 0.0;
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

// With the locked arm's inertia and the frictions, the right-hand side is the rigid
// model of models/robot_models.h (written separately, in θ₀ coordinates): the same ẍ
// and θ̈ at θ_cog = θ₀ + β.
TEST(NmpcCascadeTest, RigidParametersGiveTheRigidModel) {
  PlantParameters plant;
  plant.payload = 0.1;
  const RigidBody body = LockedArmBody(plant);
  Eigen::VectorXd p(PendulumRhs::kNumParameters);
  p << plant.effective_base_mass(), body.mass, body.length, plant.wheel_radius,
      plant.gravity, -0.3, body.inertia_cog, plant.friction_x, plant.friction_theta0;
  ASSERT_GT(body.inertia_cog, 0.0);
  for (const double theta0 : {-0.6, -0.2, 0.1, 0.4}) {
    ModelVector<double> xr(4);
    xr << 0.3, theta0, 0.7, -1.3;
    const ModelVector<double> fr = RigidModel::Derivative(0.0, xr, 1.5 - 0.3, plant);
    const Eigen::Vector4d s(xr(0), theta0 + body.offset, xr(2), xr(3));
    const Eigen::Vector4d f = PendulumRhs{}(s, Eigen::Matrix<double, 1, 1>(1.5), p);
    EXPECT_NEAR(f(2), fr(2), 1e-10) << theta0;
    EXPECT_NEAR(f(3), fr(3), 1e-10) << theta0;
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
// steps and the payload step), every sample solved, the torque within its bound, and
// tracks the position reference. Run in the real-time-iteration mode: the converged
// Ipopt mode takes ~25 ms per sample on the project's 2-core VM (20000 samples: ~9 min;
// docs/nmpc.md quotes that run), and the next test holds the two modes' moves
// together.
TEST(NmpcCascadeTest, BalancesTheFullPlantThroughThePaperScenario) {
  const Scenario scenario = PaperScenario();
  ControllerSettings settings = DefaultSettings("nmpc_lqg");
  settings.SetText("solver", "rti");
  const ClosedLoopResult r = RunController(settings, scenario, PlantParameters{});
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
  EXPECT_EQ(r.metrics.payload.size(), 1u);
  // Every position step settles, and the robot ends at the origin.
  ASSERT_EQ(r.metrics.settling_s.size(), 4u);
  for (const auto& s : r.metrics.settling_s) EXPECT_TRUE(s.has_value());
  EXPECT_LT(std::abs(r.rows.back().x()), 0.02);
  EXPECT_LT(r.metrics.peak_theta_after_start, 0.2);
  EXPECT_GT(r.metrics.qp_time_median_us, 0.0);
}

// The real-time iteration (one Gauss–Newton SQP step per sample) against the converged
// Ipopt NMPC over the first 4 s of the paper scenario (the recovery from the −10° start,
// the largest moves of the run): the moves agree within 2e-3 N·m (measured over the whole
// 200 s by hand, docs/nmpc.md: 3.6e-4 N·m at most, at t = 0, where the RTI starts from a
// crude guess), on torques of up to ~6 N·m. 4 s, not longer: the Ipopt run costs ~20 ms
// per sample, ×10 under the sanitizers.
TEST(NmpcCascadeTest, RealTimeIterationMovesAreThoseOfTheConvergedNmpc) {
  Scenario scenario = PaperScenario();
  scenario.duration = 4.0;
  ControllerSettings ipopt = DefaultSettings("nmpc_lqg");
  ControllerSettings rti = ipopt;
  rti.SetText("solver", "rti");
  const ClosedLoopResult a = RunController(ipopt, scenario, PlantParameters{});
  const ClosedLoopResult b = RunController(rti, scenario, PlantParameters{});
  ASSERT_FALSE(a.metrics.fell);
  ASSERT_FALSE(b.metrics.fell);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  double worst = 0.0, peak = 0.0;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    worst = std::max(worst, std::abs(a.rows[k].u - b.rows[k].u));
    peak = std::max(peak, std::abs(a.rows[k].u));
  }
  EXPECT_LT(worst, 2e-3);
  EXPECT_GT(peak, 1.0);  // the comparison has moves to compare
  EXPECT_EQ(a.metrics.fallbacks, 0u);
}

// From θ₀ = −30° the linear MPC cascade falls (it holds full torque past upright); the
// NMPC, with its 0.8 s horizon on the nonlinear model, brakes in time and recovers.
TEST(NmpcCascadeTest, RecoversFromMinus30DegreesWhereTheLinearMpcFalls) {
  Scenario scenario = PaperScenario();
  scenario.duration = 8.0;
  scenario.initial_deg = {-30.0, 10.0, 10.0, 10.0};
  ControllerSettings rti = DefaultSettings("nmpc_lqg");
  rti.SetText("solver", "rti");
  const ClosedLoopResult n = RunController(rti, scenario, PlantParameters{});
  const ClosedLoopResult m =
      RunController(DefaultSettings("mpc_lqg"), scenario, PlantParameters{});
  EXPECT_TRUE(m.metrics.fell);
  ASSERT_FALSE(n.metrics.fell) << "fell at " << n.metrics.fell_at.value_or(-1);
  EXPECT_LT(std::abs(n.rows.back().theta_cog), 0.05);
}

// The rigid prediction model (`model: rigid`) recovers from −30° too, and its moves
// differ from the pendulum's (the inertia and frictions enter the plan).
TEST(NmpcCascadeTest, TheRigidPredictionModelRecoversFromMinus30Degrees) {
  Scenario scenario = PaperScenario();
  scenario.duration = 8.0;
  scenario.initial_deg = {-30.0, 10.0, 10.0, 10.0};
  ControllerSettings rigid = DefaultSettings("nmpc_lqg");
  rigid.SetText("solver", "rti");
  ControllerSettings pendulum = rigid;
  rigid.SetText("model", "rigid");
  const ClosedLoopResult r = RunController(rigid, scenario, PlantParameters{});
  const ClosedLoopResult n = RunController(pendulum, scenario, PlantParameters{});
  ASSERT_FALSE(r.metrics.fell) << "fell at " << r.metrics.fell_at.value_or(-1);
  EXPECT_LT(std::abs(r.rows.back().theta_cog), 0.05);
  ASSERT_EQ(r.rows.size(), n.rows.size());
  double differ = 0.0;
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    differ = std::max(differ, std::abs(r.rows[k].u - n.rows[k].u));
  }
  EXPECT_GT(differ, 1e-3);
}

}  // namespace
}  // namespace ampc
