#include "ampc/studies/engine/system_loop.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "ampc/studies/engine/system_scenario.h"
#include "support/system_test_plants.h"

namespace ampc {
namespace {

using testing::EngineFirstOrderParameters;
using testing::kDrift;
using testing::MakeEngineFirstOrderPlant;
using testing::ProportionalTestController;

SystemScenario Short(double duration = 1.0) {
  SystemScenario s;
  s.duration = duration;
  s.ts = 0.01;
  s.integration.dt = 1e-3;
  return s;
}

TEST(SignalSchedule, HeldAndLinear) {
  SignalSchedule held{{{1.0, 2.0}, {3.0, 4.0}}, false};
  EXPECT_EQ(held.At(0.0), 2.0);
  EXPECT_EQ(held.At(2.0), 2.0);
  EXPECT_EQ(held.At(3.0), 4.0);
  EXPECT_EQ(held.At(9.0), 4.0);
  SignalSchedule ramp{{{1.0, 2.0}, {3.0, 4.0}}, true};
  EXPECT_EQ(ramp.At(0.0), 2.0);
  EXPECT_DOUBLE_EQ(ramp.At(2.5), 3.5);
  EXPECT_EQ(ramp.At(5.0), 4.0);
  EXPECT_THROW(SignalSchedule{}.Validate("r"), std::invalid_argument);
  EXPECT_THROW((SignalSchedule{{{1.0, 0.0}, {1.0, 1.0}}, false}.Validate("r")),
               std::invalid_argument);
}

TEST(SystemScenario, ValidateNamesTheField) {
  const auto plant = MakeEngineFirstOrderPlant();
  const auto field_of = [&](const SystemScenario& s) -> std::string {
    try {
      s.Validate(*plant);
    } catch (const ScenarioFieldError& e) {
      return e.field() + ": " + e.problem();
    }
    return "";
  };
  EXPECT_EQ(field_of(Short()), "");
  SystemScenario s = Short();
  s.references = {{"h3", SignalSchedule{{{0, 1}}, false}}};
  EXPECT_EQ(field_of(s), "scenario.references.h3: unknown output (outputs: x)");
  s = Short();
  s.events = {{0.5, "b", 2.0}};
  EXPECT_EQ(field_of(s),
            "scenario.events[0]: parameter 'b' may not step during a run (stepping: a)");
  s.events = {{0.5, "zz", 2.0}};
  EXPECT_NE(field_of(s).find("unknown parameter 'zz'"), std::string::npos);
  s.events = {{2.0, "a", 2.0}};
  EXPECT_NE(field_of(s).find("outside [0, duration]"), std::string::npos);
  s = Short();
  s.noise = {{"x", -1.0}};
  EXPECT_EQ(field_of(s), "scenario.noise.x: must be a finite number >= 0");
  s = Short();
  s.initial = {{"v", 1.0}};
  EXPECT_EQ(field_of(s), "scenario.initial.v: unknown state (states: x)");
  s = Short();
  s.disturbances = {{"w", SignalSchedule{{{0, 1}}, false}}};
  EXPECT_EQ(field_of(s), "scenario.disturbances.w: unknown input (inputs: u)");
  s = Short();
  s.ts = 0.3;
  EXPECT_EQ(field_of(s), "scenario.duration: must be a whole number of samples ts");
  s = Short();
  s.integration.dt = 0.02;
  EXPECT_EQ(field_of(s), "scenario.integration.dt: must be in (0, ts]");
}

TEST(RunSystemLoop, ParameterEventActsFromItsExactTime) {
  // ẋ = a with u = 0 (b = 0): x(t) is linear in t, so RK4 is exact; an event between two
  // samples must change the slope at that instant, not at a sample.
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  s.events = {{0.5051, "a", 3.0}};
  const Eigen::VectorXd p = EngineFirstOrderParameters(0.0, 0.0, 1.0);
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0);
  const SystemRunResult run = RunSystemLoop(*plant, p, s, c);
  ASSERT_EQ(run.rows.size(), 100u);
  EXPECT_NEAR(run.rows[50].x(0), 0.50, 1e-12);
  EXPECT_NEAR(run.rows[51].x(0), 0.5051 + 3.0 * (0.51 - 0.5051), 1e-12);
  EXPECT_NEAR(run.rows[99].x(0), 0.5051 + 3.0 * (0.99 - 0.5051), 1e-12);
  // The scheduling value the controller sees is the true one at the sample.
  EXPECT_EQ(run.rows[50].scheduling(0), 1.0);
  EXPECT_EQ(run.rows[51].scheduling(0), 3.0);
  EXPECT_EQ(c.resets(), 1);
  EXPECT_EQ(c.steps(), 100);
}

TEST(RunSystemLoop, EventAtASampleAndAtTimeZero) {
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  s.events = {{0.0, "a", 2.0}, {0.3, "a", -1.0}};
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0);
  const SystemRunResult run =
      RunSystemLoop(*plant, EngineFirstOrderParameters(0.0, 0.0, 1.0), s, c);
  EXPECT_NEAR(run.rows[30].x(0), 0.6, 1e-12);
  EXPECT_EQ(run.rows[30].scheduling(0), -1.0);
  EXPECT_NEAR(run.rows[40].x(0), 0.5, 1e-12);
}

