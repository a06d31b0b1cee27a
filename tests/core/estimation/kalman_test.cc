#include "ampc/core/estimation/kalman.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "ampc/core/design/lqr.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {
namespace {

// The paper's virtual inverted pendulum at upright (docs/plant.md, paper eq. 4
// linearized), states [x; θ; ẋ; θ̇], input τ_w/R, outputs x and θ, discretized at 10 ms.
StateSpace Pendulum(double m, double l) {
  const double me = 19.0, g = 9.81;
  Eigen::Matrix2d mass, stiff;
  mass << me + m, m * l, m * l, m * l * l;
  stiff << 0, 0, 0, m * g * l;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 4), b = Eigen::MatrixXd::Zero(4, 1),
                  c = Eigen::MatrixXd::Zero(2, 4);
  a.topRightCorner(2, 2).setIdentity();
  a.bottomLeftCorner(2, 2) = mass.inverse() * stiff;
  b.bottomRows(2) = mass.inverse() * Eigen::Vector2d(1, 0);
  c.leftCols(2).setIdentity();
  return DiscretizeZoh(MakeStateSpace(a, b, c), 0.01);
}

Eigen::VectorXd Gaussian(int n, const Eigen::MatrixXd& chol_lower, std::mt19937* gen) {
  std::normal_distribution<double> d(0.0, 1.0);
  Eigen::VectorXd e(n);
  for (int i = 0; i < n; ++i) e(i) = d(*gen);
  return chol_lower * e;
}

TEST(TimeVaryingKalmanFilterTest, FixedModelConvergesToTheSteadyStateFilter) {
  const StateSpace p = Pendulum(2.8, 0.24431);
  const Eigen::MatrixXd G = Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd Qn = 1e-4 * Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd Rn = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  SteadyStateKalmanFilter skf(p, G, Qn, Rn);
  TimeVaryingKalmanFilter tvkf(G * Qn * G.transpose(), Rn, {}, Eigen::VectorXd::Zero(4),
                               Eigen::MatrixXd::Identity(4, 4));
  std::mt19937 gen(1);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const Eigen::MatrixXd lq = Qn.llt().matrixL(), lr = Rn.llt().matrixL();
  for (int k = 0; k < 1500; ++k) {
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.5 * std::sin(0.01 * k));
    const Eigen::VectorXd y = p.C * x + Gaussian(2, lr, &gen);
    skf.Correct(y);
    tvkf.Correct(p, y);
    skf.Predict(u);
    tvkf.Predict(p, u);
    x = p.A * x + p.B * u + G * Gaussian(4, lq, &gen);
  }
  const KalmanGainResult& g = skf.gains();
  EXPECT_LT((tvkf.L() - g.L).norm(), 1e-8 * g.L.norm());
  EXPECT_LT((tvkf.M() - g.M).norm(), 1e-8 * g.M.norm());
  EXPECT_LT((tvkf.P() - g.P).norm(), 1e-8 * g.P.norm());
  // Same gains for long enough: the two estimates agree (the initial difference decays).
  EXPECT_LT((tvkf.x_predicted() - skf.x_predicted()).norm(),
            1e-8 * std::max(1.0, skf.x_predicted().norm()));
  EXPECT_LT((tvkf.x_filtered() - skf.x_filtered()).norm(),
            1e-8 * std::max(1.0, skf.x_filtered().norm()));
}

