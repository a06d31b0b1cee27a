#include "ampc/core/systems/linearize.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ampc {
namespace {

// A damped pendulum on a cart-like input: nonlinear in x and u.
struct DampedPendulum {
  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
    using std::cos;
    using std::sin;
    Eigen::Matrix<T, Eigen::Dynamic, 1> f(2);
    f(0) = x(1);
    f(1) = 9.81 * sin(x(0)) - 0.3 * x(1) + cos(x(0)) * u(0) * u(0);
    return f;
  }
};

TEST(LinearizeTest, AutoDiffMatchesAnalyticJacobian) {
  Eigen::VectorXd x(2), u(1);
  x << 0.3, -0.7;
  u << 1.5;
  const Linearization lin = Linearize(DampedPendulum{}, x, u);
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << 0.0, 1.0, 9.81 * std::cos(0.3) - std::sin(0.3) * 1.5 * 1.5, -0.3;
  b << 0.0, 2.0 * std::cos(0.3) * 1.5;
  EXPECT_LT((lin.A - a).norm(), 1e-14);
  EXPECT_LT((lin.B - b).norm(), 1e-14);
  EXPECT_NEAR(lin.f0(0), -0.7, 1e-15);
}

TEST(LinearizeTest, FiniteDifferenceCrossCheckAgrees) {
  Eigen::VectorXd x(2), u(1);
  x << -1.1, 2.0;
  u << 0.4;
  const Linearization ad = Linearize(DampedPendulum{}, x, u);
  const Linearization fd = LinearizeFiniteDifference(DampedPendulum{}, x, u);
  EXPECT_LT(MaxJacobianDifference(ad, fd), 1e-8);
  // The check can fail: a perturbed Jacobian is told apart.
  Linearization wrong = fd;
  wrong.A(1, 0) += 1e-3;
  EXPECT_GT(MaxJacobianDifference(ad, wrong), 1e-4);
}

TEST(LinearizeTest, ConstantComponentsGetZeroRows) {
  const auto f = [](const auto& x, const auto& u) {
    using T = typename std::decay_t<decltype(x)>::Scalar;
    Eigen::Matrix<T, Eigen::Dynamic, 1> out(2);
    out(0) = T(2.0);
    out(1) = x(0) * u(0);
    return out;
  };
  Eigen::VectorXd x(1), u(1);
  x << 3.0;
  u << 4.0;
  const Linearization lin = Linearize(f, x, u);
  EXPECT_EQ(lin.A(0, 0), 0.0);
  EXPECT_EQ(lin.B(0, 0), 0.0);
  EXPECT_EQ(lin.A(1, 0), 4.0);
  EXPECT_EQ(lin.B(1, 0), 3.0);
}

}  // namespace
}  // namespace ampc
