#pragma once

/// @file
/// The real-time iteration's QP as a stage-wise QP (solvers/qp/stage_qp.h): one
/// Gauss–Newton SQP step of the multiple-shooting NLP of nmpc.h at a linearization point
/// w̄ (the shifted previous plan), in the step Δw = w − w̄, held stage by stage so that
/// every QP backend solves it as a sparse QP and ipm's Riccati engine by its recursion.
///
/// The Δu rate term ‖u_k − u_{k−1}‖²_{R_Δ} couples neighbouring inputs, and the Riccati
/// engine takes only within-stage cost blocks; so the state of stage k carries the
/// previous input step, and the soft bound's slack is an input:
/// @f[ \tilde x_k = \begin{bmatrix} \Delta s_k \\ \Delta u_{k-1} \end{bmatrix},\quad
///     v_k = \begin{bmatrix} \Delta u_k \\ \Delta\varepsilon_k \end{bmatrix}\;(k < N),
///     \qquad \tilde x_N = \begin{bmatrix} \Delta s_N \\ \Delta\varepsilon_N
///     \end{bmatrix}, @f]
/// with the last interval's input also carrying Δε_N into x̃_N (v_{N−1} =
/// [Δu; Δε_{N−1}; Δε_N]); without a soft bound the slacks are absent. x̃_0 = [ŝ − s̄_0; 0]
/// is given (u_{−1} is data). Dynamics rows, with A_k, B_k the Jacobians ∂F/∂s, ∂F/∂u at
/// (s̄_k, ū_k) and e_k = F(s̄_k, ū_k; p) − s̄_{k+1}:
/// @f[ \Delta s_{k+1} - A_k \Delta s_k - B_k \Delta u_k = e_k,\qquad
///     \tilde x_{k+1}[\text{carried}] - v_k[\text{carried}] = 0, @f]
/// an identity block on x̃_{k+1}. Costs (the NLP's cost is quadratic, so its Hessian is
/// the Gauss–Newton one): on stage k, 2Q on Δs_k (2Q_N on the last), 2(R + R_Δ) on Δu_k,
/// 2R_Δ on x̃_k's Δu_{k−1} with the cross term −2R_Δ, 2ρ_ε on each slack; the gradients
/// 2Q(s̄_k − s^ref), 2Rū_k + 2R_Δ(ū_k − ū_{k−1}) on Δu_k, −2R_Δ(ū_k − ū_{k−1}) on
/// Δu_{k−1}, 2ρ_ε ε̄_k + ρ₁ on Δε_k (ū_{−1} = u_{−1}). Bounds: u_min − ū_k ≤ Δu_k ≤
/// u_max − ū_k and Δε_k ≥ −ε̄_k as input bounds (present when an input bound is finite
/// or the bound is soft); the soft bound on state i as two general rows per stage,
/// Δs_{k,i} − Δε_k ≤ b̄ − (s̄_{k,i} − ε̄_k) and Δs_{k,i} + Δε_k ≥ b̲ − (s̄_{k,i} + ε̄_k)
/// (on stage N through x̃_N's slack). The optimum is the Δw of the sparse form (the same
/// convex QP in other variables).
///
/// The pattern is fixed at construction (every entry of every stage block); Update
/// rewrites values only, without allocating, and the QP backend then takes
/// QpSolver::UpdateMatrices and QpSolver::UpdateVectors.

#include <Eigen/Dense>

#include "ampc/core/mpc/nmpc.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/stage_qp.h"

namespace ampc {

/// The stage-wise QP of one real-time iteration (the file comment).
class RtiStagewiseQp {
 public:
  /// The pattern for `nlp` (its sizes, bounds and soft bound), with zero values.
  /// @param nlp the NLP (kept by reference: must outlive this object).
  explicit RtiStagewiseQp(const MultipleShootingNlp& nlp);

  /// Writes the QP of the step at w̄ = `w` for the NLP's current data (SetData):
  /// values only, no allocation.
  /// @param w the linearization point w̄ (the NLP's n).
  /// @throws std::invalid_argument when w has the wrong size.
  void Update(const Eigen::VectorXd& w);

  /// The flattened QP (QpProblem::stages set).
  /// @return the QP.
  const QpProblem& qp() const { return qp_; }
  /// The stage-wise QP of the last Update.
  /// @return the stages.
  const StageQp& stage_qp() const { return sqp_; }

  /// The NLP step Δw of a QP solution z.
  /// @param z the QP's solution (qp().n()).
  /// @param dw Δw (the NLP's n), resized only when its size differs.
  void Step(const Eigen::VectorXd& z, Eigen::VectorXd* dw) const;
  /// The NLP's constraint multipliers from the QP's: those of the dynamics and of the
  /// soft-bound rows; the initial-state rows (eliminated here) get 0.
  /// @param y the QP's multipliers (qp().m()).
  /// @param lambda the NLP's (its m), resized only when its size differs.
  void Multipliers(const Eigen::VectorXd& y, Eigen::VectorXd* lambda) const;
  /// The NLP's objective at w, as MultipleShootingNlp::Objective, without allocating.
  /// @param w a point (the NLP's n).
  /// @return the objective.
  double Objective(const Eigen::VectorXd& w) const;

 private:
  const MultipleShootingNlp& nlp_;
  int nx_, nu_, n_, ns_;  // ns_: 1 with a soft bound, else 0
  bool input_bounds_;     // input bound rows present
  StageQp sqp_;
  QpProblem qp_;
  Eigen::VectorXd s_, u_, next_;  // F's arguments and value
  Eigen::MatrixXd jac_;           // ∂F/∂[s; u]
};

}  // namespace ampc
