#include "ampc/models/plant_simulator.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "support/model_test_util.h"

namespace ampc {
namespace {

using Vec = ModelVector<double>;

JointState Initial(double theta0_deg = -10.0) {
  JointState j;
  j.q = Eigen::VectorXd::Zero(5);
  j.qd = Eigen::VectorXd::Zero(5);
  j.q << 0.0, theta0_deg * kDeg, 10 * kDeg, 10 * kDeg, 10 * kDeg;
  return j;
}

TEST(PlantSimulatorTest, AdvancesOneSampleUnderHeldSaturatedTorque) {
  const PlantParameters p;
  SimulatorSettings s;
  s.plant = PlantFidelity::kRigid;
  PlantSimulator sim(p, s, Initial());
  EXPECT_DOUBLE_EQ(sim.Saturate(100.0), 15.0);
  EXPECT_DOUBLE_EQ(sim.Saturate(-100.0), -15.0);
  EXPECT_DOUBLE_EQ(sim.Saturate(3.0), 3.0);
  sim.Step(100.0);
  EXPECT_NEAR(sim.time(), 0.01, 1e-15);
  EXPECT_EQ(sim.steps(), 10);
  // The same sample by hand: 10 RK4 steps of 1 ms under u = τ_max.
  Vec x = RigidModel::FromJoints(Initial(), p);
  const auto f = [&p](double t, const Vec& y) {
    return RigidModel::Derivative<double>(t, y, 15.0, p);
  };
  IntegrateRk4(f, 0.0, 0.01, &x, 1e-3);
  EXPECT_LT((sim.state() - x).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(PlantSimulatorTest, SplitsIntegrationExactlyAtPayloadEvents) {
  const PlantParameters p;
  SimulatorSettings s;
  const HeldSchedule schedule{{{0.0, 0.0}, {0.0155, 0.2}}};
  PlantSimulator sim(p, s, Initial(), schedule);
  sim.Step(1.0);
  EXPECT_DOUBLE_EQ(sim.Sample().payload, 0.0);
  sim.Step(1.0);
  EXPECT_DOUBLE_EQ(sim.Sample().payload, 0.2);
  // By hand: 0 → 0.01 → 0.0155 with m_p = 0, then 0.0155 → 0.02 with m_p = 0.2.
  PlantParameters q = p;
  const auto f = [&q](double t, const Vec& y) {
    return FullModel::Derivative<double>(t, y, 1.0, q);
  };
  Vec x = FullModel::FromJoints(Initial(), p);
  IntegrateRk4(f, 0.0, 0.01, &x, 1e-3);
  IntegrateRk4(f, 0.01, 0.0155, &x, 1e-3);
  q.payload = 0.2;
  IntegrateRk4(f, 0.0155, 0.02, &x, 1e-3);
  EXPECT_LT((sim.state() - x).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_DOUBLE_EQ(schedule.At(0.0155), 0.2);
  const HeldSchedule paper{{{0.0, 0.0}, {100.0, 0.2}}};
  EXPECT_DOUBLE_EQ(paper.At(-1.0), 0.0);
  EXPECT_DOUBLE_EQ(paper.At(99.99), 0.0);
  EXPECT_DOUBLE_EQ(paper.At(100.0), 0.2);
}

TEST(PlantSimulatorTest, AdaptiveAndFixedStepSimulatorsAgree) {
  const PlantParameters p;
  SimulatorSettings s;
  PlantSimulator rk4(p, s, Initial());
  s.integrator = IntegratorKind::kRk45;
  s.dopri = Dopri5Settings::Reference();
  PlantSimulator rk45(p, s, Initial(), HeldSchedule{{{0.0, 0.0}, {0.205, 0.2}}});
  PlantSimulator rk4e(p, SimulatorSettings{}, Initial(),
                      HeldSchedule{{{0.0, 0.0}, {0.205, 0.2}}});
  for (int k = 0; k < 40; ++k) {
    rk45.Step(2.0);
    rk4e.Step(2.0);
  }
  EXPECT_LT(std::abs(rk45.state()(1) - rk4e.state()(1)), 1e-6);
}

TEST(PlantSimulatorTest, NoiseIsSeededAndHasTheSpecSpread) {
  const PlantParameters p;
  SimulatorSettings s;
  s.noise.seed = 42;
  PlantSimulator a(p, s, Initial()), b(p, s, Initial());
  s.noise.seed = 43;
  PlantSimulator c(p, s, Initial());
  const double theta = a.Sample().theta_cog;
  double sx = 0, sxx = 0, st = 0, stt = 0, sxt = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const PlantMeasurement ma = a.Measure();
    const PlantMeasurement mb = b.Measure();
    EXPECT_EQ(ma.x, mb.x);
    EXPECT_EQ(ma.theta_cog, mb.theta_cog);
    const double ex = ma.x / 1e-4;
    const double et = (ma.theta_cog - theta) / 1e-3;
    sx += ex;
    sxx += ex * ex;
    st += et;
    stt += et * et;
    sxt += ex * et;
  }
  EXPECT_NE(c.Measure().x, PlantSimulator(p, SimulatorSettings{}, Initial()).Measure().x);
  // Standard normal after scaling: mean within 4σ/√n, variance within 5 %.
  EXPECT_LT(std::abs(sx / n), 4.0 / std::sqrt(n));
  EXPECT_LT(std::abs(st / n), 4.0 / std::sqrt(n));
  EXPECT_NEAR(sxx / n, 1.0, 0.05);
  EXPECT_NEAR(stt / n, 1.0, 0.05);
  EXPECT_LT(std::abs(sxt / n), 4.0 / std::sqrt(n));  // Independent channels.
}

TEST(PlantSimulatorTest, NoiseStreamIsTheDocumentedBoxMuller) {
  SimulatorSettings s;
  s.noise.seed = 9;
  PlantSimulator sim(PlantParameters{}, s, Initial());
  std::mt19937_64 rng(9);
  const std::uint64_t a = rng(), b = rng();
  const double u1 = (static_cast<double>(a >> 11) + 1.0) / 9007199254740992.0;
  const double u2 = static_cast<double>(b >> 11) / 9007199254740992.0;
  const double r = std::sqrt(-2.0 * std::log(u1));
  const PlantMeasurement m = sim.Measure();
  EXPECT_DOUBLE_EQ(m.x, 1e-4 * r * std::cos(2 * M_PI * u2));
}

TEST(PlantSimulatorTest, DetectsTheFall) {
  SimulatorSettings s;
  s.plant = PlantFidelity::kPendulum;
  PlantSimulator sim(PlantParameters{}, s, Initial());
  int k = 0;
  while (!sim.fallen() && k < 500) {
    sim.Step(0.0);
    ++k;
  }
  ASSERT_TRUE(sim.fallen());
  EXPECT_GT(std::abs(sim.Sample().theta_cog), 60 * kDeg);
  EXPECT_NEAR(sim.fell_at(), sim.time(), 0.0);
  EXPECT_THROW(sim.Step(0.0), std::logic_error);
  // One sample earlier it was still standing (within 60°).
  EXPECT_GT(k, 10);
}

TEST(PlantSimulatorTest, LockedJointsAreReportedAtTheirSetPoints) {
  SimulatorSettings s;
  s.plant = PlantFidelity::kRigid;
  PlantSimulator sim(PlantParameters{}, s, Initial());
  sim.Step(0.0);
  const PlantSample sample = sim.Sample();
  EXPECT_DOUBLE_EQ(sample.joints.q(3), 10 * kDeg);
  EXPECT_DOUBLE_EQ(sample.joints.qd(3), 0.0);
  EXPECT_NE(sample.joints.qd(1), 0.0);
}

TEST(PlantSimulatorTest, RejectsBadSettings) {
  SimulatorSettings s;
  s.dt = 0.02;
  EXPECT_THROW(PlantSimulator(PlantParameters{}, s, Initial()), std::invalid_argument);
  s = SimulatorSettings{};
  s.noise.sigma_x = -1.0;
  EXPECT_THROW(PlantSimulator(PlantParameters{}, s, Initial()), std::invalid_argument);
  EXPECT_THROW(PlantSimulator(PlantParameters{}, SimulatorSettings{}, Initial(),
                              HeldSchedule{{{0.0, 0.0}, {1.0, 0.1}, {0.5, 0.2}}}),
               std::invalid_argument);
  EXPECT_EQ(ParseIntegratorKind("rk45"), IntegratorKind::kRk45);
  EXPECT_THROW(ParseIntegratorKind("euler"), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
