#pragma once

/// @file
/// The stage-wise MPC formulation: the MPC QP of mpc_problem.h as a StageQp
/// (solvers/qp/stage_qp.h) over the augmented state x̃_k = [x_k; u_{k−1}], flattened with
/// its QpStageStructure so that a backend can exploit the stages (ipm's Riccati
/// engine) while every other backend solves it as a sparse QP.
///
/// Stages k = 0 … p (N = p), x̃_0 = [x_0; u_{−1}] given. The input of stage k < p is
/// [u_k; ε_k]: u_k only when a block starts at k (move blocking as in the sparse
/// builder: one input per block; inside a block the input is carried in x̃), ε_k the
/// per-constraint slacks of the output bounds on y_{k+1}. Dynamics:
/// @f[ \tilde x_{k+1} = \begin{bmatrix} A_k & h_k B_{u,k} \\ 0 & h_k I \end{bmatrix}
///     \tilde x_k + \begin{bmatrix} s_k B_{u,k} & 0 \\ s_k I & 0 \end{bmatrix}
///     \begin{bmatrix} u_k \\ \varepsilon_k \end{bmatrix}
///     + \begin{bmatrix} B_{v,k} v_k \\ 0 \end{bmatrix} @f]
/// with s_k = 1, h_k = 0 at a block start and s_k = 0, h_k = 1 inside a block. Costs:
/// the output term of y_k on stage k ≥ 1 (Q on x_k: 2 C_{k−1}ᵀ W_y² C_{k−1}), the input
/// term of u_k on stage k (on the input, or on x̃'s u part inside a block), the Δu term
/// ‖W_Δu (u_k − u_{k−1})‖² on a block's first stage (R, S and Q of x̃'s u part), the
/// slack terms on R and r. Rows of stage k: the input bounds (u bounds, ε ≥ 0), then
/// its general rows, the Δu bounds u_k − u_{k−1} (D u − C x̃) and the output bounds on
/// y_{k+1} = C_k x_{k+1} + D_{v,k} v_{k+1} written through the dynamics of stage k,
/// C_k (A_k x_k + B_{u,k} u) ± ε, so that each row stays inside one stage. The
/// objective equals J of mpc_problem.h, as in the condensed and sparse forms.
///
/// Slack modes: MpcSlackMode::kPerConstraint only (a slack shared by several stages,
/// kPerOutput or kSingle, couples stages): Setup throws std::invalid_argument naming
/// slack_mode when such a problem has soft bounds.

#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_layout.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/stage_qp.h"

namespace ampc {

/// Builds and updates the stage-wise QP (a flattened StageQp: CSC P and A of fixed
/// pattern, QpProblem::stages set).
class StagewiseMpcBuilder final : public MpcQpBuilder {
 public:
  MpcFormulation formulation() const override { return MpcFormulation::kStagewise; }
  void Setup(const MpcProblem& problem, const MpcStepData& data) override;
  bool Update(const MpcStepData& data) override;
  const QpProblem& qp() const override { return qp_; }
  void ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const override;
  void ShiftSolution(const Eigen::VectorXd& z, const Eigen::VectorXd& y,
                     Eigen::VectorXd* z_next, Eigen::VectorXd* y_next) const override;
  int num_slacks() const override { return layout_.ns; }

  /// The stage-wise QP of the last update (qp() is its flattening).
  const StageQp& stage_qp() const { return sqp_; }
  /// Offset of x̃_k = [x_k; u_{k−1}] (k = 1 … p) in z.
  int state_offset(int k) const { return qp_.stages->x_offset[k]; }
  /// Offset of the move of block b in z.
  int input_offset(int b) const { return move_off_[b]; }

 private:
  void Build();
  void WriteModelParts();
  void WriteVectorParts(const MpcStepData& data);

  MpcProblem problem_;
  mpc_internal::MpcLayout layout_;
  StageQp sqp_;
  QpProblem qp_;
  std::vector<MpcStageModel> models_;
  Eigen::VectorXd u_prev_;
  Eigen::MatrixXd v_;  // the measured disturbances of the last update
  bool is_setup_ = false;
  std::vector<char> starts_;            // p: whether a block starts at stage k
  std::vector<int> y_first_, y_num_;    // p: the layout's output rows of stage k
  std::vector<int> du_first_, du_num_;  // nb: the layout's Δu rows of block b
  std::vector<int> u_bounds_;           // p: 1 when stage k has input bound rows
  std::vector<int> move_off_;           // nb: offset of block b's move in z
  std::vector<int> slack_off_;          // ns: offset of slack s in z
  std::vector<int> slack_col_;          // ns: column of slack s in its stage's input
  std::vector<int> var_shift_;          // warm start: variable to take, −1: zero
  std::vector<int> row_shift_;
  Eigen::MatrixXd wc_;
  Eigen::VectorXd w2_, tmp_y_, tmp_x_, tmp_u_;
  mutable Eigen::VectorXd pz_;
};

}  // namespace ampc
