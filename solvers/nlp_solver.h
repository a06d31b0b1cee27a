#pragma once

/// @file
/// The NLP backend seam: settings, result and the NlpSolver interface, with an Ipopt
/// backend. Status values are the QP seam's QpStatus (same meanings).

#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Dense>

#include "ampc/solvers/nlp_problem.h"
#include "ampc/solvers/qp_solver.h"

namespace ampc {

/// Settings of an NLP solve. Defaults are deterministic.
struct NlpSettings {
  double tolerance = 1e-8;  ///< Convergence tolerance (Ipopt's tol), > 0.
  /// Absolute tolerance on the constraint violation, > 0.
  double constraint_tolerance = 1e-8;
  int max_iterations = 3000;  ///< Iteration limit, ≥ 1.
  double time_limit_s = std::numeric_limits<double>::infinity();  ///< Wall time, s, > 0.
  /// Use the quasi-Newton approximation even when the problem has a Hessian.
  bool quasi_newton = false;
  bool verbose = false;  ///< Backend prints its progress.

  /// @throws std::invalid_argument naming the first field out of range.
  void Validate() const;
};

/// What an NLP solve produced.
struct NlpResult {
  QpStatus status = QpStatus::kNotSolved;  ///< The outcome (the QP statuses).
  std::string message;                     ///< Reason for failures, else empty.
  Eigen::VectorXd x;                       ///< n solution.
  /// m constraint multipliers, signed so that ∇f + Jᵀλ + z = 0 (λ > 0 on active upper
  /// bounds of g, < 0 on lower).
  Eigen::VectorXd lambda;
  /// n bound multipliers z = z_U − z_L (> 0 on active upper bounds of x).
  Eigen::VectorXd z;
  double objective = std::numeric_limits<double>::quiet_NaN();             ///< f(x).
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();  ///< ∞-norm.
  int iterations = 0;         ///< Ipopt iterations.
  double solve_time_s = 0.0;  ///< Wall time of the solve, s.
};

/// An NLP backend. The public Solve checks the problem's sizes and sparsity
/// coordinates once, then calls the backend's DoSolve.
class NlpSolver {
 public:
  virtual ~NlpSolver() = default;

  virtual std::string_view id() const = 0;  ///< "ipopt".

  /// Solves `problem` from its InitialGuess(). Invalid problems (inconsistent sizes,
  /// coordinates out of range, l > u, an upper-triangle Hessian entry) return
  /// kInvalidInput with the reason in message.
  /// @throws std::invalid_argument for invalid settings.
  NlpResult Solve(const NlpProblem& problem, const NlpSettings& settings);

 protected:
  /// Fill status, x, lambda, z, objective, iterations (and message); the problem and
  /// settings are valid.
  virtual void DoSolve(const NlpProblem& problem, const NlpSettings& settings,
                       NlpResult* result) = 0;
};

/// Checks an NLP's sizes, bounds and sparsity coordinates.
/// @return an empty string when valid, else the reason.
std::string ValidateNlpProblem(const NlpProblem& problem);

/// Creates the Ipopt NLP backend (exact Hessian where the problem has one, else
/// L-BFGS; MUMPS).
std::unique_ptr<NlpSolver> MakeIpoptNlpSolver();

}  // namespace ampc
