#include "ampc/core/systems/analysis.h"

#include <algorithm>
#include <complex>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

TEST(ControllabilityMatrixTest, StacksPowersOfA) {
  Eigen::MatrixXd A(3, 3), B(3, 2);
  A << 1, 2, 0, 0, 1, 3, 1, 0, 0.5;
  B << 1, 0, 0, 1, 1, 1;
  const Eigen::MatrixXd c = ControllabilityMatrix(A, B);
  ASSERT_EQ(c.rows(), 3);
  ASSERT_EQ(c.cols(), 6);
  EXPECT_EQ(c.leftCols(2), B);
  EXPECT_LT((c.middleCols(2, 2) - A * B).norm(), 1e-14);
  EXPECT_LT((c.rightCols(2) - A * A * B).norm(), 1e-13);
  Eigen::MatrixXd C(1, 3);
  C << 1, 0, 2;
  const Eigen::MatrixXd o = ObservabilityMatrix(A, C);
  ASSERT_EQ(o.rows(), 3);
  EXPECT_LT((o.row(2) - C * A * A).norm(), 1e-13);
  EXPECT_THROW(ControllabilityMatrix(A, Eigen::MatrixXd::Ones(2, 1)),
               std::invalid_argument);
  EXPECT_THROW(ObservabilityMatrix(A, Eigen::MatrixXd::Ones(1, 2)),
               std::invalid_argument);
}

TEST(PbhTest, ControllabilityObservabilityStabilizabilityDetectability) {
  Eigen::MatrixXd A(2, 2), B(2, 1);
  A << 1.0, 0.5, 0, -2;
  B << 1, 1e-7;                              // the stable mode −2 is barely reached
  EXPECT_TRUE(IsControllable(A, B));         // 1e-7 ≫ 1e-9 relative
  EXPECT_FALSE(IsControllable(A, B, 1e-5));  // but not at a looser tolerance
  EXPECT_TRUE(IsStabilizable(A, B, false));  // the weak mode is stable anyway
  Eigen::MatrixXd Au(2, 2);
  Au << 1.0, 0, 0, -2;
  B << 1, 0;  // the stable mode −2 is unreachable
  EXPECT_FALSE(IsControllable(Au, B));
  EXPECT_TRUE(IsStabilizable(Au, B, false));
  EXPECT_FALSE(IsStabilizable(Au, B, true));  // as a discrete system, −2 is unstable
  B << 0, 1;                                  // +1 unreachable: unstable either way
  EXPECT_FALSE(IsStabilizable(Au, B, false));
  EXPECT_FALSE(IsStabilizable(Au, B, true));
  Eigen::MatrixXd Ad(2, 2);
  Ad << 0.5, 0, 0, 0.2;  // discrete, both stable
  EXPECT_FALSE(IsControllable(Ad, B));
  EXPECT_TRUE(IsStabilizable(Ad, B, true));
  // Observability is the dual.
  Eigen::MatrixXd C(1, 2);
  C << 0, 1;  // the mode +1 of A (eigenvector [1; 0]) is not seen
  EXPECT_FALSE(IsObservable(A, C));
  EXPECT_FALSE(IsDetectable(A, C, false));
  EXPECT_TRUE(IsDetectable(Ad, C, true));
  C << 1, 0;
  EXPECT_TRUE(IsObservable(A, C));
  // Growing modes only: a double integrator C does not show is on the boundary, not
  // growing; an unstable mode it does not show is.
  Eigen::MatrixXd Ai(3, 3), Ci(1, 3);
  Ai << 0, 1, 0, 0, 0, 0, 0, 0, 2;
  Ci << 0, 0, 1;
  EXPECT_FALSE(IsDetectable(Ai, Ci, false));
  EXPECT_TRUE(GrowingModesObservable(Ai, Ci, false));
  Ci << 1, 0, 0;
  EXPECT_FALSE(GrowingModesObservable(Ai, Ci, false));
  Eigen::MatrixXd Aid = Eigen::MatrixXd::Identity(3, 3) + 0.01 * Ai;  // discrete
  Aid(0, 1) = 0.01;
  Ci << 0, 0, 1;
  EXPECT_TRUE(GrowingModesObservable(Aid, Ci, true));
  Ci << 1, 0, 0;
  EXPECT_FALSE(GrowingModesObservable(Aid, Ci, true));
  // Unit scaling of the inputs does not change the answer.
  Eigen::MatrixXd Bs(2, 1);
  Bs << 1e-9, 1e-9;
  EXPECT_TRUE(IsControllable(A, Bs));
  EXPECT_FALSE(IsControllable(A, Eigen::MatrixXd::Zero(2, 1)));
  EXPECT_THROW(IsControllable(A, B, 0.0), std::invalid_argument);
}

TEST(PolesTest, AreTheEigenvaluesOfA) {
  Eigen::MatrixXd A(2, 2);
  A << 0, 1, -4, 0;
  const Eigen::VectorXcd p =
      Poles(MakeStateSpace(A, Eigen::MatrixXd::Ones(2, 1), Eigen::MatrixXd::Ones(1, 2)));
  ASSERT_EQ(p.size(), 2);
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(p(i).real(), 0.0, 1e-14);
    EXPECT_NEAR(std::abs(p(i).imag()), 2.0, 1e-14);
  }
}

