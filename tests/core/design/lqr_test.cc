#include "ampc/core/design/lqr.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "ampc/core/design/riccati.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

// Mass–spring–damper, position output: a plant without a zero at s = 0.
StateSpace MassSpring() {
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0, 1, -2, -0.3;
  b << 0, 1;
  c << 1, 0;
  return MakeStateSpace(a, b, c);
}

TEST(DlqrTest, GainSatisfiesTheOptimalityCondition) {
  const StateSpace d = DiscretizeZoh(MassSpring(), 0.1);
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 0.5);
  const LqrResult r = Dlqr(d.A, d.B, Q, R);
  // (R + BᵀSB) K = BᵀSA, and S = Q + KᵀRK + (A − BK)ᵀ S (A − BK) (Joseph form).
  EXPECT_LT(
      ((R + d.B.transpose() * r.S * d.B) * r.K - d.B.transpose() * r.S * d.A).norm(),
      1e-12 * r.S.norm());
  const Eigen::MatrixXd acl = d.A - d.B * r.K;
  EXPECT_LT((Q + r.K.transpose() * R * r.K + acl.transpose() * r.S * acl - r.S).norm(),
            1e-12 * r.S.norm());
  EXPECT_LT(r.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_EQ(r.closed_loop_poles.size(), 2);
}

TEST(LqrTest, GainSatisfiesTheOptimalityCondition) {
  const StateSpace c = MassSpring();
  const Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, 1e-5);  // paper-like weights
  const LqrResult r = Lqr(c.A, c.B, Q, R);
  EXPECT_LT((R * r.K - c.B.transpose() * r.S).norm(), 1e-12 * r.S.norm());
  EXPECT_LT(r.closed_loop_poles.real().maxCoeff(), 0.0);
  const Eigen::VectorXcd direct = (c.A - c.B * r.K).eigenvalues();
  EXPECT_LT(std::abs(direct.cwiseAbs().sum() - r.closed_loop_poles.cwiseAbs().sum()),
            1e-9 * direct.cwiseAbs().sum());
}

// Discrete LQI removes the steady-state error to a step reference: the closed loop
// x⁺ = A x + B u, x_i⁺ = x_i + Ts (r − C x), u = −K [x; x_i] settles at y = r.
TEST(LqiTest, DiscreteIntegralActionTracksAStep) {
  const StateSpace d = DiscretizeZoh(MassSpring(), 0.05);
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(3, 3);
  Q(2, 2) = 10.0;
  const LqrResult r = Lqi(d, Q, Eigen::MatrixXd::Constant(1, 1, 0.1));
  ASSERT_EQ(r.K.rows(), 1);
  ASSERT_EQ(r.K.cols(), 3);
  EXPECT_LT(r.closed_loop_poles.cwiseAbs().maxCoeff(), 1.0);
  // Fixed-size copies: the loop's products need no heap temporaries (GCC 12 reports a
  // false use-after-free in Eigen's temporaries of dynamic × fixed products here).
  const Eigen::RowVector3d K = r.K;
  const Eigen::Matrix2d A = d.A;
  const Eigen::Vector2d B = d.B;
  const Eigen::RowVector2d C = d.C;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  double xi = 0.0;
  const double ref = 0.7;
  for (int k = 0; k < 4000; ++k) {
    Eigen::Vector3d xa;
    xa << x, xi;
    const double u = -K.dot(xa);
    const double y = C.dot(x);
    xi += d.ts * (ref - y);
    x = A * x + B * u;
  }
  EXPECT_NEAR(C.dot(x), ref, 1e-9);
}

TEST(LqiTest, ContinuousClosedLoopIsStable) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(3, 3);
  const LqrResult r = Lqi(MassSpring(), Q, Eigen::MatrixXd::Constant(1, 1, 1.0));
  EXPECT_LT(r.closed_loop_poles.real().maxCoeff(), 0.0);
  EXPECT_EQ(r.S.rows(), 3);
}

TEST(LqiTest, RejectsBadSizesAndAPlantZeroAtTheOrigin) {
  EXPECT_THROW(
      Lqi(MassSpring(), Eigen::MatrixXd::Identity(2, 2), Eigen::MatrixXd::Ones(1, 1)),
      std::invalid_argument);
  // The velocity output of the mass–spring has a zero at s = 0, so the integrator of
  // r − y is not stabilizable.
  StateSpace v = MassSpring();
  v.C << 0, 1;
  try {
    Lqi(v, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Ones(1, 1));
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("not stabilizable"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace ampc