TEST(RunSystemLoop, NoiseIsSeeded) {
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  s.noise = {{"x", 0.1}};
  s.references = {{"x", SignalSchedule{{{0.0, 1.0}}, false}}};
  const Eigen::VectorXd p = EngineFirstOrderParameters();
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 5.0);
  s.seed = 7;
  const SystemRunResult a = RunSystemLoop(*plant, p, s, c);
  const SystemRunResult b = RunSystemLoop(*plant, p, s, c);
  s.seed = 8;
  const SystemRunResult d = RunSystemLoop(*plant, p, s, c);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  bool differ = false;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_EQ(a.rows[k].y_meas, b.rows[k].y_meas);
    EXPECT_EQ(a.rows[k].x, b.rows[k].x);
    EXPECT_EQ(a.rows[k].y, a.rows[k].x);
    if (a.rows[k].y_meas != d.rows[k].y_meas) differ = true;
  }
  EXPECT_TRUE(differ);
  // The noise has about the stated size.
  double sum2 = 0;
  for (const SystemRow& r : a.rows) sum2 += std::pow(r.y_meas(0) - r.y(0), 2);
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(a.rows.size())), 0.1, 0.03);
  // Without noise, the measurement is the output.
  s.noise.clear();
  const SystemRunResult clean = RunSystemLoop(*plant, p, s, c);
  for (const SystemRow& r : clean.rows) EXPECT_EQ(r.y_meas, r.y);
}

TEST(RunSystemLoop, SaturatesThenAddsTheDisturbance) {
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  s.disturbances = {{"u", SignalSchedule{{{0.0, 0.0}, {0.5, 0.5}}, false}}};
  // u = 100 asked, |u| ≤ 2: ẋ = 2 before 0.5 s, 2.5 after.
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0, 100.0);
  const SystemRunResult run =
      RunSystemLoop(*plant, EngineFirstOrderParameters(0.0, 1.0, 0.0, 2.0), s, c);
  ASSERT_EQ(run.rows.size(), 100u);
  EXPECT_EQ(run.rows[10].u(0), 2.0);  // logged: saturated, disturbance excluded
  EXPECT_EQ(run.rows[10].controller.u(0), 100.0);
  EXPECT_NEAR(run.rows[50].x(0), 1.0, 1e-12);
  EXPECT_NEAR(run.rows[60].x(0), 1.0 + 2.5 * 0.1, 1e-12);
  EXPECT_EQ(run.metrics.saturation_fraction, 1.0);
  EXPECT_EQ(run.metrics.peak_u, 2.0);
  EXPECT_NEAR(run.metrics.isci, 4.0 * 1.0, 1e-9);
}

TEST(RunSystemLoop, FailureStopsTheRunAsData) {
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0, 1.0);
  // ẋ = 1 from 0: |x| > 0.255 first at the sample t = 0.26.
  const SystemRunResult run =
      RunSystemLoop(*plant, EngineFirstOrderParameters(0.0, 1.0, 0.0, 10.0, 0.255), s, c);
  EXPECT_TRUE(run.metrics.failed);
  ASSERT_TRUE(run.metrics.failed_at.has_value());
  EXPECT_NEAR(*run.metrics.failed_at, 0.26, 1e-12);
  EXPECT_EQ(run.metrics.failure, "|x| > x_fail");
  EXPECT_EQ(run.rows.size(), 26u);
  EXPECT_EQ(run.metrics.samples, 26u);
  EXPECT_FALSE(run.metrics.diverged);
}

