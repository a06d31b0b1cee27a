#pragma once

/// @file
/// Linearization of a nonlinear right-hand side f(x, u) at an operating point, by
/// forward-mode automatic differentiation (Eigen's AutoDiffScalar), with a central
/// finite-difference cross-check.

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

namespace ampc {

/// Jacobians of f at (x, u): @f[ f(x+\delta x, u+\delta u) \approx f_0 + A\,\delta x +
/// B\,\delta u @f].
struct Linearization {
  Eigen::MatrixXd A;   ///< nf × nx, ∂f/∂x.
  Eigen::MatrixXd B;   ///< nf × nu, ∂f/∂u.
  Eigen::VectorXd f0;  ///< nf, f(x, u).
};

/// The scalar type used for automatic differentiation by Linearize.
using AutoDiffScalar = Eigen::AutoDiffScalar<Eigen::VectorXd>;

/// Exact Jacobians of `f` at (x, u) by automatic differentiation.
/// `f` is a callable templated on the scalar: given `Eigen::Matrix<T, -1, 1>` x and u it
/// returns an `Eigen::Matrix<T, -1, 1>` (a generic lambda or a functor with a template
/// call operator); it is called once with T = AutoDiffScalar.
/// @throws std::invalid_argument when f returns an empty vector.
template <typename F>
Linearization Linearize(const F& f, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  const Eigen::Index nx = x.size();
  const Eigen::Index nu = u.size();
  const Eigen::Index nz = nx + nu;
  using VectorAd = Eigen::Matrix<AutoDiffScalar, Eigen::Dynamic, 1>;
  VectorAd xa(nx);
  VectorAd ua(nu);
  for (Eigen::Index i = 0; i < nx; ++i) {
    xa(i) = AutoDiffScalar(x(i), nz, i);
  }
  for (Eigen::Index i = 0; i < nu; ++i) {
    ua(i) = AutoDiffScalar(u(i), nz, nx + i);
  }
  const VectorAd fa = f(xa, ua);
  if (fa.size() == 0) throw std::invalid_argument("Linearize: f returned no values");
  Linearization lin;
  lin.f0.resize(fa.size());
  lin.A.setZero(fa.size(), nx);
  lin.B.setZero(fa.size(), nu);
  for (Eigen::Index r = 0; r < fa.size(); ++r) {
    lin.f0(r) = fa(r).value();
    const Eigen::VectorXd& d = fa(r).derivatives();
    // A component that does not depend on x or u carries an empty derivative vector.
    if (d.size() == nz) {
      lin.A.row(r) = d.head(nx).transpose();
      lin.B.row(r) = d.tail(nu).transpose();
    } else if (d.size() != 0) {
      throw std::logic_error("Linearize: derivative vector of unexpected size");
    }
  }
  return lin;
}

/// The same Jacobians by central finite differences with step h·max(1, |z_i|), for
/// cross-checking. `f` is called with T = double.
template <typename F>
Linearization LinearizeFiniteDifference(const F& f, const Eigen::VectorXd& x,
                                        const Eigen::VectorXd& u, double h = 1e-6) {
  Linearization lin;
  lin.f0 = f(x, u);
  const Eigen::Index nf = lin.f0.size();
  lin.A.resize(nf, x.size());
  lin.B.resize(nf, u.size());
  Eigen::VectorXd xp = x;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double step = h * std::max(1.0, std::abs(x(i)));
    xp(i) = x(i) + step;
    const Eigen::VectorXd fp = f(xp, u);
    xp(i) = x(i) - step;
    const Eigen::VectorXd fm = f(xp, u);
    xp(i) = x(i);
    lin.A.col(i) = (fp - fm) / (2.0 * step);
  }
  Eigen::VectorXd up = u;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double step = h * std::max(1.0, std::abs(u(i)));
    up(i) = u(i) + step;
    const Eigen::VectorXd fp = f(x, up);
    up(i) = u(i) - step;
    const Eigen::VectorXd fm = f(x, up);
    up(i) = u(i);
    lin.B.col(i) = (fp - fm) / (2.0 * step);
  }
  return lin;
}

/// Largest absolute difference between the Jacobians of two linearizations, scaled by
/// max(1, |entry|) of the first: the figure a finite-difference cross-check compares.
/// @throws std::invalid_argument when the sizes differ.
inline double MaxJacobianDifference(const Linearization& a, const Linearization& b) {
  if (a.A.rows() != b.A.rows() || a.A.cols() != b.A.cols() || a.B.cols() != b.B.cols()) {
    throw std::invalid_argument("MaxJacobianDifference: linearizations differ in size");
  }
  const auto scaled = [](const Eigen::MatrixXd& p, const Eigen::MatrixXd& q) {
    if (p.size() == 0) return 0.0;
    return ((p - q).array().abs() / p.array().abs().max(1.0)).maxCoeff();
  };
  return std::max(scaled(a.A, b.A), scaled(a.B, b.B));
}

}  // namespace ampc
