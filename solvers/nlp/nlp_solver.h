#pragma once

/// @file
/// solvers/nlp/: nonlinear programming: the NLP seam (this file, nlp_problem.h), Ipopt
/// behind it, and the "ipopt" QP backend that poses a QP to Ipopt (ipopt_solver.h).
///
/// The NLP backend seam: settings, result and the NlpSolver interface, with an Ipopt
/// backend. Status values are the QP seam's QpStatus (same meanings).

#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include <Eigen/Dense>

#include "ampc/solvers/nlp/nlp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// Settings of an NLP solve. Defaults are deterministic.
struct NlpSettings {
  double tolerance = 1e-8;  ///< Convergence tolerance (Ipopt's tol), > 0.
  /// Absolute tolerance on the constraint violation, > 0.
  double constraint_tolerance = 1e-8;
  int max_iterations = 3000;  ///< Iteration limit, ≥ 1.
  double time_limit_s = std::numeric_limits<double>::infinity();  ///< Wall time, s, > 0.
  /// Initial barrier parameter (Ipopt's mu_init) of a warm-started solve, > 0; a cold
  /// solve starts at Ipopt's default 0.1.
  double warm_start_mu_init = 1e-4;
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

/// A starting point for a warm-started solve: primal and dual, in NlpResult's sign
/// conventions (e.g. a previous solution, shifted by one sample in MPC).
struct NlpWarmStart {
  Eigen::VectorXd x;       ///< n starting point.
  Eigen::VectorXd lambda;  ///< m constraint multipliers (∇f + Jᵀλ + z = 0).
  Eigen::VectorXd z;       ///< n bound multipliers z = z_U − z_L.
};

/// An NLP backend. The public Solve checks the problem's sizes and sparsity
/// coordinates once, then calls the backend's DoSolve. A backend object is persistent:
/// solving again reuses what it set up (Ipopt: one IpoptApplication for all solves).
class NlpSolver {
 public:
  virtual ~NlpSolver() = default;

  virtual std::string_view id() const = 0;  ///< "ipopt".

  /// Solves `problem` from its InitialGuess(). Invalid problems (inconsistent sizes,
  /// coordinates out of range, l > u, an upper-triangle Hessian entry) return
  /// kInvalidInput with the reason in message.
  /// @throws std::invalid_argument for invalid settings.
  NlpResult Solve(const NlpProblem& problem, const NlpSettings& settings);

  /// The same from `warm` (primal and dual) instead of InitialGuess(); sizes that do
  /// not fit the problem (x and z of n, lambda of m) or non-finite entries return
  /// kInvalidInput naming the vector.
  /// @throws std::invalid_argument for invalid settings.
  NlpResult Solve(const NlpProblem& problem, const NlpSettings& settings,
                  const NlpWarmStart& warm);

 protected:
  /// Fill status, x, lambda, z, objective, iterations (and message); the problem,
  /// settings and the warm start (null: from InitialGuess(), zero multipliers) are
  /// valid.
  virtual void DoSolve(const NlpProblem& problem, const NlpSettings& settings,
                       const NlpWarmStart* warm, NlpResult* result) = 0;

 private:
  NlpResult Run(const NlpProblem& problem, const NlpSettings& settings,
                const NlpWarmStart* warm);
};

/// Checks an NLP's sizes, bounds and sparsity coordinates.
/// @return an empty string when valid, else the reason.
std::string ValidateNlpProblem(const NlpProblem& problem);

/// Creates the Ipopt NLP backend (exact Hessian where the problem has one, else
/// L-BFGS; MUMPS). Its IpoptApplication is made at the first solve and reused by every
/// later one; a warm start sets Ipopt's warm_start_init_point with small bound pushes.
std::unique_ptr<NlpSolver> MakeIpoptNlpSolver();

}  // namespace ampc
