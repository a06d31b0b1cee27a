// ampc_est_lqg: the AMPC scheduled on its own estimate of ρ (payload_estimator.h).

#include "ampc/studies/controllers/payload_estimator.h"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "ampc/models/cog.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/mpc_cascade.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/report.h"

namespace ampc {
namespace {

// The estimator of the spec's robot over ρ ∈ [lo, hi], as ampc_est_lqg's factory builds
// it (at the controllers' 10 ms).
PayloadEstimatorSettings EstimatorFor(const PlantParameters& plant, double lo,
                                      double hi) {
  return MakePayloadEstimatorSettings(plant, lo, hi, 0.01);
}

// The momentum balance holds for any motion of the plant, so on noise-free measurements
// of the full 5-DOF plant (balanced by the LQG cascade through a position step) the
// estimate converges to the true ρ from a wrong start.
TEST(PayloadEstimatorTest, FindsTheTruePayloadOfTheFullPlantFromNoiseFreeMotion) {
  for (const double payload : {0.0, 0.1, 0.2}) {
    SCOPED_TRACE("payload " + std::to_string(payload));
    PlantParameters plant;
    SimulatorSettings sim_settings;
    sim_settings.noise.sigma_x = 0.0;
    sim_settings.noise.sigma_theta = 0.0;
    JointState initial;
    initial.q = Eigen::VectorXd::Zero(plant.num_coordinates());
    initial.qd = Eigen::VectorXd::Zero(plant.num_coordinates());
    for (int i = 1; i < plant.num_links(); ++i) {
      initial.q(1 + i) = plant.arm_setpoint[static_cast<std::size_t>(i - 1)];
    }
    // θ₀ such that θ_cog = 0: upright.
    PlantParameters loaded = plant;
    loaded.payload = payload;
    initial.q(1) = -LockedArmCenterOfGravity(loaded).angle;
    PlantSimulator sim(plant, sim_settings, initial, HeldSchedule::Constant(payload));

    PayloadEstimatorSettings e = EstimatorFor(plant, 0.1, 0.6);
    e.initial_rho = 0.5;              // wrong on purpose
    e.sigma_x = e.sigma_theta = 0.0;  // no noise to compensate
    PayloadEstimator estimator(e);
    // The LQG cascade (it knows nothing of ρ) balances it through a position step.
    std::unique_ptr<CascadeController> lqg =
        DefaultSettings("lqg_lqg").Build(ControllerContext{});
    double torque = 0.0;
    for (int k = 0; k < 600; ++k) {
      const PlantMeasurement m = sim.Measure();
      estimator.Update(m.x, m.theta_cog, torque);
      CascadeMeasurement cm;
      cm.t = 0.01 * k;
      cm.x_ref = cm.t >= 0.5 && cm.t < 3.0 ? 0.3 : 0.0;
      cm.x = m.x;
      cm.theta = m.theta_cog;
      torque = sim.Saturate(lqg->Step(cm).torque);
      sim.Step(torque);
      ASSERT_FALSE(sim.fallen());
    }
    EXPECT_NEAR(estimator.rho_hat(), plant.RhoFor(payload), 0.01);
  }
}

// A pick-up (payload 0 → `payload` at t = 2 s) on the full plant balanced by the LQG
// cascade at rest: the lean jumps by about β(ρ_new) − β(ρ_old), and the estimate from
// that jump alone (jump_samples after it) is the new ρ within 5 %. Measured noise-free:
// the jump is 6 % larger than the locked-arm table's (0.0228 against 0.0215 rad for
// 0.2 kg: the servoed arm is not exactly at its set point), so ρ is 3.4 % (0.2 kg) and
// 4.6 % (0.3 kg) high; the momentum balance corrects that later (jump_model_std).
TEST(PayloadEstimatorTest, TheLeanJumpOfAPickUpGivesTheNewPayload) {
  for (const bool noisy : {false, true}) {
    for (const double payload : {0.2, 0.3}) {
      SCOPED_TRACE((noisy ? "noisy, payload " : "noise-free, payload ") +
                   std::to_string(payload));
      PlantParameters plant;
      SimulatorSettings sim_settings;
      sim_settings.noise.seed = 3;
      if (!noisy) sim_settings.noise.sigma_x = sim_settings.noise.sigma_theta = 0.0;
      JointState initial;
      initial.q = Eigen::VectorXd::Zero(plant.num_coordinates());
      initial.qd = Eigen::VectorXd::Zero(plant.num_coordinates());
      for (int i = 1; i < plant.num_links(); ++i) {
        initial.q(1 + i) = plant.arm_setpoint[static_cast<std::size_t>(i - 1)];
      }
      initial.q(1) = -LockedArmCenterOfGravity(plant).angle;
      HeldSchedule schedule{{{0.0, 0.0}, {2.0, payload}}};
      PlantSimulator sim(plant, sim_settings, initial, schedule);
      PayloadEstimatorSettings e = EstimatorFor(plant, 0.1, 0.6);
      e.initial_rho = plant.rho();
      if (!noisy) e.sigma_x = e.sigma_theta = 0.0;
      PayloadEstimator estimator(e);
      std::unique_ptr<CascadeController> lqg =
          DefaultSettings("lqg_lqg").Build(ControllerContext{});
      double torque = 0.0;
      const int jump_sample = 200;  // the first sample at or after 2 s
      for (int k = 0; k < jump_sample + e.jump_samples; ++k) {
        const PlantMeasurement m = sim.Measure();
        estimator.Update(m.x, m.theta_cog, torque);
        CascadeMeasurement cm;
        cm.t = 0.01 * k;
        cm.x = m.x;
        cm.theta = m.theta_cog;
        torque = sim.Saturate(lqg->Step(cm).torque);
        sim.Step(torque);
        ASSERT_FALSE(sim.fallen());
        if (k == jump_sample + e.jump_samples - 2) {
          EXPECT_TRUE(std::isnan(estimator.jump_rho()));  // not fitted yet
        }
      }
      EXPECT_EQ(estimator.windows(), 2);
      const double truth = plant.RhoFor(payload);
      EXPECT_NEAR(estimator.jump_rho(), truth, 0.05 * truth);
      if (noisy) {
        // The momentum balance has no information yet: ρ̂ is the jump's estimate.
        EXPECT_EQ(estimator.rho_hat(), estimator.jump_rho());
      } else {
        // Noise-free it has (σ_y = 0: the jump's weight is 0), and it is closer.
        EXPECT_LT(std::abs(estimator.rho_hat() - truth),
                  std::abs(estimator.jump_rho() - truth));
      }
    }
  }
}

TEST(PayloadEstimatorTest, RejectsBadSettings) {
  PayloadEstimatorSettings e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.memory = -1.0;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.prior_weight = 0.0;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.sigma_theta = -1e-3;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.initial_rho = 0.5;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.moment.pop_back();
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.angle.pop_back();
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.angle[3] = e.angle[1];  // not monotone
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.jump_samples = 2;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
  e = EstimatorFor(PlantParameters{}, 0.2, 0.4);
  e.jump_model_std = -0.1;
  EXPECT_THROW(PayloadEstimator{e}, std::invalid_argument);
}

// At rest under sensor noise alone the momentum balance holds no information; the noise
// enters the regressor and the output with a strong correlation (through M_e), which
// the compensation removes: with it the estimate stays near its start, without it
// (σ set to 0 in the estimator, the noise still there) it runs off.
TEST(PayloadEstimatorTest, TheNoiseCompensationRemovesTheErrorsInVariablesBias) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nx(0.0, 1e-4), nt(0.0, 1e-3);
  PayloadEstimatorSettings compensated = EstimatorFor(PlantParameters{}, 0.0, 1.0);
  compensated.initial_rho = 0.3;
  compensated.memory = 1e6;
  PayloadEstimatorSettings plain = compensated;
  plain.sigma_x = plain.sigma_theta = 0.0;
  PayloadEstimator a(compensated), b(plain);
  EXPECT_LT(a.noise_cross(), 0.0);  // −(M_e + m₀)·m'·σ_x² − a₀·a'·σ_θ²
  EXPECT_GT(a.noise_power(), 0.0);
  EXPECT_EQ(b.noise_power(), 0.0);
  for (int k = 0; k < 20000; ++k) {
    const double x = nx(rng), theta = nt(rng);
    a.Update(x, theta, 0.0);
    b.Update(x, theta, 0.0);
  }
  EXPECT_NEAR(a.rho_hat(), 0.3, 0.05);
  EXPECT_GT(std::abs(b.rho_hat() - 0.3), 0.25);
  EXPECT_EQ(a.windows(), 1);  // 20000 samples of noise: no false jump
}

// A step of the measured lean (a pick-up: the mass distribution changed) starts a new
// window; a lean that moves as fast as a fall does not.
TEST(PayloadEstimatorTest, AJumpOfTheLeanStartsANewWindow) {
  PayloadEstimator e(EstimatorFor(PlantParameters{}, 0.2, 0.4));
  for (int k = 0; k < 100; ++k) e.Update(0.0, 0.0, 0.0);
  EXPECT_EQ(e.windows(), 1);
  for (int k = 0; k < 100; ++k) e.Update(0.0, 0.03, 0.0);  // jump of 0.03 rad
  EXPECT_EQ(e.windows(), 2);
  // θ accelerating at 100 rad/s² (second difference 0.01 rad at 100 Hz): motion.
  for (int k = 0; k < 20; ++k) e.Update(0.0, 0.03 + 50.0 * 1e-4 * k * k, 0.0);
  EXPECT_EQ(e.windows(), 2);
}

TEST(AmpcEstLqgTest, IsRegisteredWithItsEstimatorInTheParameterSpace) {
  const ControllerSettings s = DefaultSettings("ampc_est_lqg");
  const ParameterSpace space = s.definition().parameter_space();
  for (const char* key : {"estimator.memory"}) {
    EXPECT_TRUE(space.IndexOf(key).has_value()) << key;
  }
  EXPECT_EQ(ControllerLabel("ampc_est_lqg"), "AMPC/LQG (estimated ρ)");
  // The told ρ is not used: the controller's output carries its own estimate.
  const ControllerContext context;
  std::unique_ptr<CascadeController> c = s.Build(context);
  CascadeMeasurement m;
  m.rho = 123.0;  // nonsense that a told-ρ controller would reject (outside the grid)
  const CascadeOutput out = c->Step(m);
  EXPECT_NEAR(out.rho_hat, PlantParameters{}.rho(), 1e-12);
}

// The `paper` scenario (full plant, noise on, seed 1). Measured: ρ̂ stays within 10 % of
// ρ = 0.2 kg from the start; the pick-up at 100 s (ρ = 0.4 kg) starts a new window and
// its lean jump gives the new ρ at once (8 samples later); the momentum balance refines
// it: within 10 % from 100.1 s, at most 5.9 % off after 105 s (the target:
// within 10 % from 5 s after each change). IAE_x is within 15 % of ampc_lqg's (told ρ).
TEST(AmpcEstLqgTest, EstimatesThePayloadOfThePaperScenarioAndTracksLikeTheToldAmpc) {
  const Scenario scenario = PaperScenario();
  const ClosedLoopResult est =
      RunController(DefaultSettings("ampc_est_lqg"), scenario, PlantParameters{});
  const ClosedLoopResult told =
      RunController(DefaultSettings("ampc_lqg"), scenario, PlantParameters{});
  ASSERT_FALSE(est.metrics.fell);
  ASSERT_FALSE(told.metrics.fell);
  const std::vector<RhoEstimateWindow> windows =
      RhoEstimateErrors(est.rows, kRhoEstimateSettleS);
  ASSERT_EQ(windows.size(), 2u);  // before and after the pick-up at 100 s
  EXPECT_NEAR(windows[0].rho, 0.2, 1e-12);
  EXPECT_NEAR(windows[1].rho, 0.4, 1e-12);
  EXPECT_NEAR(windows[1].from, 105.0, 1e-9);
  EXPECT_LT(windows[0].max_relative_error, 0.10);
  ASSERT_TRUE(windows[0].within_10_percent_from.has_value());
  EXPECT_LE(*windows[0].within_10_percent_from, 5.0);
  ASSERT_TRUE(windows[1].within_10_percent_from.has_value());
  EXPECT_LE(*windows[1].within_10_percent_from, 105.0);
  EXPECT_LT(windows[1].max_relative_error, 0.10);
  EXPECT_LT(windows[1].mean_relative_error, 0.03);
  // Over the last 80 s (both position moves with the payload): within 5 % on average.
  double sum = 0.0;
  int n = 0;
  for (const ClosedLoopRow& r : est.rows) {
    if (r.t < 120.0) continue;
    sum += std::abs(r.controller.rho_hat - r.rho) / r.rho;
    ++n;
  }
  EXPECT_LT(sum / n, 0.05);
  EXPECT_LT(std::abs(est.metrics.iae_x - told.metrics.iae_x), 0.15 * told.metrics.iae_x)
      << "IAE_x " << est.metrics.iae_x << " vs " << told.metrics.iae_x;
  // The trace carries the estimate beside the truth.
  const Trace trace = ClosedLoopTrace(est);
  ASSERT_GE(trace.extra_columns.size(), 2u);
  EXPECT_EQ(trace.extra_columns[trace.extra_columns.size() - 2], "rho");
  EXPECT_EQ(trace.extra_columns.back(), "rho_hat");
  EXPECT_EQ(trace.rows.back().extra.back(), est.rows.back().controller.rho_hat);
  // The report states the estimate's error beside the other runs (and the claims
  // code takes the extra controller).
  const std::string md =
      ReportMarkdown(scenario, "", {{"ampc_lqg", told}, {"ampc_est_lqg", est}}, {});
  EXPECT_NE(md.find("## Estimated payload"), std::string::npos);
  EXPECT_NE(md.find("| AMPC/LQG (estimated ρ) | 105–200 | 0.4 |"), std::string::npos)
      << md;
  // The told-ρ controller's trace has no such columns, and nothing to score.
  EXPECT_TRUE(RhoEstimateErrors(told.rows, kRhoEstimateSettleS).empty());
  EXPECT_NE(ClosedLoopTrace(told).extra_columns.back(), "rho_hat");
}

}  // namespace
}  // namespace ampc
