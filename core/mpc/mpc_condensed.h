#pragma once

/// @file
/// The condensed MPC formulation (paper eq. 21–22, 25): the states are eliminated and
/// the QP is dense over the blocked moves and the slacks, z = [Δu_0 … Δu_{m−1}; ε].
/// With the stacked predictions
/// @f[ Y = S_x x_0 + S_{u-1} u_{-1} + S_u \Delta U + Y_v, @f]
/// (S_x, S_{u−1}, S_u as eq. 22 for the time-varying models, S_u keeping only the
/// columns of the blocks' first moves, Y_v the measured-disturbance response) the cost
/// J of mpc_problem.h is @f$ \tfrac12 z^T P z + q^T z + r @f$ with
/// @f$ P = 2(S_u^T W_y^2 S_u + T^T W_u^2 T + W_{\Delta u}^2) \oplus 2\rho_\varepsilon I
/// @f$. Rows of A: u bounds per block (cumulative sums of the moves), Δu bounds, output
/// bounds (rows of S_u, ± the slack when soft), ε ≥ 0.

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_layout.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// Builds and updates the condensed QP (dense P and A).
class CondensedMpcBuilder final : public mpc_internal::MpcBuilderBase {
 public:
  CondensedMpcBuilder()
      : MpcBuilderBase(MpcFormulation::kCondensed, "CondensedMpcBuilder") {}

  /// S_x of eq. 22 for the current models: (p·ny) × nx.
  const Eigen::MatrixXd& Sx() const { return sx_; }
  /// S_{u−1} of eq. 22: (p·ny) × nu.
  const Eigen::MatrixXd& Su1() const { return su1_; }
  /// S_u of eq. 22 restricted to the blocked moves: (p·ny) × (m·nu).
  const Eigen::MatrixXd& Su() const { return su_; }
  /// The free response S_x x_0 + S_{u−1} u_{−1} + Y_v of the last update: p·ny.
  const Eigen::VectorXd& free_response() const { return y_free_; }

 private:
  void Build() override;
  void UpdateModelParts() override;
  void UpdateVectorParts(const MpcStepData& data) override;
  void ReadPlan(const Eigen::VectorXd& z, MpcPlan* plan) const override;

  int nd_ = 0;  // m·nu moves
  Eigen::MatrixXd sx_, su1_, su_;
  Eigen::MatrixXd phi_, psi_, gam_, phi_next_, psi_next_, gam_next_;
  Eigen::MatrixXd ca_, ca_next_;  // C A^k (one model for all stages), ny × nx
  Eigen::MatrixXd markov_;  // [G_0 … G_p], G_k = Σ_{l<k} C A^l B, ny × (p+1)·nu
  Eigen::VectorXd xv_, xv_next_, y_v_, y_free_, err_, wy2_;
  Eigen::MatrixXd hc_;   // constant part of the Hessian (u and Δu weights)
  Eigen::MatrixXd wsu_;  // W_y² S_u
  mutable Eigen::VectorXd ystack_;
};

}  // namespace ampc
