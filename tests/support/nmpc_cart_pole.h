#pragma once

// A pendulum on a cart for the NMPC tests, normalized: s = (x, θ, ẋ, θ̇), input a force
// u; nonlinear in θ and θ̇, the input gain depends on θ. p = (g/l, d) with d added to u.

#include <cmath>

#include <Eigen/Dense>

#include "ampc/core/mpc/nmpc.h"
#include "ampc/core/mpc/shooting_dynamics.h"

namespace ampc::testing {

/// The cart-pole's right-hand side (see the file comment).
struct NmpcCartPole {
  /// ṡ = f(s, u; p).
  template <typename T>
  Eigen::Matrix<T, 4, 1> operator()(const Eigen::Matrix<T, 4, 1>& s,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    using std::cos;
    using std::sin;
    const T force = u(0) + T(p(1));
    const T sn = sin(s(1)), cs = cos(s(1));
    const T den = T(2.0) - cs * cs;
    Eigen::Matrix<T, 4, 1> f;
    f(0) = s(2);
    f(1) = s(3);
    f(2) = (force + sn * s(3) * s(3) - T(p(0)) * sn * cs) / den;
    f(3) = (T(2.0 * p(0)) * sn - cs * force - sn * cs * s(3) * s(3)) / den;
    return f;
  }
};

/// Its RK4 shooting dynamics.
using NmpcCartPoleDynamics = AutoDiffRk4Dynamics<NmpcCartPole, 4, 1>;

/// p = (g/l, d).
inline Eigen::VectorXd NmpcCartPoleParams(double d = 0.0) {
  return Eigen::Vector2d(9.81, d);
}

/// Weights, bounds and a soft bound on θ (|θ| ≤ 0.3) over `horizon` intervals.
inline NmpcSettings NmpcCartPoleSettings(int horizon = 15) {
  NmpcSettings s;
  s.horizon = horizon;
  s.state_weight = Eigen::Vector4d(1.0, 50.0, 0.1, 1.0);
  s.terminal_weight = 10.0 * s.state_weight;
  s.input_weight = Eigen::VectorXd::Constant(1, 1e-3);
  s.input_rate_weight = Eigen::VectorXd::Constant(1, 1e-2);
  s.u_min = Eigen::VectorXd::Constant(1, -20.0);
  s.u_max = Eigen::VectorXd::Constant(1, 20.0);
  s.soft_state = 1;
  s.soft_lower = -0.3;
  s.soft_upper = 0.3;
  s.slack_weight = 1e3;
  s.slack_linear_weight = 1.0;
  return s;
}

}  // namespace ampc::testing
