#include "ampc/identification/fit_local_model.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "ampc/core/systems/discretize.h"
#include "support/sim_util.h"

namespace ampc {
namespace {

using testing_util::CoefficientsOf;
using testing_util::GaussianMatrix;
using testing_util::Simulate;

// A stable second-order discrete model: poles 0.9 ± 0.2i, zero at −0.6.
// y_k − 1.8 y_{k−1} + 0.85 y_{k−2} = 0.5 u_{k−1} + 0.3 u_{k−2}.
StateSpace StablePlant() {
  Eigen::VectorXd a(2), b(2);
  a << -1.8, 0.85;
  b << 0.5, 0.3;
  return ObserverCanonicalModel(a, b, 0.01);
}

// The paper's inverted pendulum θ-dynamics (docs/plant.md: M_e = 19 kg, m = 2.8 kg,
// l = 0.24431 m, R = 0.15 m): θ̈ = α θ + β τ with α = (M_e + m) g / (M_e l) and
// β = −1 / (R M_e l), sampled by ZOH at 0.01 s. Open-loop poles e^{±√α Ts}: unstable.
StateSpace UnstablePendulum() {
  const double Me = 19.0, m = 2.8, l = 0.24431, R = 0.15, g = 9.81;
  Eigen::Matrix2d A;
  A << 0, 1, (Me + m) * g / (Me * l), 0;
  Eigen::Vector2d B(0, -1.0 / (R * Me * l));
  Eigen::RowVector2d C(1, 0);
  return DiscretizeZoh(MakeStateSpace(A, B, C), 0.01);
}

TEST(ObserverCanonicalTest, MatchesTheDifferenceEquation) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(3);
  const Eigen::MatrixXd u = GaussianMatrix(50, 1, 1.0, &rng);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  const Eigen::MatrixXd y = Simulate(sys, u, &x);
  for (int k = 2; k < 50; ++k) {
    const double expected =
        1.8 * y(k - 1) - 0.85 * y(k - 2) + 0.5 * u(k - 1) + 0.3 * u(k - 2);
    EXPECT_NEAR(y(k), expected, 1e-12);
  }
  const testing_util::Coefficients c = CoefficientsOf(sys);
  EXPECT_NEAR(c.a(0), -1.8, 1e-14);
  EXPECT_NEAR(c.a(1), 0.85, 1e-14);
  EXPECT_NEAR(c.b(0), 0.5, 1e-14);
  EXPECT_NEAR(c.b(1), 0.3, 1e-14);
}

TEST(FitLocalModelTest, NoiseFreeDataGiveAnExactFitInEveryForm) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(1);
  const Eigen::MatrixXd u = GaussianMatrix(400, 1, 1.0, &rng);
  Eigen::VectorXd x(2);
  x << 0.3, -0.2;  // a non-zero initial state, to be estimated
  const Eigen::MatrixXd y = Simulate(sys, u, &x);
  for (PredictorForm form :
       {PredictorForm::kInnovation, PredictorForm::kArx, PredictorForm::kOutputError}) {
    SCOPED_TRACE(to_string(form));
    FitSettings s;
    s.form = form;
    const LocalModelFit fit = FitLocalModel({{u, y}}, 0.01, s);
    ASSERT_EQ(fit.outputs.size(), 1u);
    const OutputFit& f = fit.outputs[0];
    EXPECT_NEAR(f.a(0), -1.8, 1e-8);
    EXPECT_NEAR(f.a(1), 0.85, 1e-8);
    EXPECT_NEAR(f.b(0, 0), 0.5, 1e-8);
    EXPECT_NEAR(f.b(1, 0), 0.3, 1e-8);
    EXPECT_LT(f.residual_rms, 1e-9);
    EXPECT_GT(f.fit_percent, 99.9999);
    EXPECT_DOUBLE_EQ(fit.model.ts, 0.01);
    EXPECT_EQ(fit.model.nx(), 2);
    EXPECT_LT((MarkovParameters(fit.model, 30) - MarkovParameters(sys, 30)).norm(), 1e-7);
  }
}

