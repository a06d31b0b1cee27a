#include "ampc/models/robot_linearization.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "ampc/core/systems/linearize.h"

namespace ampc {
namespace {

template <typename Model>
void CheckAgainstFiniteDifferences(PlantFidelity plant, double payload) {
  PlantParameters p;
  p.payload = payload;
  const RobotLinearization lin = LinearizeUpright(plant, p);
  // A true equilibrium with θ_cog = 0.
  const ModelVector<double> x = lin.x_op;
  EXPECT_LT(Model::template Derivative<double>(0.0, x, 0.0, p).cwiseAbs().maxCoeff(),
            1e-12);
  EXPECT_NEAR(Model::template ThetaCog<double>(x, p), 0.0, 1e-13);
  const Linearization fd =
      LinearizeFiniteDifference(ModelFunction<Model>{&p}, lin.x_op, lin.u_op);
  Linearization ad{lin.continuous.A, lin.continuous.B, fd.f0};
  EXPECT_LT(MaxJacobianDifference(ad, fd), 1e-6) << ToString(plant) << " " << payload;
  ::testing::Test::RecordProperty(
      std::string("fd_difference_") + ToString(plant),
      ::testing::PrintToString(MaxJacobianDifference(ad, fd)));
  const Linearization fdy =
      LinearizeFiniteDifference(ModelOutput<Model>{&p}, lin.x_op, lin.u_op);
  EXPECT_LT((lin.continuous.C - fdy.A).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(lin.continuous.D.norm(), 0.0);
  EXPECT_NEAR(lin.discrete.ts, 0.01, 0.0);
  // Upright is open-loop unstable: a continuous pole in the right half plane.
  EXPECT_GT(lin.continuous.A.eigenvalues().real().maxCoeff(), 1.0);
}

TEST(RobotLinearizationTest, FullMatchesFiniteDifferences) {
  CheckAgainstFiniteDifferences<FullModel>(PlantFidelity::kFull, 0.0);
  CheckAgainstFiniteDifferences<FullModel>(PlantFidelity::kFull, 0.2);
}

TEST(RobotLinearizationTest, RigidMatchesFiniteDifferences) {
  CheckAgainstFiniteDifferences<RigidModel>(PlantFidelity::kRigid, 0.0);
  CheckAgainstFiniteDifferences<RigidModel>(PlantFidelity::kRigid, 0.1);
}

TEST(RobotLinearizationTest, PendulumMatchesFiniteDifferencesAndClosedForm) {
  CheckAgainstFiniteDifferences<PendulumModel>(PlantFidelity::kPendulum, 0.0);
  // At θ = 0: [a b; b c] (ẍ, θ̈) = (u/R, m g l θ), a = M_e + m, b = m l, c = m l².
  const PlantParameters p;
  const RobotLinearization lin = LinearizeUpright(PlantFidelity::kPendulum, p);
  const double m = 2.8, l = 0.24431363985362947, g = 9.81, a = 19.0 + m, b = m * l,
               c = m * l * l, det = a * c - b * b;
  EXPECT_NEAR(lin.continuous.A(2, 1), -b * m * g * l / det, 1e-9);
  EXPECT_NEAR(lin.continuous.A(3, 1), a * m * g * l / det, 1e-9);
  EXPECT_NEAR(lin.continuous.B(2, 0), c / 0.15 / det, 1e-9);
  EXPECT_NEAR(lin.continuous.B(3, 0), -b / 0.15 / det, 1e-9);
  EXPECT_NEAR(lin.continuous.C(1, 1), 1.0, 0.0);
}

TEST(RobotLinearizationTest, FullEquilibriumDeflectsTheServosUnderGravity) {
  const PlantParameters p;
  const UprightEquilibrium eq = FindUprightEquilibrium(PlantFidelity::kFull, p);
  EXPECT_GT(eq.iterations, 0);
  EXPECT_LT(eq.residual, 1e-12);
  // Joint 1 carries the most load: it sags a little below its 10° set point.
  const double deflection = eq.joints.q(2) - p.arm_setpoint[0];
  EXPECT_GT(std::abs(deflection), 1e-4);
  EXPECT_LT(std::abs(deflection), 0.05);
  const RigidBody body = LockedArmBody(p);
  EXPECT_NEAR(FindUprightEquilibrium(PlantFidelity::kRigid, p).x(1), -body.offset, 1e-15);
}

TEST(RobotLinearizationTest, LpvGridOverThePaperRho) {
  const RobotLpvGrid grid = BuildLpvGrid(PlantFidelity::kRigid, PlantParameters{});
  ASSERT_EQ(grid.points.size(), 3u);
  EXPECT_EQ(grid.discrete.grid(), (std::vector<double>{0.2, 0.3, 0.4}));
  EXPECT_NEAR(grid.points[2].payload, 0.2, 1e-15);
  EXPECT_NEAR(grid.discrete.ts(), 0.01, 0.0);
  EXPECT_EQ(grid.continuous.ts(), 0.0);
  EXPECT_LT((grid.discrete.At(0.3).A - grid.points[1].discrete.A).norm(), 1e-15);
  // A heavier last link changes the model.
  EXPECT_GT((grid.points[0].continuous.A - grid.points[2].continuous.A).norm(), 1e-3);
  EXPECT_THROW(BuildLpvGrid(PlantFidelity::kRigid, PlantParameters{}, {0.1}),
               std::invalid_argument);
  EXPECT_THROW(BuildLpvGrid(PlantFidelity::kRigid, PlantParameters{}, {0.3, 0.2}),
               std::invalid_argument);
  EXPECT_EQ(StateNames(PlantFidelity::kFull, PlantParameters{}).size(), 10u);
  EXPECT_EQ(StateNames(PlantFidelity::kFull, PlantParameters{})[6], "theta0_dot");
}

}  // namespace
}  // namespace ampc
