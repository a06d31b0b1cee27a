#include "ampc/solvers/qp_problem.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>

namespace ampc {

QpMatrix::QpMatrix(Eigen::MatrixXd dense) : is_dense_(true), dense_(std::move(dense)) {}

QpMatrix::QpMatrix(SparseMatrixd sparse) : is_dense_(false), sparse_(std::move(sparse)) {
  sparse_.makeCompressed();
}

Eigen::MatrixXd QpMatrix::ToDense() const {
  return is_dense_ ? dense_ : Eigen::MatrixXd(sparse_);
}

SparseMatrixd QpMatrix::ToSparse() const {
  if (!is_dense_) return sparse_;
  SparseMatrixd s = dense_.sparseView(0.0, 0.0);
  s.makeCompressed();
  return s;
}

void QpMatrix::MultiplyAdd(const Eigen::VectorXd& x, double alpha,
                           Eigen::VectorXd* y) const {
  if (is_dense_) {
    y->noalias() += alpha * (dense_ * x);
  } else {
    y->noalias() += alpha * (sparse_ * x);
  }
}

void QpMatrix::TransposeMultiplyAdd(const Eigen::VectorXd& x, double alpha,
                                    Eigen::VectorXd* y) const {
  if (is_dense_) {
    y->noalias() += alpha * (dense_.transpose() * x);
  } else {
    y->noalias() += alpha * (sparse_.transpose() * x);
  }
}

bool QpMatrix::AllFinite() const {
  if (is_dense_) return dense_.allFinite();
  for (int k = 0; k < sparse_.nonZeros(); ++k) {
    if (!std::isfinite(sparse_.valuePtr()[k])) return false;
  }
  return true;
}

double QpProblem::Objective(const Eigen::VectorXd& x) const {
  Eigen::VectorXd px = Eigen::VectorXd::Zero(x.size());
  P.MultiplyAdd(x, 1.0, &px);
  return 0.5 * x.dot(px) + q.dot(x) + r;
}

QpResiduals ComputeQpResiduals(const QpProblem& problem, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y) {
  QpResidualWorkspace workspace;
  return ComputeQpResiduals(problem, x, y, &workspace);
}

QpResiduals ComputeQpResiduals(const QpProblem& problem, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y, QpResidualWorkspace* workspace) {
  if (x.size() != problem.n() || y.size() != problem.m()) {
    std::ostringstream s;
    s << "ComputeQpResiduals: x has size " << x.size() << " (expected " << problem.n()
      << "), y has size " << y.size() << " (expected " << problem.m() << ")";
    throw std::invalid_argument(s.str());
  }
  QpResiduals res;
  Eigen::VectorXd& ax = workspace->ax;
  Eigen::VectorXd& px = workspace->px;
  Eigen::VectorXd& grad = workspace->grad;
  ax.setZero(problem.m());
  problem.A.MultiplyAdd(x, 1.0, &ax);
  for (int i = 0; i < problem.m(); ++i) {
    const double over = problem.u(i) < kQpInfinity ? ax(i) - problem.u(i) : 0.0;
    const double under = problem.l(i) > -kQpInfinity ? problem.l(i) - ax(i) : 0.0;
    res.primal = std::max({res.primal, over, under});
  }
  px.setZero(problem.n());
  problem.P.MultiplyAdd(x, 1.0, &px);
  grad = px;
  grad += problem.q;
  problem.A.TransposeMultiplyAdd(y, 1.0, &grad);
  res.dual = grad.size() > 0 ? grad.lpNorm<Eigen::Infinity>() : 0.0;
  // Dual objective support term: u·y⁺ + l·y⁻ over finite bounds.
  double support = 0.0;
  for (int i = 0; i < problem.m(); ++i) {
    if (y(i) > 0.0 && problem.u(i) < kQpInfinity) support += problem.u(i) * y(i);
    if (y(i) < 0.0 && problem.l(i) > -kQpInfinity) support += problem.l(i) * y(i);
  }
  res.duality_gap = std::abs(x.dot(px) + problem.q.dot(x) + support);
  return res;
}

namespace {

bool IsSymmetric(const QpMatrix& p, double* asymmetry) {
  double scale = 1.0;
  double diff = 0.0;
  if (p.is_dense()) {
    const Eigen::MatrixXd& d = p.dense();
    scale = std::max(1.0, d.cwiseAbs().maxCoeff());
    diff = (d - d.transpose()).cwiseAbs().maxCoeff();
  } else {
    const SparseMatrixd& s = p.sparse();
    SparseMatrixd t = s.transpose();
    SparseMatrixd delta = s - t;
    for (int k = 0; k < s.nonZeros(); ++k) {
      scale = std::max(scale, std::abs(s.valuePtr()[k]));
    }
    for (int k = 0; k < delta.nonZeros(); ++k) {
      diff = std::max(diff, std::abs(delta.valuePtr()[k]));
    }
  }
  *asymmetry = diff;
  return diff <= 1e-10 * scale;
}

// Convex means here: P + δI has a Cholesky factorization, δ = 1e-5·max(1, ‖P‖∞), i.e.
// λ_min(P) > −δ up to rounding, since the largest absolute row sum ‖P‖∞ bounds |λ|_max.
// The tolerance takes the data's precision into account: benchmark files carry about 8
// significant digits, and a convex problem stored so (VALUES: λ_min = −1.27e-5 against
// λ_max = 10.8) must not be refused; curvature that negative is left to the backends'
// regularization. A factorization costs n³/3 dense (LLT) or a sparse LDLᵀ with AMD
// ordering for sparse storage or large n, far less than eigenvalues: set-up and every
// UpdateMatrices pay it. Only a refusal computes the smallest eigenvalue (n ≤ 2000).
std::string CheckPositiveSemidefinite(const QpMatrix& p) {
  const Eigen::Index n = p.rows();
  if (n == 0) return {};
  constexpr Eigen::Index kDenseLimit = 2000;
  const bool dense = p.is_dense() && n <= kDenseLimit;
  const SparseMatrixd converted = p.is_dense() && !dense ? p.ToSparse() : SparseMatrixd();
  const SparseMatrixd& s = p.is_dense() ? converted : p.sparse();
  double norm_inf = 0.0;
  if (dense) {
    norm_inf = p.dense().cwiseAbs().rowwise().sum().maxCoeff();
  } else {
    Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(n);
    for (int k = 0; k < s.outerSize(); ++k) {
      for (SparseMatrixd::InnerIterator it(s, k); it; ++it) {
        row_sum(it.row()) += std::abs(it.value());
      }
    }
    norm_inf = row_sum.maxCoeff();
  }
  const double delta = 1e-5 * std::max(1.0, norm_inf);
  bool factorized = false;
  if (dense) {
    Eigen::MatrixXd shifted = p.dense();
    shifted.diagonal().array() += delta;
    const Eigen::LLT<Eigen::MatrixXd> llt(shifted);
    factorized = llt.info() == Eigen::Success;
  } else {
    SparseMatrixd eye(n, n);
    eye.setIdentity();
    const SparseMatrixd shifted = s + delta * eye;
    const Eigen::SimplicialLDLT<SparseMatrixd> ldlt(shifted);
    factorized = ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all();
  }
  if (factorized) return {};
  std::ostringstream why;
  why << "P is not positive semidefinite (";
  if (n <= kDenseLimit) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p.ToDense(),
                                                             Eigen::EigenvaluesOnly);
    why << "smallest eigenvalue " << eig.eigenvalues().minCoeff();
  } else {
    why << "no Cholesky factor of P + " << delta << " I";
  }
  why << "): the problem is not convex";
  return why.str();
}

}  // namespace