TEST(FitLocalModelTest, NoisyStableDataRecoverTheParametersWithinTheirStdDev) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(7);
  const int n = 2000;
  const Eigen::MatrixXd u = GaussianMatrix(n, 1, 1.0, &rng);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  const Eigen::MatrixXd y0 = Simulate(sys, u, &x);
  const double sigma = 0.05 * std::sqrt(y0.squaredNorm() / n);  // SNR 26 dB
  const Eigen::MatrixXd y = y0 + GaussianMatrix(n, 1, sigma, &rng);
  const LocalModelFit fit = FitLocalModel({{u, y}}, 0.01);
  const OutputFit& f = fit.outputs[0];
  ASSERT_TRUE(f.covariance_available);
  EXPECT_TRUE(f.converged) << f.termination;
  const double truth[] = {-1.8, 0.85, 0.5, 0.3};
  const double est[] = {f.a(0), f.a(1), f.b(0, 0), f.b(1, 0)};
  const double sd[] = {f.a_std(0), f.a_std(1), f.b_std(0, 0), f.b_std(1, 0)};
  for (int i = 0; i < 4; ++i) {
    EXPECT_GT(sd[i], 0.0);
    EXPECT_LT(sd[i], 0.02);
    EXPECT_LT(std::abs(est[i] - truth[i]), 4.0 * sd[i]) << "parameter " << i;
  }
  // Output-error noise has the noise model C(q) = A(q): K → 0.
  EXPECT_LT(f.k.norm(), 0.1);
  // The prediction error is the measurement noise.
  EXPECT_NEAR(f.residual_rms / sigma, 1.0, 0.1);
}

// Closed loop around the unstable pendulum: u = kp y_m + kd (y_m − y_m,prev)/Ts + r,
// with y_m = y + v the measured output; returns u and y_m (N × 1 each).
void ClosedLoopPendulum(int n, double sigma_v, std::mt19937* rng, Eigen::MatrixXd* u,
                        Eigen::MatrixXd* ym) {
  const StateSpace sys = UnstablePendulum();
  const Eigen::MatrixXd r = GaussianMatrix(n, 1, 10.0, rng);
  const Eigen::MatrixXd v = GaussianMatrix(n, 1, sigma_v, rng);
  u->resize(n, 1);
  ym->resize(n, 1);
  Eigen::VectorXd x(2);
  x << 0.02, 0.0;
  double prev = 0.0;
  // Gains placing the continuous poles at ω = 10 rad/s, ζ = 0.7 (β < 0, hence signs).
  const double kp = 101.0, kd = 9.7;
  for (int k = 0; k < n; ++k) {
    const double y = (sys.C * x)(0);
    (*ym)(k) = y + v(k);
    const double deriv = k == 0 ? 0.0 : ((*ym)(k)-prev) / sys.ts;
    prev = (*ym)(k);
    (*u)(k) = kp * (*ym)(k) + kd * deriv + r(k);
    x = sys.A * x + sys.B * (*u)(k);
  }
}

