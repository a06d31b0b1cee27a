#pragma once

/// @file
/// solvers/admm/: the "admm" backend, one class behind the QP seam
/// (MakeQpSolver("admm")), for large sparse QPs where a moderate accuracy is enough.
///
/// The "admm" QP backend: the operator-splitting method of OSQP (Stellato et al. 2020,
/// "OSQP: an operator splitting solver for quadratic programs"), written for ampc.
///
/// Each iteration solves the quasi-definite KKT system
/// @f[ \begin{bmatrix} P + \sigma I & A^T \\ A & -R^{-1} \end{bmatrix}
///     \begin{bmatrix} \tilde x \\ \nu \end{bmatrix} =
///     \begin{bmatrix} \sigma x - q \\ z - R^{-1} y \end{bmatrix},\qquad
///     R = \operatorname{diag}(\rho_i), @f]
/// factorized once by a sparse LDLᵀ (SuiteSparse LDL, AMD ordering), followed by the
/// over-relaxed projection of z onto [l, u] and the multiplier step. The data are Ruiz
/// equilibrated (settings().admm.scaling_iterations) with cost scaling; ρ is per row
/// (1e3·ρ on equality rows) and adapted from the ratio of the scaled primal and dual
/// residuals (settings().admm.adaptive_rho). Termination: absolute + relative tolerances
/// (eps_abs, eps_rel) checked every 5 iterations; primal and dual infeasibility
/// certificates as in OSQP §3.4 with ε = 1e-6 (OSQP: 1e-4, which certified the feasible
/// PRIMALC5, HUESTIS and HUES-MOD of Maros–Meszaros infeasible or unbounded). Polishing
/// (settings().admm.polish) solves the equality-constrained QP on the guessed active set
/// with iterative refinement, first when the residuals come within 10³, 10², 10 times the
/// tolerance and again at convergence: a polished point is accepted only when it meets
/// the tolerances with multipliers of the right sign. Certificates must hold at 4
/// consecutive checks. settings().time_limit_s bounds the Solve (not Setup): it is
/// checked every iteration, and no refactorization (ρ update, polish) is started that the
/// last factorization time says would overrun it. Solve does not allocate after the first
/// solve of a Setup.
///
/// Sparsity: the symbolic analysis is done once in Setup; UpdateVectors rescales q, l,
/// u (a numeric refactorization only when a row changes between equality and
/// inequality); UpdateMatrices recomputes the scaling and refactorizes numerically when
/// the nonzero pattern is unchanged (a dense matrix whose new nonzeros fall outside the
/// first pattern triggers a new Setup).

#include <memory>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// The OSQP-style ADMM backend (id "admm"); takes dense or sparse storage.
class AdmmSolver : public QpSolver {
 public:
  AdmmSolver();
  ~AdmmSolver() override;
  AdmmSolver(const AdmmSolver&) = delete;
  AdmmSolver& operator=(const AdmmSolver&) = delete;

  std::string_view id() const override { return "admm"; }

  /// The step size ρ in use (after adaptation), in the scaled problem; NaN before Setup.
  double rho() const;
  /// Number of numeric LDLᵀ factorizations since Setup (ρ updates, polishing, updates).
  int factorizations() const;

 protected:
  void DoSetup() override;
  void DoUpdateVectors() override;
  void DoUpdateMatrices() override;
  void DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) override;
  void DoSolve(QpResult* result) override;

 private:
  struct Workspace;
  std::unique_ptr<Workspace> w_;
};

/// Creates the "admm" backend (the registry's factory).
std::unique_ptr<QpSolver> MakeAdmmSolver();

}  // namespace ampc
