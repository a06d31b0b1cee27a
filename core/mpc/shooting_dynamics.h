#pragma once

/// @file
/// Discrete dynamics for direct multiple shooting, s⁺ = F(s, u; p), with the exact
/// first and second derivatives a nonlinear MPC and an extended Kalman filter need, and
/// an implementation that integrates a continuous right-hand side templated on the
/// scalar type by RK4 and differentiates it with Eigen's AutoDiffScalar (nested once for
/// the second derivatives).

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace ampc {

/// Discrete dynamics s⁺ = F(s, u; p) over one shooting interval: nx states, nu inputs
/// and a parameter vector p that is not differentiated (model constants, an estimated
/// disturbance). A const description: safe to share between threads.
class ShootingDynamics {
 public:
  virtual ~ShootingDynamics() = default;

  /// Number of states nx ≥ 1.
  /// @return nx.
  virtual int nx() const = 0;
  /// Number of inputs nu ≥ 1.
  /// @return nu.
  virtual int nu() const = 0;
  /// Length of the interval F integrates over, s.
  /// @return h > 0.
  virtual double interval() const = 0;

  /// F(s, u; p) and, when `jacobian` is not null, its Jacobian ∂F/∂[s; u].
  /// @param s state (nx).
  /// @param u input (nu).
  /// @param p parameters (as the implementation defines them).
  /// @param next F(s, u; p) (nx), resized.
  /// @param jacobian null, or ∂F/∂[s; u] (nx × (nx + nu)), resized.
  virtual void Evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                        const Eigen::VectorXd& p, Eigen::VectorXd* next,
                        Eigen::MatrixXd* jacobian) const = 0;

  /// The Hessian of the weighted sum λᵀF with respect to z = [s; u]:
  /// @f[ H = \sum_i \lambda_i \nabla^2_z F_i(s, u; p) @f].
  /// @param s state (nx).
  /// @param u input (nu).
  /// @param p parameters.
  /// @param lambda weights (nx).
  /// @param hessian H ((nx + nu) × (nx + nu), symmetric), resized.
  virtual void WeightedHessian(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                               const Eigen::VectorXd& p, const Eigen::VectorXd& lambda,
                               Eigen::MatrixXd* hessian) const = 0;
};

/// ShootingDynamics that integrate ṡ = f(s, u; p) over `interval` by `substeps` steps
/// of the classical Runge–Kutta method (RK4), u held, with exact derivatives by
/// forward-mode automatic differentiation: first order with
/// AutoDiffScalar<Matrix<double, NX+NU, 1>>, second order with that type nested in
/// itself (forward over forward), all fixed-size (no allocation per evaluation).
///
/// `Rhs` is a copyable callable with a call operator templated on the scalar T:
/// `Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& s,
///  const Eigen::Matrix<T, NU, 1>& u, const Eigen::VectorXd& p) const`, written with
/// `using std::sin;` (etc.) so that the AutoDiff overloads are found, and constants
/// converted with T(c).
template <typename Rhs, int NX, int NU>
class AutoDiffRk4Dynamics final : public ShootingDynamics {
 public:
  static constexpr int kNz = NX + NU;  ///< Size of z = [s; u].

  /// @param rhs the continuous right-hand side f.
  /// @param interval the interval h, s, > 0.
  /// @param substeps RK4 steps per interval, ≥ 1.
  /// @throws std::invalid_argument for h ≤ 0 or substeps < 1.
  AutoDiffRk4Dynamics(Rhs rhs, double interval, int substeps)
      : rhs_(std::move(rhs)), interval_(interval), substeps_(substeps) {
    if (!(interval > 0.0) || !std::isfinite(interval)) {
      throw std::invalid_argument("AutoDiffRk4Dynamics: interval must be > 0");
    }
    if (substeps < 1) {
      throw std::invalid_argument("AutoDiffRk4Dynamics: substeps must be >= 1");
    }
  }

  int nx() const override { return NX; }
  int nu() const override { return NU; }
  double interval() const override { return interval_; }

  /// The right-hand side.
  /// @return f.
  const Rhs& rhs() const { return rhs_; }