std::string ValidateQpProblem(const QpProblem& problem) {
  std::ostringstream s;
  const Eigen::Index n = problem.q.size();
  const Eigen::Index m = problem.l.size();
  if (problem.P.rows() != n || problem.P.cols() != n) {
    s << "P is " << problem.P.rows() << "×" << problem.P.cols() << ", expected " << n
      << "×" << n;
    return s.str();
  }
  if (problem.A.cols() != n || problem.A.rows() != m) {
    if (!(m == 0 && problem.A.rows() == 0)) {
      s << "A is " << problem.A.rows() << "×" << problem.A.cols() << ", expected " << m
        << "×" << n;
      return s.str();
    }
  }
  if (problem.u.size() != m) {
    s << "u has size " << problem.u.size() << ", expected " << m << " (the size of l)";
    return s.str();
  }
  if (!problem.P.AllFinite()) return "P has a NaN or infinite entry";
  if (!problem.A.AllFinite()) return "A has a NaN or infinite entry";
  if (!problem.q.allFinite()) return "q has a NaN or infinite entry";
  if (!std::isfinite(problem.r)) return "r is NaN or infinite";
  for (Eigen::Index i = 0; i < m; ++i) {
    if (std::isnan(problem.l(i)) || std::isnan(problem.u(i))) {
      s << "bound " << i << " is NaN";
      return s.str();
    }
    if (problem.l(i) > problem.u(i)) {
      s << "l > u at row " << i << " (" << problem.l(i) << " > " << problem.u(i) << ")";
      return s.str();
    }
  }
  double asymmetry = 0.0;
  if (!IsSymmetric(problem.P, &asymmetry)) {
    s << "P is not symmetric (max |P - Pᵀ| = " << asymmetry << ")";
    return s.str();
  }
  return CheckPositiveSemidefinite(problem.P);
}

}  // namespace ampc