TEST(RunSystemLoop, DivergenceStopsTheRun) {
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short();
  ProportionalTestController nan_controller(Eigen::VectorXd::Zero(1), 0.0, 0.0, 0.2);
  const SystemRunResult a =
      RunSystemLoop(*plant, EngineFirstOrderParameters(), s, nan_controller);
  EXPECT_TRUE(a.metrics.diverged);
  EXPECT_NEAR(*a.metrics.diverged_at, 0.2, 1e-12);
  EXPECT_EQ(a.rows.size(), 20u);
  EXPECT_NE(a.metrics.divergence.find("the controller returned u = [nan]"),
            std::string::npos)
      << a.metrics.divergence;
  // A leak of −1e12 1/s: RK4 at dt = 1 ms overflows within the first sample.
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0, 1.0);
  SystemScenario s2 = Short();
  s2.initial = {{"x", 1.0}};
  const SystemRunResult b = RunSystemLoop(
      *plant, EngineFirstOrderParameters(-1e12, 1.0, 0.0, 10.0, 1e300), s2, c);
  EXPECT_TRUE(b.metrics.diverged);
  EXPECT_EQ(*b.metrics.diverged_at, 0.0);
  EXPECT_EQ(b.rows.size(), 1u);
  EXPECT_NE(b.metrics.divergence.find("not finite"), std::string::npos);
}

TEST(RunSystemLoop, RejectsBadInput) {
  const auto plant = MakeEngineFirstOrderPlant();
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0);
  EXPECT_THROW(RunSystemLoop(*plant, Eigen::VectorXd::Zero(2), Short(), c),
               std::invalid_argument);
  SystemScenario s = Short();
  s.ts = -1;
  EXPECT_THROW(RunSystemLoop(*plant, EngineFirstOrderParameters(), s, c),
               std::invalid_argument);
}

TEST(ComputeSystemMetrics, ByHandOnATinyCase) {
  // b = 0: x stays at its initial 0.5 while r = 1; u = 0.2 constant, u_eq = 0.
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short(0.1);
  s.initial = {{"x", 0.5}};
  s.references = {{"x", SignalSchedule{{{0.0, 1.0}}, false}}};
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 0.0, 0.2);
  const SystemRunResult run =
      RunSystemLoop(*plant, EngineFirstOrderParameters(0.0, 0.0, 0.0), s, c);
  const SystemMetrics& m = run.metrics;
  ASSERT_EQ(m.samples, 10u);
  ASSERT_EQ(m.outputs, std::vector<std::string>{"x"});
  EXPECT_NEAR(m.iae[0], 0.5 * 10 * 0.01, 1e-15);
  EXPECT_NEAR(m.ise[0], 0.25 * 10 * 0.01, 1e-15);
  EXPECT_EQ(m.mae[0], 0.5);
  // The scale of x is its initial offset 0.5: iae_total = 0.05 / 0.5.
  EXPECT_NEAR(m.iae_total, 0.1, 1e-14);
  EXPECT_NEAR(m.isci, 0.04 * 10 * 0.01, 1e-15);
  EXPECT_NEAR(m.peak_u, 0.2, 1e-15);
  EXPECT_EQ(m.saturation_fraction, 0.0);
  EXPECT_FALSE(m.failed);
  EXPECT_EQ(m.qp_steps, 0u);
  EXPECT_TRUE(m.settling_s.empty());
}

TEST(ComputeSystemMetrics, SettlingOfAStepAndTheScale) {
  // ẋ = u = 10 (r − x): e_{k+1} = 0.9 e_k exactly, so |e| ≤ 2 % from 38 samples on.
  const auto plant = MakeEngineFirstOrderPlant();
  SystemScenario s = Short(2.0);
  s.references = {{"x", SignalSchedule{{{0.0, 0.0}, {1.0, 0.5}}, false}}};
  ProportionalTestController c(Eigen::VectorXd::Zero(1), 10.0);
  const SystemRunResult run = RunSystemLoop(*plant, EngineFirstOrderParameters(), s, c);
  const SystemMetrics& m = run.metrics;
  ASSERT_EQ(m.settling_s.size(), 1u);
  EXPECT_EQ(m.settling_s[0].first, "x@1");
  ASSERT_TRUE(m.settling_s[0].second.has_value());
  EXPECT_NEAR(*m.settling_s[0].second, 0.38, 1e-12);
  // IAE = 0.5 Σ 0.9^k Ts = 0.5 · 0.01 · (1 − 0.9^100) / 0.1; iae_total divides by 0.5.
  const double iae = 0.5 * 0.01 * (1.0 - std::pow(0.9, 100)) / 0.1;
  EXPECT_NEAR(m.iae[0], iae, 1e-9);
  EXPECT_NEAR(m.iae_total, iae / 0.5, 1e-9);
  EXPECT_EQ(m.mae[0], 0.5);
}

}  // namespace
}  // namespace ampc
