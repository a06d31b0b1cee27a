#include "ampc/models/robot_models.h"

#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "support/model_test_util.h"

#include "ampc/models/integrators.h"

namespace ampc {
namespace {

using Vec = ModelVector<double>;

// The spec's initial state in full coordinates.
JointState InitialJoints() {
  JointState j;
  j.q = Eigen::VectorXd::Zero(5);
  j.qd = Eigen::VectorXd::Zero(5);
  j.q << 0.0, -10 * kDeg, 10 * kDeg, 10 * kDeg, 10 * kDeg;
  return j;
}

PlantParameters Conservative() {
  PlantParameters p;
  p.servo_kp = {0, 0, 0};
  p.servo_kd = {0, 0, 0};
  return p;
}

template <typename Model>
Vec Simulate(const PlantParameters& p, Vec x, double duration, double u = 0.0,
             Dopri5Settings s = Dopri5Settings::Reference()) {
  const auto f = [&p, u](double t, const Vec& y) {
    return Model::template Derivative<double>(t, y, u, p);
  };
  Dopri5Integrator<Vec> integrator(s);
  integrator.Integrate(f, 0.0, duration, &x);
  return x;
}

// docs/plant.md "Checks": no servo, no friction, no torque → energy conserved.
TEST(RobotModelsTest, FullModelConservesEnergy) {
  for (double payload : {0.0, 0.2}) {
    PlantParameters p = Conservative();
    p.payload = payload;
    Vec x = FullModel::FromJoints(InitialJoints(), p);
    x(6) = 0.3;  // Some initial motion on θ₀ and an arm joint as well.
    x(8) = -1.0;
    const double e0 = FullModel::Energy(x, p);
    const Vec x1 = Simulate<FullModel>(p, x, 1.0);
    EXPECT_GT(std::abs(x1(1) - x(1)), 0.5);  // It really moved (fell).
    const double drift = std::abs(FullModel::Energy(x1, p) - e0) / std::abs(e0);
    EXPECT_LT(drift, 1e-8);
    RecordProperty(payload > 0 ? "drift_payload" : "drift",
                   ::testing::PrintToString(drift));
  }
}

TEST(RobotModelsTest, FullModelConservesEnergyWithUndampedServoSprings) {
  PlantParameters p = Conservative();
  p.servo_kp = {140, 30, 2};
  Vec x = FullModel::FromJoints(InitialJoints(), p);
  const double e0 = FullModel::Energy(x, p);
  const Vec x1 = Simulate<FullModel>(p, x, 1.0);
  EXPECT_LT(std::abs(FullModel::Energy(x1, p) - e0) / std::abs(e0), 1e-8);
}

TEST(RobotModelsTest, FrictionAndDampingDissipate) {
  PlantParameters p;
  p.friction_x = 2.0;
  p.friction_theta0 = 0.5;
  Vec x = FullModel::FromJoints(InitialJoints(), p);
  x(5) = 1.0;
  const double e0 = FullModel::Energy(x, p);
  const Vec x1 = Simulate<FullModel>(p, x, 0.3);
  EXPECT_LT(FullModel::Energy(x1, p), e0);
}

TEST(RobotModelsTest, RigidAndPendulumConserveEnergy) {
  const PlantParameters p = Conservative();
  Vec x = RigidModel::FromJoints(InitialJoints(), p);
  x(2) = 0.2;
  const double e0 = RigidModel::Energy(x, p);
  EXPECT_LT(std::abs(RigidModel::Energy(Simulate<RigidModel>(p, x, 1.0), p) - e0) /
                std::abs(e0),
            1e-8);
  Vec y = PendulumModel::FromJoints(InitialJoints(), p);
  const double e1 = PendulumModel::Energy(y, p);
  EXPECT_LT(std::abs(PendulumModel::Energy(Simulate<PendulumModel>(p, y, 1.0), p) - e1) /
                std::abs(e1),
            1e-8);
}

// The rigid model is the full model under the constraint θ̈_arm = 0, θ̇_arm = 0 at the
// posture: with q = (x, θ₀, θ_set), the first two rows of M q̈ + h = Q with q̈_arm = 0
// determine (ẍ, θ̈₀). Checked exactly at random states and torques.
TEST(RobotModelsTest, RigidModelIsTheFullModelWithTheArmLocked) {
  PlantParameters p;
  p.payload = 0.2;
  p.friction_x = 0.3;
  p.friction_theta0 = 0.1;
  const ChainConstants c = MakeChainConstants(p);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  for (int trial = 0; trial < 10; ++trial) {
    Vec xr(4);
    xr << d(rng), d(rng), d(rng), d(rng);
    const double u = 5.0 * d(rng);
    JointState j = RigidModel::ToJoints(xr, p);
    ChainMatrix<double> M;
    ChainVector<double> h;
    ComputeChainDynamics<double>(c, ChainVector<double>(j.q), ChainVector<double>(j.qd),
                                 &M, &h);
    Eigen::Vector2d rhs(u / p.wheel_radius - p.friction_x * xr(2) - h(0),
                        -p.friction_theta0 * xr(3) - h(1));
    const Eigen::Vector2d acc = M.topLeftCorner(2, 2).inverse() * rhs;
    const Vec f = RigidModel::Derivative<double>(0.0, xr, u, p);
    EXPECT_NEAR(f(2), acc(0), 1e-12);
    EXPECT_NEAR(f(3), acc(1), 1e-12);
  }
}

// The same by simulation: the full model with ever stiffer (critically damped) servos
// converges to the rigid model.
TEST(RobotModelsTest, StiffServosConvergeToTheRigidModel) {
  const PlantParameters rigid_p;
  const Vec xr = Simulate<RigidModel>(
      rigid_p, RigidModel::FromJoints(InitialJoints(), rigid_p), 0.5, 1.0);
  double previous = 1.0;
  for (double stiffness : {1e2, 1e4}) {
    PlantParameters p;
    for (int i = 0; i < 3; ++i) {
      p.servo_kp[i] *= stiffness;
      p.servo_kd[i] *= std::sqrt(stiffness);
    }
    Dopri5Settings s;
    s.rel_tol = 1e-10;
    s.abs_tol = 1e-12;
    const Vec xf =
        Simulate<FullModel>(p, FullModel::FromJoints(InitialJoints(), p), 0.5, 1.0, s);
    const double error = std::abs(xf(1) - xr(1)) + std::abs(xf(0) - xr(0));
    EXPECT_LT(error, previous / 20.0) << "stiffness " << stiffness;
    RecordProperty("error_x" + std::to_string(static_cast<int>(stiffness)),
                   ::testing::PrintToString(error));
    previous = error;
  }
  EXPECT_LT(previous, 2e-4);
}

// Pendulum = rigid body with I_cog = 0 (and b₀ = 0), in θ_cog = θ₀ + β.
TEST(RobotModelsTest, PendulumIsTheRigidBodyWithoutInertia) {
  PlantParameters p;
  p.payload = 0.2;
  p.friction_x = 0.4;
  RigidBody point = LockedArmBody(p);
  const double beta = point.offset;
  point.inertia_cog = 0.0;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    Vec xp(4);
    xp << d(rng), d(rng), d(rng), d(rng);
    Vec xr = xp;
    xr(1) = xp(1) - beta;
    const double u = 10.0 * d(rng);
    const Vec fr = RigidBodyDerivative<double>(point, xr, u, p, 0.0);
    const Vec fp = PendulumModel::Derivative<double>(0.0, xp, u, p);
    EXPECT_LT((fr - fp).cwiseAbs().maxCoeff(), 1e-13);
  }
  // And the pendulum equations of docs/plant.md by hand at one state.
  const double m = 3.0, l = LockedArmBody(p).length, me = 19.0, g = 9.81;
  Vec x(4);
  x << 0.0, 0.1, 0.2, -0.3;
  const double u = 2.0;
  const Vec f = PendulumModel::Derivative<double>(0.0, x, u, p);
  EXPECT_NEAR(
      (me + m) * f(2) + m * l * std::cos(0.1) * f(3) - m * l * std::sin(0.1) * 0.09,
      u / 0.15 - 0.4 * 0.2, 1e-12);
  EXPECT_NEAR(m * l * std::cos(0.1) * f(2) + m * l * l * f(3) - m * g * l * std::sin(0.1),
              0.0, 1e-12);
}

TEST(RobotModelsTest, LockedBodyHasTheSpecInertia) {
  const RigidBody b = LockedArmBody(PlantParameters{});
  EXPECT_NEAR(b.mass, 2.8, 1e-12);
  EXPECT_NEAR(b.inertia_cog, 0.09980, 1e-5);
  EXPECT_NEAR(b.offset, -4.5178 * kDeg + 10 * kDeg, 1e-5);
}

TEST(RobotModelsTest, JointConversionsRoundTrip) {
  const PlantParameters p;
  const JointState j = InitialJoints();
  EXPECT_EQ(FullModel::ToJoints(FullModel::FromJoints(j, p), p).q, j.q);
  const JointState r = RigidModel::ToJoints(RigidModel::FromJoints(j, p), p);
  EXPECT_LT((r.q - j.q).cwiseAbs().maxCoeff(), 1e-15);
  const Vec xp = PendulumModel::FromJoints(j, p);
  EXPECT_NEAR(xp(1), -4.5178 * kDeg, 1e-5);
  EXPECT_LT((PendulumModel::ToJoints(xp, p).q - j.q).cwiseAbs().maxCoeff(), 1e-14);
  JointState bad = j;
  bad.q.resize(3);
  EXPECT_THROW(FullModel::FromJoints(bad, p), std::invalid_argument);
  EXPECT_EQ(ParsePlantFidelity("rigid"), PlantFidelity::kRigid);
  EXPECT_STREQ(ToString(PlantFidelity::kPendulum), "pendulum");
  EXPECT_THROW(ParsePlantFidelity("cart"), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