// The plant and the filter's model both switch to the payload model at step 300: the
// estimation error stays bounded, settles to the noise level the new steady filter
// predicts, and the gains converge to the new steady-state gains.
TEST(TimeVaryingKalmanFilterTest, TracksAfterAModelSwitch) {
  const StateSpace p1 = Pendulum(2.8, 0.24431);
  const StateSpace p2 = Pendulum(3.0, 0.27363);
  const Eigen::MatrixXd Q = 1e-6 * Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd Rn = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  Eigen::VectorXd x(4);
  x << 0.1, 0.05, 0, 0;  // the filter starts at zero: a real initial error
  TimeVaryingKalmanFilter tvkf(Q, Rn, {}, Eigen::VectorXd::Zero(4),
                               Eigen::MatrixXd::Identity(4, 4));
  std::mt19937 gen(2);
  const Eigen::MatrixXd lq = Q.llt().matrixL(), lr = Rn.llt().matrixL();
  // A stabilizing state feedback keeps the unstable pendulum near upright.
  const Eigen::RowVectorXd k_fb =
      Dlqr(p2.A, p2.B, Eigen::MatrixXd::Identity(4, 4), Eigen::MatrixXd::Ones(1, 1)).K;
  double max_err = 0.0, sq_err_tail = 0.0;
  const int switch_step = 300, steps = 1500, tail = 500;
  for (int k = 0; k < steps; ++k) {
    const StateSpace& p = k < switch_step ? p1 : p2;
    const Eigen::VectorXd y = p.C * x + Gaussian(2, lr, &gen);
    const Eigen::VectorXd& xf = tvkf.Correct(p, y);
    const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, -(k_fb * xf)(0));
    tvkf.Predict(p, u);
    x = p.A * x + p.B * u + Gaussian(4, lq, &gen);
    const double err = (tvkf.x_predicted() - x).norm();
    ASSERT_TRUE(std::isfinite(err));
    if (k > switch_step) max_err = std::max(max_err, err);
    if (k >= steps - tail) sq_err_tail += (tvkf.x_predicted() - x).squaredNorm();
  }
  ASSERT_LT((p2.A - p2.B * k_fb).eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  const KalmanGainResult g2 = Dlqe(p2.A, Eigen::MatrixXd::Identity(4, 4), p2.C, Q, Rn);
  EXPECT_LT((tvkf.L() - g2.L).norm(), 1e-6 * g2.L.norm());
  EXPECT_LT((tvkf.P() - g2.P).norm(), 1e-6 * g2.P.norm());
  EXPECT_LT(max_err, 0.2);
  // Mean squared a-priori error against trace(P) of the steady filter (statistically
  // E = trace P; a 2× margin for a 500-sample seeded average).
  EXPECT_LT(sq_err_tail / tail, 2.0 * g2.P.trace());
}