TEST(FitLocalModelTest, UnstablePlantInClosedLoopIsIdentifiedByThePredictor) {
  const StateSpace sys = UnstablePendulum();
  ASSERT_GT(sys.A.eigenvalues().cwiseAbs().maxCoeff(), 1.05);  // open-loop unstable
  std::mt19937 rng(11);
  Eigen::MatrixXd u, ym;
  ClosedLoopPendulum(3000, 1e-3, &rng, &u, &ym);
  ASSERT_LT(ym.cwiseAbs().maxCoeff(), 1.0);  // the loop is stable
  const LocalModelFit fit = FitLocalModel({{u, ym}}, 0.01);
  const OutputFit& f = fit.outputs[0];
  EXPECT_TRUE(f.converged) << f.termination;
  ASSERT_TRUE(f.covariance_available);
  const testing_util::Coefficients truth = CoefficientsOf(sys);
  for (int i = 0; i < 2; ++i) {
    EXPECT_LT(std::abs(f.a(i) - truth.a(i)), std::max(4.0 * f.a_std(i), 1e-4))
        << "a" << i + 1 << " = " << f.a(i) << " ± " << f.a_std(i) << ", true "
        << truth.a(i);
    EXPECT_LT(std::abs(f.b(i, 0) - truth.b(i)), std::max(4.0 * f.b_std(i, 0), 1e-6))
        << "b" << i + 1 << " = " << f.b(i, 0) << " ± " << f.b_std(i, 0) << ", true "
        << truth.b(i);
  }
  // The identified model is unstable like the plant, its predictor stable.
  EXPECT_GT(fit.model.A.eigenvalues().cwiseAbs().maxCoeff(), 1.03);
  const Eigen::MatrixXd pred = fit.model.A - fit.K * fit.model.C;
  EXPECT_LT(pred.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  // The Markov parameters (realization independent) over 0.5 s agree.
  const Eigen::MatrixXd h = MarkovParameters(sys, 50);
  EXPECT_LT((MarkovParameters(fit.model, 50) - h).norm(), 0.02 * h.norm());

  // The simulation error of the same data from the same initial guess: the unstable
  // simulation diverges, so the output-error fit is far worse (documented choice).
  FitSettings oe;
  oe.form = PredictorForm::kOutputError;
  const LocalModelFit fit_oe = FitLocalModel({{u, ym}}, 0.01, oe);
  EXPECT_LT(fit_oe.outputs[0].fit_percent, 0.0);  // worse than the mean
  EXPECT_GT(f.fit_percent, 90.0);
  EXPECT_GT((MarkovParameters(fit_oe.model, 50) - h).norm(), 0.2 * h.norm());
}

TEST(FitLocalModelTest, SeveralOutputsStackBlockDiagonally) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(5);
  const Eigen::MatrixXd u = GaussianMatrix(300, 1, 1.0, &rng);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  const Eigen::MatrixXd y1 = Simulate(sys, u, &x);
  Eigen::MatrixXd y(300, 2);
  y.col(0) = y1;
  y.col(1) = -3.0 * y1;
  const LocalModelFit fit = FitLocalModel({{u, y}}, 0.01);
  EXPECT_EQ(fit.model.nx(), 4);
  EXPECT_EQ(fit.model.ny(), 2);
  EXPECT_EQ(fit.K.rows(), 4);
  EXPECT_EQ(fit.K.cols(), 2);
  const Eigen::MatrixXd h = MarkovParameters(fit.model, 20);
  const Eigen::MatrixXd h1 = MarkovParameters(sys, 20);
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(h(2 * i, 0), h1(i, 0), 1e-7);
    EXPECT_NEAR(h(2 * i + 1, 0), -3.0 * h1(i, 0), 1e-7);
  }
}

TEST(FitLocalModelTest, OverParameterizedModelHasNoStdDevButFitsExactly) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(2);
  const Eigen::MatrixXd u = GaussianMatrix(300, 1, 1.0, &rng);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(2);
  const Eigen::MatrixXd y = Simulate(sys, u, &x);
  FitSettings s;
  s.order = 3;  // one pole-zero pair too many: the Jacobian is rank deficient
  const LocalModelFit fit = FitLocalModel({{u, y}}, 0.01, s);
  EXPECT_FALSE(fit.outputs[0].covariance_available);
  EXPECT_EQ(fit.outputs[0].a_std.size(), 0);
  EXPECT_LT((MarkovParameters(fit.model, 30) - MarkovParameters(sys, 30)).norm(), 1e-6);
}

