// Computation charged as delay in the closed loop (`simulation: {compute: ...}`): none is
// the loop as before, model with 0 is none, a delay of k integrator steps switches the
// plant's torque at t + k·dt, a late move holds the previous torque and counts a miss,
// and the section's table and its errors.

#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {
namespace {
namespace compute_charge {  // its own names in the unity build of the test program

// A deterministic feedback on the measurements (a stiff PD on θ_cog and x); it changes
// its torque every sample, so a delayed move shows in the plant. `sleep` makes each
// step take at least that long (for the measured mode).
class TestCascade final : public CascadeController {
 public:
  explicit TestCascade(std::string name = "test_compute",
                       std::chrono::microseconds sleep = {})
      : name_(std::move(name)), sleep_(sleep) {}
  std::string_view name() const override { return name_; }
  CascadeOutput Step(const CascadeMeasurement& m) override {
    if (sleep_.count() > 0) std::this_thread::sleep_for(sleep_);
    CascadeOutput out;
    out.torque = 40.0 * m.theta + 2.0 * (m.x - m.x_ref) + 0.1 * static_cast<double>(k_++);
    return out;
  }
  void Reset() override { k_ = 0; }

 private:
  std::string name_;
  std::chrono::microseconds sleep_;
  int k_ = 0;
};

Scenario ShortScenario() {
  Scenario s;
  s.duration = 0.2;
  s.plant = "rigid";
  s.reference = HeldSchedule{{{0, 0}, {0.05, 0.1}}};
  s.payload = HeldSchedule{{{0, 0}, {0.125, 0.1}}};  // a change inside a sample
  return s;
}

PlantIntegration Model(double seconds) {
  PlantIntegration i;
  i.compute.mode = ComputeMode::kModel;
  i.compute.times["default"] = seconds;
  return i;
}

void ExpectSameRows(const ClosedLoopResult& a, const ClosedLoopResult& b) {
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    EXPECT_EQ(a.rows[k].q, b.rows[k].q) << "row " << k;
    EXPECT_EQ(a.rows[k].qd, b.rows[k].qd) << "row " << k;
    EXPECT_EQ(a.rows[k].u, b.rows[k].u) << "row " << k;
    EXPECT_EQ(a.rows[k].x_meas, b.rows[k].x_meas) << "row " << k;
  }
}

// The loop as it was before computation could be charged: each move applied at once.
std::vector<ClosedLoopRow> UnchargedLoop(const Scenario& scenario) {
  PlantParameters p;
  p.torque_limit = scenario.torque_limit;
  SimulatorSettings settings;
  settings.plant = PlantFidelity::kRigid;
  settings.ts = scenario.ts;
  settings.noise = scenario.noise;
  JointState initial;
  initial.q = Eigen::VectorXd::Zero(p.num_coordinates());
  initial.qd = Eigen::VectorXd::Zero(p.num_coordinates());
  for (int i = 0; i < p.num_links(); ++i) {
    initial.q(1 + i) =
        scenario.initial_deg[static_cast<std::size_t>(i)] * std::numbers::pi / 180.0;
  }
  PlantSimulator sim(p, settings, initial, scenario.payload);
  TestCascade c;
  std::vector<ClosedLoopRow> rows;
  for (std::size_t k = 0; k < scenario.samples(); ++k) {
    const double t = static_cast<double>(k) * scenario.ts;
    const PlantSample s = sim.Sample();
    const PlantMeasurement m = sim.Measure();
    CascadeMeasurement cm;
    cm.t = t;
    cm.x_ref = scenario.reference.At(t + 1e-9 * scenario.ts);
    cm.x = m.x;
    cm.theta = m.theta_cog;
    ClosedLoopRow row;
    row.controller = c.Step(cm);
    row.q = s.joints.q;
    row.qd = s.joints.qd;
    row.u = sim.Saturate(row.controller.torque);
    row.x_meas = m.x;
    rows.push_back(row);
    sim.Step(row.controller.torque);
  }
  return rows;
}

TEST(ComputeChargeTest, NoneIsTheLoopAsBefore) {
  const Scenario s = ShortScenario();
  TestCascade c;
  const ClosedLoopResult r = RunClosedLoop(PlantParameters(), s, c);
  const std::vector<ClosedLoopRow> before = UnchargedLoop(s);
  ASSERT_EQ(r.rows.size(), before.size());
  for (std::size_t k = 0; k < before.size(); ++k) {
    EXPECT_EQ(r.rows[k].q, before[k].q) << "row " << k;
    EXPECT_EQ(r.rows[k].qd, before[k].qd) << "row " << k;
    EXPECT_EQ(r.rows[k].u, before[k].u) << "row " << k;
    EXPECT_EQ(r.rows[k].compute_s, 0.0);
    EXPECT_EQ(r.rows[k].delay_s, 0.0);
  }
  EXPECT_FALSE(r.metrics.compute_charged);
  EXPECT_EQ(r.metrics.deadline_misses, 0u);
}

TEST(ComputeChargeTest, ModelWithZeroTimeIsNone) {
  const Scenario s = ShortScenario();
  TestCascade a, b;
  const ClosedLoopResult none = RunClosedLoop(PlantParameters(), s, a);
  const ClosedLoopResult zero = RunClosedLoop(PlantParameters(), s, b, Model(0.0));
  ExpectSameRows(none, zero);
  EXPECT_TRUE(zero.metrics.compute_charged);
  EXPECT_EQ(zero.metrics.deadline_misses, 0u);
  EXPECT_EQ(zero.metrics.delay_max_us, 0.0);
}

// A model time of 3.5 ms is charged as 4 RK4 steps of 1 ms: over each sample the plant
// holds the previous torque for 4 ms and the new one for 6 ms, as a simulator stepped
// at Ts = dt by hand.
TEST(ComputeChargeTest, ModelDelaySwitchesTheTorqueOnTheGrid) {
  const Scenario s = ShortScenario();
  TestCascade c;
  const ClosedLoopResult r = RunClosedLoop(PlantParameters(), s, c, Model(3.5e-3));
  ASSERT_EQ(r.rows.size(), s.samples());
  EXPECT_EQ(r.metrics.deadline_misses, 0u);
  EXPECT_NEAR(r.metrics.compute_max_us, 3500.0, 1e-9);
  EXPECT_NEAR(r.metrics.delay_median_us, 4000.0, 1e-6);

  PlantParameters p;
  p.torque_limit = s.torque_limit;
  SimulatorSettings fine;
  fine.plant = PlantFidelity::kRigid;
  fine.ts = 1e-3;
  fine.dt = 1e-3;
  fine.noise = s.noise;
  JointState initial;
  initial.q = r.rows[0].q;
  initial.qd = r.rows[0].qd;
  PlantSimulator sim(p, fine, initial, s.payload);
  double applied = 0.0;
  for (std::size_t k = 0; k < r.rows.size(); ++k) {
    const ClosedLoopRow& row = r.rows[k];
    EXPECT_EQ(row.u, applied) << "row " << k << ": u is the torque at the sample start";
    EXPECT_NEAR(row.delay_s, 4e-3, 1e-15);
    const Eigen::VectorXd q = sim.Sample().joints.q;
    EXPECT_LT((q - row.q).cwiseAbs().maxCoeff(), 1e-12) << "row " << k;
    for (int i = 0; i < 10; ++i) sim.Step(i < 4 ? applied : row.controller.torque);
    applied = sim.Saturate(row.controller.torque);
  }
}

// rk45 takes the same grid: the move lands at t + 4 ms, and a 0 time is none.
TEST(ComputeChargeTest, Rk45ChargesOnTheSameGrid) {
  const Scenario s = ShortScenario();
  PlantIntegration none;
  none.integrator = IntegratorKind::kRk45;
  PlantIntegration zero = Model(0.0), late = Model(3.5e-3);
  zero.integrator = late.integrator = IntegratorKind::kRk45;
  TestCascade a, b, c;
  const ClosedLoopResult rn = RunClosedLoop(PlantParameters(), s, a, none);
  ExpectSameRows(rn, RunClosedLoop(PlantParameters(), s, b, zero));
  const ClosedLoopResult rl = RunClosedLoop(PlantParameters(), s, c, late);
  EXPECT_NEAR(rl.rows[3].delay_s, 4e-3, 1e-15);
  EXPECT_NE(rl.rows[3].q, rn.rows[3].q);
}

// A step that takes the whole sample or more: every move is dropped, the plant holds
// the torque it had (none at the start), and every sample is a deadline miss.
TEST(ComputeChargeTest, LateMovesHoldThePreviousTorqueAndCountMisses) {
  const Scenario s = ShortScenario();
  for (double late : {1e-2, 2.5e-2}) {
    TestCascade c;
    const ClosedLoopResult r = RunClosedLoop(PlantParameters(), s, c, Model(late));
    EXPECT_EQ(r.metrics.deadline_misses, r.rows.size()) << late;
    EXPECT_EQ(r.metrics.delay_max_us, 0.0);
    for (const ClosedLoopRow& row : r.rows) {
      EXPECT_EQ(row.u, 0.0);
      EXPECT_TRUE(std::isnan(row.delay_s));
    }
  }
  // Just under a sample: 9.5 ms is charged as 10 steps = Ts, late too; 8.9 ms is 9.
  TestCascade a, b;
  EXPECT_EQ(RunClosedLoop(PlantParameters(), s, a, Model(9.5e-3)).metrics.deadline_misses,
            s.samples());
  EXPECT_EQ(RunClosedLoop(PlantParameters(), s, b, Model(8.9e-3)).metrics.deadline_misses,
            0u);
}

// Measured: a controller that sleeps 12 ms per step misses every deadline.
TEST(ComputeChargeTest, MeasuredSlowStepsMissTheirDeadline) {
  Scenario s = ShortScenario();
  s.duration = 0.05;
  TestCascade c("test_compute", std::chrono::microseconds(12000));
  PlantIntegration i;
  i.compute.mode = ComputeMode::kMeasured;
  const ClosedLoopResult r = RunClosedLoop(PlantParameters(), s, c, i);
  EXPECT_EQ(r.metrics.deadline_misses, s.samples());
  EXPECT_GE(r.metrics.compute_median_us, 12000.0);
  EXPECT_GE(r.metrics.step_wall_median_us, 12000.0);
  for (const ClosedLoopRow& row : r.rows) EXPECT_EQ(row.u, 0.0);
}

TEST(ComputeChargeTest, SimulatorSwitchAtTheEndsIsAPlainStep) {
  PlantParameters p;
  SimulatorSettings settings;
  settings.plant = PlantFidelity::kRigid;
  JointState initial;
  initial.q = Eigen::VectorXd::Zero(p.num_coordinates());
  initial.qd = Eigen::VectorXd::Zero(p.num_coordinates());
  initial.q(1) = 0.1;
  PlantSimulator a(p, settings, initial), b(p, settings, initial),
      c(p, settings, initial), d(p, settings, initial);
  a.Step(1.0);
  b.Step(-2.0, 0.0, 1.0);
  EXPECT_EQ(a.state(), b.state());
  c.Step(-2.0);
  d.Step(-2.0, settings.ts, 1.0);
  EXPECT_EQ(c.state(), d.state());
  EXPECT_NE(a.state(), c.state());
}

TEST(ComputeChargeTest, TableLookup) {
  ComputeSettings c;
  c.mode = ComputeMode::kModel;
  c.times = {{"default", 1e-4}, {"nmpc_lqg", 0.015}};
  EXPECT_EQ(c.TimeOf("nmpc_lqg"), 0.015);
  EXPECT_EQ(c.TimeOf("pid_pid"), 1e-4);
  c.times.erase("default");
  EXPECT_THROW(c.TimeOf("pid_pid"), std::invalid_argument);
  // The loop refuses a controller without a time.
  PlantIntegration i;
  i.compute = c;
  TestCascade t;
  EXPECT_THROW(RunClosedLoop(PlantParameters(), ShortScenario(), t, i),
               std::invalid_argument);
}

TEST(ComputeChargeTest, ParsesTheSection) {
  const StudyConfig table = ParseStudyConfig(
      "simulation: {compute: model, compute_time: {default: 1.0e-4, nmpc_lqg: 0.015, "
      "ampc_lqg: 5.0e-6}}\n",
      "t.yaml");
  EXPECT_EQ(table.integration.compute.mode, ComputeMode::kModel);
  EXPECT_EQ(table.integration.compute.TimeOf("ampc_lqg"), 5e-6);
  EXPECT_EQ(table.integration.compute.TimeOf("mpc_lqg"), 1e-4);
  const StudyConfig one =
      ParseStudyConfig("simulation: {compute: model, compute_time: 2.0e-3}\n", "t.yaml");
  EXPECT_EQ(one.integration.compute.TimeOf("pid_pid"), 2e-3);
  EXPECT_EQ(ParseStudyConfig("simulation: {compute: measured}\n", "t.yaml")
                .integration.compute.mode,
            ComputeMode::kMeasured);
  EXPECT_EQ(ParseStudyConfig("", "t.yaml").integration.compute.mode, ComputeMode::kNone);
  // The whole configuration reads back equal.
  for (const StudyConfig& c : {table, one}) {
    EXPECT_EQ(ParseStudyConfig(StudyConfigYaml(c), "again.yaml"), c);
  }
}

TEST(ComputeChargeTest, BadSectionsAreInputErrors) {
  const struct {
    const char* yaml;
    const char* field;
  } cases[] = {
      {"simulation: {compute: bogus}", "simulation.compute"},
      {"simulation: {compute_time: 1e-3}", "simulation.compute_time"},
      {"simulation: {compute: measured, compute_time: 1e-3}", "simulation.compute_time"},
      {"simulation: {compute: model, compute_time: -1e-3}", "simulation.compute_time"},
      {"simulation: {compute: model, compute_time: .nan}", "simulation.compute_time"},
      {"simulation: {compute: model, compute_time: fast}", "simulation.compute_time"},
      {"simulation: {compute: model, compute_time: {default: 1e-3, nope: 1}}",
       "simulation.compute_time.nope"},
      {"simulation: {compute: model, compute_time: {pid_pid: -1}}",
       "simulation.compute_time.pid_pid"},
      {"simulation: {compute: model}", "simulation.compute_time"},
      {"simulation: {compute: model, compute_time: {pid_pid: 1e-3}}",
       "simulation.compute_time"},
  };
  for (const auto& c : cases) {
    try {
      ParseStudyConfig(std::string(c.yaml) + "\n", "bad.yaml");
      ADD_FAILURE() << c.yaml << " was read";
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), c.field) << c.yaml << ": " << e.what();
    }
  }
  // The missing controller is named.
  try {
    ParseStudyConfig(
        "simulation: {compute: model, compute_time: {pid_pid: 1e-3}}\n"
        "controllers: [pid_pid, lqg_lqg]\n",
        "bad.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lqg_lqg"), std::string::npos) << e.what();
  }
}

}  // namespace compute_charge
}  // namespace
}  // namespace ampc
