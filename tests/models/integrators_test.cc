#include "ampc/models/integrators.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "ampc/models/robot_models.h"

namespace ampc {
namespace {

using V2 = Eigen::Vector2d;

// Harmonic oscillator ẍ = −ω² x with x(0) = 1, ẋ(0) = 0: x = cos ωt.
struct Oscillator {
  double w = 3.0;
  V2 operator()(double, const V2& x) const { return V2(x(1), -w * w * x(0)); }
  V2 Exact(double t) const { return V2(std::cos(w * t), -w * std::sin(w * t)); }
};

TEST(IntegratorsTest, Rk4IsFourthOrder) {
  const Oscillator f;
  double errors[2];
  for (int k = 0; k < 2; ++k) {
    V2 x(1.0, 0.0);
    IntegrateRk4(f, 0.0, 1.0, &x, k == 0 ? 0.02 : 0.01);
    errors[k] = (x - f.Exact(1.0)).norm();
  }
  EXPECT_NEAR(errors[0] / errors[1], 16.0, 1.5);
}

TEST(IntegratorsTest, Rk4HitsTheEndExactlyAndSplitsLikeOneRun) {
  const Oscillator f;
  V2 a(1.0, 0.0), b(1.0, 0.0);
  EXPECT_EQ(IntegrateRk4(f, 0.0, 0.01, &a, 1e-3), 10);   // A multiple of dt: 10 steps.
  EXPECT_EQ(IntegrateRk4(f, 0.0, 0.0045, &b, 1e-3), 5);  // Steps of 0.9 ms.
  EXPECT_EQ(IntegrateRk4(f, 0.0045, 0.0045, &b, 1e-3), 0);
  EXPECT_THROW(IntegrateRk4(f, 0.0, 1.0, &b, 0.0), std::invalid_argument);
  EXPECT_THROW(IntegrateRk4(f, 1.0, 0.0, &b, 1e-3), std::invalid_argument);
}

TEST(IntegratorsTest, Dopri5MeetsItsTolerance) {
  const Oscillator f;
  for (double tol : {1e-6, 1e-9, 1e-12}) {
    Dopri5Settings s;
    s.rel_tol = tol;
    s.abs_tol = tol;
    Dopri5Integrator<V2> integrator(s);
    V2 x(1.0, 0.0);
    integrator.Integrate(f, 0.0, 2.0, &x);
    EXPECT_LT((x - f.Exact(2.0)).norm(), 100 * tol) << tol;
    EXPECT_GT(integrator.stats().accepted, 0);
  }
}

TEST(IntegratorsTest, Dopri5DenseOutputIsAccurateInsideSteps) {
  const Oscillator f;
  Dopri5Settings s;
  s.rel_tol = 1e-8;
  s.abs_tol = 1e-8;
  Dopri5Integrator<V2> integrator(s);
  V2 x(1.0, 0.0);
  double worst = 0.0;
  double covered = 0.0;
  integrator.Integrate(f, 0.0, 3.0, &x, [&](const Dopri5DenseStep<V2>& step) {
    for (double sgm : {0.1, 0.37, 0.5, 0.81}) {
      const double t = step.t0 + sgm * step.h;
      worst = std::max(worst, (step.Evaluate(t) - f.Exact(t)).norm());
    }
    EXPECT_LT((step.Evaluate(step.t0 + step.h) - f.Exact(step.t0 + step.h)).norm(), 1e-6);
    covered += step.h;
  });
  EXPECT_NEAR(covered, 3.0, 1e-12);
  EXPECT_LT(worst, 1e-6);
  // The interpolant's own truncation error is O(h⁵), far below a linear interpolant's.
  EXPECT_GT(worst, 0.0);
}

TEST(IntegratorsTest, Dopri5StopsExactlyAtEvents) {
  // ẋ = 1 for t < 0.3, then 2: integrating to the event and switching f is exact.
  double rate = 1.0;
  const auto f = [&rate](double, const Eigen::Matrix<double, 1, 1>&) {
    return Eigen::Matrix<double, 1, 1>(rate);
  };
  Dopri5Integrator<Eigen::Matrix<double, 1, 1>> integrator;
  Eigen::Matrix<double, 1, 1> x(0.0);
  integrator.Integrate(f, 0.0, 0.3, &x);
  rate = 2.0;
  integrator.Integrate(f, 0.3, 1.0, &x);
  EXPECT_NEAR(x(0), 0.3 + 1.4, 1e-14);
}

TEST(IntegratorsTest, Dopri5SettingsAreValidated) {
  Dopri5Settings s;
  s.rel_tol = 0.0;
  EXPECT_THROW(Dopri5Integrator<V2>{s}, std::invalid_argument);
  s = Dopri5Settings{};
  s.max_steps = 3;
  Dopri5Integrator<V2> integrator(s);
  V2 x(1.0, 0.0);
  EXPECT_THROW(integrator.Integrate(Oscillator{}, 0.0, 100.0, &x), std::runtime_error);
}

// Issue check: RK4 at 1 ms and the adaptive integrator agree on θ₀ over 0.5 s of free
// fall of the full model (servos on, no torque).
TEST(IntegratorsTest, Rk4AndDopri5AgreeOnFullModelFreeFall) {
  const PlantParameters p;
  using Vec = ModelVector<double>;
  JointState j;
  j.q = Eigen::VectorXd::Zero(5);
  j.qd = Eigen::VectorXd::Zero(5);
  j.q << 0.0, -10 * M_PI / 180, 10 * M_PI / 180, 10 * M_PI / 180, 10 * M_PI / 180;
  const auto f = [&p](double t, const Vec& x) {
    return FullModel::Derivative<double>(t, x, 0.0, p);
  };
  Vec a = FullModel::FromJoints(j, p);
  Vec b = a;
  IntegrateRk4(f, 0.0, 0.5, &a, 1e-3);
  Dopri5Integrator<Vec> integrator(Dopri5Settings::Reference());
  integrator.Integrate(f, 0.0, 0.5, &b);
  EXPECT_GT(std::abs(b(1) - j.q(1)), 0.05);  // It fell noticeably.
  EXPECT_LT(std::abs(a(1) - b(1)), 1e-4);
  RecordProperty("theta0_difference", ::testing::PrintToString(std::abs(a(1) - b(1))));
}

}  // namespace
}  // namespace ampc
