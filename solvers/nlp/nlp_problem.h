#pragma once

/// @file
/// The smooth nonlinear program an NLP backend takes (the twin of QpProblem for
/// nonlinear MPC):
/// @f[ \min_x f(x) \quad\text{s.t.}\quad x_l \le x \le x_u,\; g_l \le g(x) \le g_u @f]
/// with f: ℝⁿ → ℝ and g: ℝⁿ → ℝᵐ twice continuously differentiable. Equalities are rows
/// with g_l = g_u; ±∞ (or |v| ≥ kQpInfinity) means no bound.

#include <vector>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// Coordinates of the nonzeros of a sparse matrix (0-based), in the order the values
/// are passed. Repeated (row, col) pairs are summed.
struct NlpSparsity {
  std::vector<int> rows;  ///< Row of each nonzero.
  std::vector<int> cols;  ///< Column of each nonzero.

  /// Number of nonzeros.
  int nonzeros() const { return static_cast<int>(rows.size()); }
};

/// An NLP, described by callbacks. Implementations must be consistent: the values of
/// JacobianValues and HessianValues follow the coordinates of JacobianStructure and
/// HessianStructure. Methods are const: the problem is a description, the solver owns
/// the iteration state.
class NlpProblem {
 public:
  virtual ~NlpProblem() = default;

  virtual int num_variables() const = 0;    ///< n ≥ 1.
  virtual int num_constraints() const = 0;  ///< m ≥ 0.

  /// Fills x_l, x_u (n) and g_l, g_u (m); the vectors come sized.
  virtual void Bounds(Eigen::Ref<Eigen::VectorXd> x_lower,
                      Eigen::Ref<Eigen::VectorXd> x_upper,
                      Eigen::Ref<Eigen::VectorXd> g_lower,
                      Eigen::Ref<Eigen::VectorXd> g_upper) const = 0;

  /// The starting point (n).
  virtual Eigen::VectorXd InitialGuess() const = 0;

  /// f(x).
  virtual double Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const = 0;

  /// ∇f(x) (n) into `gradient`.
  virtual void Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                        Eigen::Ref<Eigen::VectorXd> gradient) const = 0;

  /// g(x) (m) into `g`.
  virtual void Constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                           Eigen::Ref<Eigen::VectorXd> g) const = 0;

  /// Coordinates of the nonzeros of the m × n Jacobian ∂g/∂x (constant over x).
  virtual NlpSparsity JacobianStructure() const = 0;

  /// The Jacobian's values at x, one per coordinate of JacobianStructure().
  virtual void JacobianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                              Eigen::Ref<Eigen::VectorXd> values) const = 0;

  /// Whether HessianStructure/HessianValues are implemented; if not, the solver uses a
  /// quasi-Newton (limited-memory BFGS) approximation.
  virtual bool HasHessian() const { return false; }

  /// Coordinates of the nonzeros of the LOWER triangle (row ≥ col) of the n × n Hessian
  /// of the Lagrangian.
  virtual NlpSparsity HessianStructure() const { return {}; }

  /// Values of @f$ \sigma \nabla^2 f(x) + \sum_i \lambda_i \nabla^2 g_i(x) @f$ at the
  /// coordinates of HessianStructure(); λ has size m.
  virtual void HessianValues(const Eigen::Ref<const Eigen::VectorXd>& /*x*/,
                             double /*sigma*/,
                             const Eigen::Ref<const Eigen::VectorXd>& /*lambda*/,
                             Eigen::Ref<Eigen::VectorXd> /*values*/) const {}
};

}  // namespace ampc
