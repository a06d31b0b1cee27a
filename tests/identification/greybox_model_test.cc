#include "ampc/identification/greybox_model.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "ampc/core/design/lqr.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/systems/analysis.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/identification/validation.h"

namespace ampc {
namespace {

// The rigid robot at ρ = 0.2 kg (docs/plant.md): M_t = 19 + 2.8 kg, p = 2.8 · 0.24431
// kg·m, J = 0.09980 + 0.16713 kg·m².
PendulumParameters Truth() {
  PendulumParameters p;
  p.total_mass = 21.8;
  p.mass_length = 2.8 * 0.24431;
  p.inertia = 0.09980 + 0.16713;
  p.friction = 0.0;
  return p;
}

TEST(PendulumModelTest, UnstablePoleIsTheEquivalentPendulums) {
  const PendulumParameters p = Truth();
  const Eigen::VectorXcd poles = Poles(PendulumModel(p));
  double largest = 0.0;
  for (const auto& l : poles) largest = std::max(largest, l.real());
  const double L = p.inertia / p.mass_length, c = p.mass_length / p.total_mass;
  EXPECT_NEAR(largest, std::sqrt(p.gravity / (L - c)), 1e-9);
  EXPECT_NEAR(largest, 5.23, 0.01);  // docs/plant.md: the rigid plant's unstable pole
  PendulumParameters bad = p;
  bad.inertia = p.mass_length * p.mass_length / p.total_mass;  // det = 0
  EXPECT_THROW(PendulumModel(bad), std::invalid_argument);
}

// A closed-loop experiment on the linear model: LQR state feedback plus a random
// binary torque, sensor noise σ_x = 1e-4 m, σ_θ = 1e-3 rad.
IoSegment Experiment(const PendulumParameters& p, int n, double amplitude,
                     unsigned seed) {
  const double ts = 0.01;
  const StateSpace d = DiscretizeZoh(PendulumModel(p), ts);
  const LqrResult lqr = Dlqr(d.A, d.B, Eigen::Vector4d(100, 100, 1, 1).asDiagonal(),
                             Eigen::MatrixXd::Identity(1, 1));
  std::mt19937 rng(seed);
  std::normal_distribution<double> nx(0.0, 1e-4), nth(0.0, 1e-3);
  std::bernoulli_distribution coin(0.5);
  IoSegment s{Eigen::MatrixXd(n, 1), Eigen::MatrixXd(n, 2)};
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  double level = amplitude;
  for (int k = 0; k < n; ++k) {
    if (k % 10 == 0) level = coin(rng) ? amplitude : -amplitude;
    const double u = (-lqr.K * x)(0) + level;
    s.u(k, 0) = u;
    s.y(k, 0) = x(0) + nx(rng);
    s.y(k, 1) = x(1) + nth(rng);
    x = d.A * x + d.B * u;
  }
  return s;
}

TEST(GreyBoxFitTest, RecoversTheIdentifiableCombinationsWithCredibleIntervals) {
  const PendulumParameters truth = Truth();
  const GreyBoxFit fit = FitGreyBoxModel({Experiment(truth, 6000, 1.0, 3)}, 0.01);
  ASSERT_TRUE(fit.covariance_available);
  const double L = truth.inertia / truth.mass_length;
  const double c = truth.mass_length / truth.total_mass;
  const EstimatedQuantity& eL = fit.Quantity("equivalent_length");
  const EstimatedQuantity& ec = fit.Quantity("coupling");
  const EstimatedQuantity& pole = fit.Quantity("unstable_pole");
  EXPECT_NEAR(eL.value, L, 0.01 * L);
  EXPECT_NEAR(ec.value, c, 0.02 * c);
  EXPECT_NEAR(pole.value, std::sqrt(truth.gravity / (L - c)), 0.01 * pole.value);
  // The truth lies within four standard deviations (the interval is not vacuous).
  EXPECT_LT(std::abs(eL.value - L), 4.0 * eL.std);
  EXPECT_LT(std::abs(ec.value - c), 4.0 * ec.std);
  EXPECT_LT(eL.std, 0.01 * L);
  EXPECT_NEAR(fit.residual_rms(1), 1e-3, 2e-4);  // the sensor noise is what is left
}

TEST(GreyBoxFitTest, WithoutExcitationTheIntervalsAreWide) {
  const PendulumParameters truth = Truth();
  const GreyBoxFit strong = FitGreyBoxModel({Experiment(truth, 3000, 1.0, 5)}, 0.01);
  const GreyBoxFit weak = FitGreyBoxModel({Experiment(truth, 3000, 1e-3, 5)}, 0.01);
  EXPECT_GT(weak.Quantity("coupling").std, 10.0 * strong.Quantity("coupling").std);
}

TEST(ValidationTest, TruePredictorIsWhiteAndAWrongModelIsNot) {
  const PendulumParameters truth = Truth();
  const IoSegment data = Experiment(truth, 3000, 1.0, 7);
  const StateSpace d = DiscretizeZoh(PendulumModel(truth), 0.01);
  const Eigen::MatrixXd K = Dlqe(d.A, Eigen::MatrixXd::Identity(4, 4), d.C,
                                 Eigen::MatrixXd::Identity(4, 4) * 1e-12,
                                 Eigen::Vector2d(1e-8, 1e-6).asDiagonal().toDenseMatrix())
                                .L;
  const ValidationResult good = ValidatePredictor(d, K, data);
  EXPECT_TRUE(good.outputs[1].white) << good.outputs[1].lags_outside;
  EXPECT_GT(good.outputs[0].one_step_fit, 99.0);
  EXPECT_GT(good.outputs[1].k_step_fit, 80.0);
  PendulumParameters wrong = truth;
  wrong.mass_length *= 0.6;
  const StateSpace dw = DiscretizeZoh(PendulumModel(wrong), 0.01);
  const ValidationResult bad = ValidatePredictor(dw, K, data);
  EXPECT_LT(bad.outputs[1].k_step_fit, good.outputs[1].k_step_fit - 5.0);
  EXPECT_FALSE(bad.outputs[1].white);
  EXPECT_THROW(ValidatePredictor(d, K, IoSegment{data.u.topRows(50), data.y.topRows(50)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace ampc