TEST(SteadyStateKalmanFilterTest, PredictWithoutCorrectIsOpenLoopAndResetRestarts) {
  const StateSpace p = Pendulum(2.8, 0.24431);
  SteadyStateKalmanFilter f(p, p.B, Eigen::MatrixXd::Ones(1, 1),
                            Eigen::Vector2d(1e-4, 1e-4).asDiagonal());
  Eigen::VectorXd x0(4);
  x0 << 1, 0.1, 0, 0;
  f.Reset(x0);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 0.3);
  f.Predict(u);
  EXPECT_LT((f.x_predicted() - (p.A * x0 + p.B * u)).norm(), 1e-15);
  // Correct with a consistent measurement (zero innovation) leaves the estimate
  // unchanged.
  const Eigen::VectorXd xp = f.x_predicted();
  f.Correct(p.C * xp);
  EXPECT_LT((f.x_filtered() - xp).norm(), 1e-15);
  EXPECT_THROW(f.Correct(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(f.Predict(Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(f.Reset(Eigen::VectorXd::Zero(2)), std::invalid_argument);
  StateSpace continuous = p;
  continuous.ts = 0.0;
  EXPECT_THROW(SteadyStateKalmanFilter(continuous, p.B, Eigen::MatrixXd::Ones(1, 1),
                                       Eigen::Matrix2d::Identity()),
               std::invalid_argument);
}

TEST(KalmanGainTest, RejectsBadSizesAndUndetectablePairs) {
  const StateSpace p = Pendulum(2.8, 0.24431);
  const Eigen::MatrixXd I4 = Eigen::MatrixXd::Identity(4, 4);
  EXPECT_THROW(
      Dlqe(p.A, I4, p.C, Eigen::MatrixXd::Identity(3, 3), Eigen::Matrix2d::Identity()),
      std::invalid_argument);
  EXPECT_THROW(Dlqe(p.A, I4, p.C, I4, Eigen::Matrix3d::Identity()),
               std::invalid_argument);
  EXPECT_THROW(
      Dlqe(p.A, I4, p.C, I4, Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Ones(4, 3)),
      std::invalid_argument);
  // Measuring only the wheel velocity leaves the position integrator undetectable.
  Eigen::MatrixXd c_vel = Eigen::MatrixXd::Zero(1, 4);
  c_vel(0, 2) = 1.0;
  EXPECT_THROW(Dlqe(p.A, I4, c_vel, I4, Eigen::MatrixXd::Ones(1, 1)),
               std::invalid_argument);
  EXPECT_THROW(TimeVaryingKalmanFilter(I4, Eigen::Matrix2d::Zero(), {},
                                       Eigen::VectorXd::Zero(4), I4),
               std::invalid_argument);
  TimeVaryingKalmanFilter tv(I4, Eigen::Matrix2d::Identity(), {},
                             Eigen::VectorXd::Zero(4), I4);
  StateSpace wrong = p;
  wrong.C = Eigen::MatrixXd::Ones(3, 4);
  EXPECT_THROW(tv.Correct(wrong, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

// Offset-free estimation (paper Table 8): a constant unmeasured input disturbance d
// enters with the torque; the filter on the augmented model [x; xd] estimates it.
TEST(AugmentInputDisturbanceTest, SteadyFilterEstimatesAConstantInputDisturbance) {
  const StateSpace p = Pendulum(2.8, 0.24431);
  // Plant with inputs [u; d], d entering like u (a torque offset).
  Eigen::MatrixXd b2(4, 2);
  b2 << p.B, p.B;
  const StateSpace p2 = MakeStateSpace(p.A, b2, p.C, Eigen::MatrixXd::Zero(2, 2), p.ts);
  const DisturbanceAugmentedModel aug = AugmentInputDisturbance(p2, {1});
  ASSERT_EQ(aug.model.nx(), 5);
  ASSERT_EQ(aug.model.nu(), 1);
  EXPECT_EQ(aug.manipulated_inputs, std::vector<int>{0});
  EXPECT_EQ(aug.G.rows(), 5);
  EXPECT_EQ(aug.G(4, 0), 1.0);
  EXPECT_EQ(aug.model.A(4, 4), 1.0);
  EXPECT_LT((aug.model.A.block(0, 4, 4, 1) - p.B).norm(), 1e-15);
  Eigen::MatrixXd g_full(5, 5);
  g_full.setIdentity();  // small noise on the states too, the disturbance random walk
  Eigen::VectorXd qdiag(5);
  qdiag << 1e-8, 1e-8, 1e-8, 1e-8, 1e-2;
  SteadyStateKalmanFilter f(aug.model, g_full, qdiag.asDiagonal(),
                            Eigen::Vector2d(1e-8, 1e-8).asDiagonal());
  const double d = 0.8;
  const Eigen::RowVectorXd k_fb =
      Dlqr(p.A, p.B, Eigen::MatrixXd::Identity(4, 4), Eigen::MatrixXd::Ones(1, 1)).K;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  for (int k = 0; k < 3000; ++k) {
    f.Correct(p.C * x);
    const double u = -(k_fb * f.x_filtered().head(4))(0);
    f.Predict(Eigen::VectorXd::Constant(1, u));
    x = p.A * x + p.B * (u + d);
  }
  EXPECT_NEAR(f.x_filtered()(4), d, 1e-6);
  EXPECT_THROW(AugmentInputDisturbance(p2, {2}), std::invalid_argument);
  EXPECT_THROW(AugmentInputDisturbance(p2, {1, 1}), std::invalid_argument);
  EXPECT_THROW(AugmentInputDisturbance(p2, {}), std::invalid_argument);
  StateSpace c = p2;
  c.ts = 0;
  EXPECT_THROW(AugmentInputDisturbance(c, {1}), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