StateSpace Mimo(double d12) {
  Eigen::MatrixXd a(3, 3), b(3, 2), c(2, 3), d(2, 2);
  a << -0.5, 2, 0, -2, -0.5, 1, 0, 0, 0.3;
  b << 1, 0, 0, 0, 0, 1;
  c << 1, 0, 0, 0, 0, 1;
  d << 0, d12, 0, 0;
  return DiscretizeZoh(MakeStateSpace(a, b, c, d), 0.1);
}

// The closed loop of the plant and the assembled controller has exactly the poles
// eig(A − B K) ∪ eig(A − L C) (separation principle), also with a feedthrough D.
TEST(AssembleLqgTest, ClosedLoopPolesAreRegulatorAndEstimatorPoles) {
  for (double d12 : {0.0, 0.2}) {
    const StateSpace p = Mimo(d12);
    const LqrResult lqr =
        Dlqr(p.A, p.B, Eigen::MatrixXd::Identity(3, 3), Eigen::MatrixXd::Identity(2, 2));
    const KalmanGainResult kf = Dlqe(p.A, Eigen::MatrixXd::Identity(3, 3), p.C,
                                     0.1 * Eigen::MatrixXd::Identity(3, 3),
                                     0.01 * Eigen::MatrixXd::Identity(2, 2));
    const StateSpace c = AssembleLqg(p, lqr, kf);
    ASSERT_EQ(c.nx(), 3);
    ASSERT_EQ(c.nu(), 2);  // input y
    ASSERT_EQ(c.ny(), 2);  // output u
    // u = Cc xc + Dc y, y = C x + D u  ⇒  u = W (Cc xc + Dc C x), W = (I − Dc D)⁻¹.
    const Eigen::MatrixXd W = (Eigen::MatrixXd::Identity(2, 2) - c.D * p.D).inverse();
    Eigen::MatrixXd acl(6, 6);
    const Eigen::MatrixXd u_x = W * c.D * p.C, u_xc = W * c.C;
    const Eigen::MatrixXd y_x = p.C + p.D * u_x, y_xc = p.D * u_xc;
    acl << p.A + p.B * u_x, p.B * u_xc, c.B * y_x, c.A + c.B * y_xc;
    const Eigen::VectorXcd got = acl.eigenvalues();
    Eigen::VectorXcd want(6);
    want << (p.A - p.B * lqr.K).eigenvalues(), (p.A - kf.L * p.C).eigenvalues();
    std::vector<std::complex<double>> w(want.data(), want.data() + 6);
    for (Eigen::Index i = 0; i < 6; ++i) {
      auto best = std::min_element(w.begin(), w.end(), [&](auto a, auto b) {
        return std::abs(a - got(i)) < std::abs(b - got(i));
      });
      EXPECT_LT(std::abs(*best - got(i)), 1e-8) << "d12 = " << d12 << " pole " << got(i);
      w.erase(best);
    }
  }
}

// The controller's output equals u = −K x_{k|k} of the steady filter run step by step.
TEST(AssembleLqgTest, MatchesTheFilterPlusStateFeedbackRecursion) {
  const StateSpace p = Mimo(0.2);
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(3, 3);
  const Eigen::MatrixXd Qn = 0.1 * G, Rn = 0.01 * Eigen::MatrixXd::Identity(2, 2);
  const LqrResult lqr = Dlqr(p.A, p.B, G, Eigen::MatrixXd::Identity(2, 2));
  SteadyStateKalmanFilter f(p, G, Qn, Rn);
  const StateSpace c = AssembleLqg(p, lqr, f.gains());
  std::mt19937 gen(4);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::VectorXd xc = Eigen::VectorXd::Zero(3);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector2d y(n(gen), n(gen));
    const Eigen::VectorXd u_ctrl = c.C * xc + c.D * y;
    xc = c.A * xc + c.B * y;
    // Recursion: u solves u = −K (x̂ + M (y − C x̂ − D u)).
    const Eigen::MatrixXd lhs =
        Eigen::MatrixXd::Identity(2, 2) - lqr.K * f.gains().M * p.D;
    const Eigen::VectorXd u = lhs.lu().solve(
        -lqr.K * (f.x_predicted() + f.gains().M * (y - p.C * f.x_predicted())));
    f.Correct(y, u);
    EXPECT_LT((-lqr.K * f.x_filtered() - u).norm(), 1e-12);
    f.Predict(u);
    EXPECT_LT((u_ctrl - u).norm(), 1e-10 * (1 + u.norm())) << "step " << k;
  }
  StateSpace cont = p;
  cont.ts = 0.0;
  EXPECT_THROW(AssembleLqg(cont, lqr, f.gains()), std::invalid_argument);
  LqrResult bad = lqr;
  bad.K = Eigen::MatrixXd::Ones(2, 2);
  EXPECT_THROW(AssembleLqg(p, bad, f.gains()), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