  /// F(s, u; p) in any scalar type: `substeps` RK4 steps over the interval.
  /// @param s state.
  /// @param u input (held).
  /// @param p parameters.
  /// @return the state after the interval.
  template <typename T>
  Eigen::Matrix<T, NX, 1> Step(const Eigen::Matrix<T, NX, 1>& s,
                               const Eigen::Matrix<T, NU, 1>& u,
                               const Eigen::VectorXd& p) const {
    const double dt = interval_ / substeps_;
    const T half(0.5 * dt);
    const T full(dt);
    const T sixth(dt / 6.0);
    const T two(2.0);
    Eigen::Matrix<T, NX, 1> x = s;
    for (int i = 0; i < substeps_; ++i) {
      const Eigen::Matrix<T, NX, 1> k1 = rhs_(x, u, p);
      const Eigen::Matrix<T, NX, 1> k2 =
          rhs_(Eigen::Matrix<T, NX, 1>(x + half * k1), u, p);
      const Eigen::Matrix<T, NX, 1> k3 =
          rhs_(Eigen::Matrix<T, NX, 1>(x + half * k2), u, p);
      const Eigen::Matrix<T, NX, 1> k4 =
          rhs_(Eigen::Matrix<T, NX, 1>(x + full * k3), u, p);
      x = x + sixth * (k1 + two * k2 + two * k3 + k4);
    }
    return x;
  }

  void Evaluate(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                const Eigen::VectorXd& p, Eigen::VectorXd* next,
                Eigen::MatrixXd* jacobian) const override {
    CheckSizes(s, u);
    if (jacobian == nullptr) {
      *next = Step<double>(s, u, p);
      return;
    }
    using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNz, 1>>;
    Eigen::Matrix<Ad, NX, 1> sa;
    Eigen::Matrix<Ad, NU, 1> ua;
    for (int i = 0; i < NX; ++i) sa(i) = Ad(s(i), kNz, i);
    for (int i = 0; i < NU; ++i) ua(i) = Ad(u(i), kNz, NX + i);
    const Eigen::Matrix<Ad, NX, 1> f = Step<Ad>(sa, ua, p);
    next->resize(NX);
    jacobian->resize(NX, kNz);
    for (int i = 0; i < NX; ++i) {
      (*next)(i) = f(i).value();
      jacobian->row(i) = f(i).derivatives().transpose();
    }
  }

  void WeightedHessian(const Eigen::VectorXd& s, const Eigen::VectorXd& u,
                       const Eigen::VectorXd& p, const Eigen::VectorXd& lambda,
                       Eigen::MatrixXd* hessian) const override {
    CheckSizes(s, u);
    if (lambda.size() != NX) {
      throw std::invalid_argument("AutoDiffRk4Dynamics: lambda has the wrong size");
    }
    using Inner = Eigen::AutoDiffScalar<Eigen::Matrix<double, kNz, 1>>;
    using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, kNz, 1>>;
    const auto seed = [](double value, int index) {
      Outer v;
      v.value() = Inner(value, kNz, index);
      for (int j = 0; j < kNz; ++j) v.derivatives()(j) = Inner(j == index ? 1.0 : 0.0);
      return v;
    };
    Eigen::Matrix<Outer, NX, 1> sa;
    Eigen::Matrix<Outer, NU, 1> ua;
    for (int i = 0; i < NX; ++i) sa(i) = seed(s(i), i);
    for (int i = 0; i < NU; ++i) ua(i) = seed(u(i), NX + i);
    const Eigen::Matrix<Outer, NX, 1> f = Step<Outer>(sa, ua, p);
    hessian->setZero(kNz, kNz);
    for (int i = 0; i < NX; ++i) {
      if (lambda(i) == 0.0) continue;
      for (int a = 0; a < kNz; ++a) {
        hessian->row(a) += lambda(i) * f(i).derivatives()(a).derivatives().transpose();
      }
    }
    // Forward over forward gives both triangles; symmetrize the rounding.
    *hessian = 0.5 * (*hessian + hessian->transpose()).eval();
  }

 private:
  static void CheckSizes(const Eigen::VectorXd& s, const Eigen::VectorXd& u) {
    if (s.size() != NX || u.size() != NU) {
      throw std::invalid_argument("AutoDiffRk4Dynamics: expected s of " +
                                  std::to_string(NX) + " and u of " + std::to_string(NU) +
                                  ", got " + std::to_string(s.size()) + " and " +
                                  std::to_string(u.size()));
    }
  }

  Rhs rhs_;
  double interval_;
  int substeps_;
};

}  // namespace ampc
