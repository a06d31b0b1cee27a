#pragma once

/// @file
/// The stage-wise (optimal-control) QP, held stage by stage the way HPIPM's `ocp_qp`
/// holds it, and its flattening into the seam's QpProblem. Stages k = 0 … N, with
/// states x_k (n_x,k) and inputs u_k (n_u,k; n_u,N = 0):
/// @f[ \min \sum_{k=0}^{N} \tfrac12 \begin{bmatrix} x_k \\ u_k \end{bmatrix}^T
///     \begin{bmatrix} Q_k & S_k^T \\ S_k & R_k \end{bmatrix}
///     \begin{bmatrix} x_k \\ u_k \end{bmatrix} + q_k^T x_k + r_k^T u_k + c @f]
/// subject to x_{k+1} = A_k x_k + B_k u_k + b_k (k < N), x_0 given,
/// x_min,k ≤ x_k ≤ x_max,k, u_min,k ≤ u_k ≤ u_max,k and
/// g_min,k ≤ C_k x_k + D_k u_k ≤ g_max,k. An empty bound vector means no such rows;
/// ±∞ entries (|v| ≥ kQpInfinity) mean that side is free.
///
/// Flattened (StageQp::ToQpProblem), x_0 is eliminated and the variables are ordered
/// stage by stage, z = [u_0; x_1; u_1; …; x_N]; the rows of A stage by stage too:
/// stage k's bound rows (x_k then u_k, identity rows), its general rows, then the
/// dynamics rows x_{k+1} − A_k x_k − B_k u_k = b_k (A_0 x_0 moved to the right-hand
/// side). Every entry of every stage block is in the sparsity pattern (zeros included),
/// so new values of the same sizes rewrite values only (StageQp::WriteValues). The QP
/// carries a QpStageStructure that names these blocks: a backend that exploits the
/// stages (ipm's Riccati engine) reads them from it; every other backend solves the
/// flattened QP as any other.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc {

/// One stage of a StageQp. Sizes: n_x = Q.rows(), n_u = R.rows(); the dynamics
/// matrices are absent (0 rows) on the last stage.
struct StageQpStage {
  Eigen::MatrixXd Q;  ///< n_x × n_x, symmetric.
  Eigen::MatrixXd S;  ///< n_u × n_x (cross term).
  Eigen::MatrixXd R;  ///< n_u × n_u, symmetric.
  Eigen::VectorXd q;  ///< n_x.
  Eigen::VectorXd r;  ///< n_u.

  Eigen::MatrixXd A;  ///< n_x,k+1 × n_x (empty on the last stage).
  Eigen::MatrixXd B;  ///< n_x,k+1 × n_u (empty on the last stage).
  Eigen::VectorXd b;  ///< n_x,k+1 (empty on the last stage).

  Eigen::VectorXd x_min;  ///< n_x, or empty (no state bounds).
  Eigen::VectorXd x_max;  ///< n_x, or empty (no state bounds).
  Eigen::VectorXd u_min;  ///< n_u, or empty (no input bounds).
  Eigen::VectorXd u_max;  ///< n_u, or empty (no input bounds).

  Eigen::MatrixXd C;      ///< n_g × n_x (n_g ≥ 0 general rows).
  Eigen::MatrixXd D;      ///< n_g × n_u.
  Eigen::VectorXd g_min;  ///< n_g, lower bounds of the general rows.
  Eigen::VectorXd g_max;  ///< n_g, upper bounds of the general rows.

  int nx() const { return static_cast<int>(Q.rows()); }      ///< n_x of this stage.
  int nu() const { return static_cast<int>(R.rows()); }      ///< n_u of this stage.
  int ng() const { return static_cast<int>(g_min.size()); }  ///< Number of general rows.
};

/// Where the stages sit in a flattened QP (see the file comment). Offsets index the QP's
/// variables and rows; stage 0 has no state variables (x_0 is eliminated).
struct QpStageStructure {
  /// Per stage k = 0 … N: first variable and count of x_k (nx[0] = 0), of u_k.
  ///@{
  std::vector<int> x_offset, nx;
  std::vector<int> u_offset, nu;
  ///@}
  /// Per stage: first row and count of its bound rows (x_k then u_k) and of its
  /// general rows.
  ///@{
  std::vector<int> bound_row, num_bound_rows;
  std::vector<int> general_row, num_general_rows;
  ///@}
  /// Per stage k < N: first of the nx[k+1] dynamics rows x_{k+1} − A_k x_k − B_k u_k.
  std::vector<int> dynamics_row;

  int num_stages() const { return static_cast<int>(nu.size()); }  ///< N + 1.

  /// Checks the offsets against a QP of n variables and m rows (each variable and each
  /// row in exactly one block).
  /// @return an empty string when consistent, else the reason.
  std::string Validate(int n, int m) const;
};

/// The stage-wise QP (see the file comment).
struct StageQp {
  std::vector<StageQpStage> stages;  ///< N + 1 stages (N ≥ 1).
  Eigen::VectorXd x0;                ///< n_x,0, the given initial state.
  double c = 0.0;                    ///< Objective constant.

  int horizon() const { return static_cast<int>(stages.size()) - 1; }  ///< N.

  /// Checks sizes (each stage against its neighbours), NaN/Inf and l ≤ u.
  /// @throws std::invalid_argument naming the stage, the field and the sizes.
  void Validate() const;

  /// The flattened QP (sparse P and A of fixed pattern) with its QpStageStructure; its
  /// objective at a feasible z equals the stage cost at (x_0, z).
  /// @throws std::invalid_argument as Validate.
  QpProblem ToQpProblem() const;

  /// Rewrites `qp` (from ToQpProblem on a StageQp of the same sizes) for this data:
  /// values only, without allocating.
  /// @return true when a value of P or A changed (a backend then needs UpdateMatrices).
  /// @throws std::invalid_argument when the sizes differ from qp's structure.
  bool WriteValues(QpProblem* qp) const;

  /// Splits a flattened solution z into states x_0 … x_N (x_0 the given one) and
  /// inputs u_0 … u_{N−1}; resizes the outputs only when their sizes differ.
  /// @throws std::invalid_argument when z has the wrong size.
  void SplitSolution(const QpProblem& qp, const Eigen::VectorXd& z,
                     std::vector<Eigen::VectorXd>* x,
                     std::vector<Eigen::VectorXd>* u) const;
};

}  // namespace ampc
