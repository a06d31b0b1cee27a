#pragma once

/// @file
/// The sparse MPC formulation: states kept as variables, the dynamics as equality rows,
/// ordered stage by stage so that the KKT matrix is banded,
/// z = [u_{b(0)}; x_1; ε_1; … ; x_p; ε_p; ε_shared] (u only at a block's first stage,
/// ε_i the per-constraint slacks of stage i). Rows of A:
/// @f$ x_{i+1} - A_i x_i - B_{u,i} u_{b(i)} = B_{v,i} v_i @f$ (with A_0 x_0 moved to the
/// right-hand side), u bounds on u_b, Δu bounds on u_b − u_{b−1} (u_{−1} to the
/// right-hand side), output bounds on C_i x_{i+1} ± ε, and ε ≥ 0. P is block diagonal in
/// the states (2 C_iᵀ W_y,i² C_i) and tridiagonal in the blocked inputs (the Δu
/// weights), so the cost equals J of mpc_problem.h exactly, as in the condensed form.
/// The sparsity pattern holds every entry of A_i, B_{u,i} and C_i (zeros included), so a
/// model update rewrites values only.

#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_layout.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// Builds and updates the sparse QP (CSC P and A of fixed pattern).
class SparseMpcBuilder final : public mpc_internal::MpcBuilderBase {
 public:
  SparseMpcBuilder() : MpcBuilderBase(MpcFormulation::kSparse, "SparseMpcBuilder") {}

  /// Offset of x_{i+1} (i = 0 … p−1) in z.
  int state_offset(int i) const { return x_off_[i]; }
  /// Offset of the move of block b in z.
  int input_offset(int b) const { return move_off_[b]; }

 private:
  void Build() override;
  void UpdateModelParts() override;
  void UpdateVectorParts(const MpcStepData& data) override;
  void ReadPlan(const Eigen::VectorXd& z, MpcPlan* plan) const override;

  std::vector<int> x_off_;
  Eigen::MatrixXd v_;  // the measured disturbances of the last update
  // Positions in the value arrays: per stage, column-major blocks.
  std::vector<int> slot_a_;  // p·nx·nx (stage 0 unused)
  std::vector<int> slot_b_;  // p·nx·nu
  std::vector<int> slot_c_;  // (#y rows)·nx
  std::vector<int> slot_p_;  // p·nx·nx
  Eigen::MatrixXd wc_, ctwc_;
  Eigen::VectorXd w2_, tmp_y_, tmp_x_;
};

}  // namespace ampc