TEST(FitLocalModelTest, TwoSegmentsGetTheirOwnInitialStates) {
  const StateSpace sys = StablePlant();
  std::mt19937 rng(9);
  std::vector<IoSegment> segs;
  const double x0s[2][2] = {{1.0, 0.5}, {-2.0, 0.1}};
  for (const auto& x0 : x0s) {
    const Eigen::MatrixXd u = GaussianMatrix(150, 1, 1.0, &rng);
    Eigen::VectorXd x(2);
    x << x0[0], x0[1];
    segs.push_back({u, Simulate(sys, u, &x)});
  }
  const LocalModelFit fit = FitLocalModel(segs, 0.01);
  const OutputFit& f = fit.outputs[0];
  ASSERT_EQ(f.x0.size(), 2u);
  EXPECT_NEAR(f.x0[0](0), 1.0, 1e-7);
  EXPECT_NEAR(f.x0[1](0), -2.0, 1e-7);
  EXPECT_LT(f.residual_rms, 1e-9);
}

TEST(FitLocalModelTest, BadInputsThrow) {
  FitSettings s;
  s.order = 0;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  s = FitSettings{};
  s.max_iterations = 0;
  EXPECT_THROW(s.Validate(), std::invalid_argument);
  const Eigen::MatrixXd u = Eigen::MatrixXd::Ones(100, 1);
  EXPECT_THROW(FitLocalModel({}, 0.01), std::invalid_argument);
  EXPECT_THROW(FitLocalModel({{u, Eigen::MatrixXd::Ones(99, 1)}}, 0.01),
               std::invalid_argument);
  EXPECT_THROW(FitLocalModel({{u, u}}, 0.0), std::invalid_argument);
  EXPECT_THROW(FitLocalModel({{u.topRows(4), u.topRows(4)}}, 0.01),
               std::invalid_argument);
  Eigen::MatrixXd bad = u;
  bad(5, 0) = std::nan("");
  EXPECT_THROW(FitLocalModel({{u, bad}}, 0.01), std::invalid_argument);
}

TEST(UndiscretizeZohTest, InvertsDiscretizeZoh) {
  Eigen::Matrix3d A;
  A << 0, 1, 0, 46.1, 0, 0.5, -2, -1, -3;
  Eigen::MatrixXd B(3, 2);
  B << 0, 1, -1.44, 0, 0.3, 0.2;
  Eigen::MatrixXd C(1, 3);
  C << 1, 0, 0;
  const StateSpace c = MakeStateSpace(A, B, C);
  const ContinuousConversion back = UndiscretizeZoh(DiscretizeZoh(c, 0.01));
  ASSERT_TRUE(back.ok) << back.reason;
  EXPECT_LT((back.model.A - A).norm(), 1e-8 * A.norm());
  EXPECT_LT((back.model.B - B).norm(), 1e-8 * B.norm());
  EXPECT_EQ(back.model.ts, 0.0);
}

TEST(UndiscretizeZohTest, NoRealLogarithmIsReported) {
  Eigen::Matrix2d A;
  A << -0.5, 0, 0, 0.3;
  const StateSpace neg =
      MakeStateSpace(A, Eigen::Vector2d(1, 1), Eigen::RowVector2d(1, 0), {}, 0.01);
  const ContinuousConversion r1 = UndiscretizeZoh(neg);
  EXPECT_FALSE(r1.ok);
  EXPECT_NE(r1.reason.find("negative real"), std::string::npos);
  A << 0, 1, 0, 0.5;  // an eigenvalue at 0
  const ContinuousConversion r2 = UndiscretizeZoh(
      MakeStateSpace(A, Eigen::Vector2d(1, 1), Eigen::RowVector2d(1, 0), {}, 0.01));
  EXPECT_FALSE(r2.ok);
  EXPECT_NE(r2.reason.find("at 0"), std::string::npos);
  EXPECT_THROW(
      UndiscretizeZoh(MakeStateSpace(A, Eigen::Vector2d(1, 1), Eigen::RowVector2d(1, 0))),
      std::invalid_argument);
}

}  // namespace
}  // namespace ampc
