#pragma once

// Products with a matrix in compressed sparse column storage (SparseMatrixd), without
// allocation: the kernels the admm and ipm backends apply to their scaled P and A.

#include <Eigen/Core>

#include "ampc/solvers/qp/qp_problem.h"

namespace ampc::internal {

// y = M x (y sized M.rows(); for P, stored with both triangles, this is P x).
inline void Multiply(const SparseMatrixd& M, const Eigen::VectorXd& x,
                     Eigen::VectorXd* y) {
  y->setZero();
  const int* outer = M.outerIndexPtr();
  const int* inner = M.innerIndexPtr();
  const double* val = M.valuePtr();
  for (int j = 0; j < M.cols(); ++j) {
    const double xj = x[j];
    if (xj == 0.0) continue;
    for (int k = outer[j]; k < outer[j + 1]; ++k) (*y)[inner[k]] += val[k] * xj;
  }
}

// y = Mᵀ x (y sized M.cols()).
inline void MultiplyTransposed(const SparseMatrixd& M, const Eigen::VectorXd& x,
                               Eigen::VectorXd* y) {
  const int* outer = M.outerIndexPtr();
  const int* inner = M.innerIndexPtr();
  const double* val = M.valuePtr();
  for (int j = 0; j < M.cols(); ++j) {
    double s = 0.0;
    for (int k = outer[j]; k < outer[j + 1]; ++k) s += val[k] * x[inner[k]];
    (*y)[j] = s;
  }
}

}  // namespace ampc::internal
