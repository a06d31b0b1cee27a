#pragma once

// Ruiz equilibration with cost scaling, the one copy the admm and ipm backends share:
// P (both triangles) and A, compressed sparse column, scaled in place by
// x = D x̄ (columns), rows of A by E, the cost by c.

#include <Eigen/Core>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc::internal {

// The scaling and its scratch (sized by the first Equilibrate, reused after: a second
// call of the same sizes does not allocate).
class RuizScaling {
 public:
  // `iterations` passes over P's and A's values, which hold the unscaled data on entry
  // and the scaled on return; q is the unscaled linear cost (for the cost scaling).
  // Pass t scales column j by d_j and row i by e_i, from the column norms (of P and A)
  // and row norms (of A) after pass t − 1, norms below 1e-4 left alone and above 1e4
  // clamped, then P by the cost scaling γ_t = 1 / max(mean column norm of P, ‖q‖∞).
  void Equilibrate(SparseMatrixd* P, SparseMatrixd* A, const Eigen::VectorXd& q,
                   int iterations);

  const Eigen::VectorXd& D() const { return D_; }  ///< Column scaling, n.
  const Eigen::VectorXd& E() const { return E_; }  ///< Row scaling, m.
  double c() const { return c_; }                  ///< Cost scaling.

 private:
  Eigen::VectorXd D_, E_;
  double c_ = 1.0;
  Eigen::VectorXd dn_, em_, p_max_, a_max_, row_max_, qs_;  // Scratch.
};

}  // namespace ampc::internal
