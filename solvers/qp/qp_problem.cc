#include "ampc/solvers/qp/qp_problem.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SparseCholesky>

#include "ampc/solvers/qp/stage_qp.h"

namespace ampc {

QpMatrix::QpMatrix(Eigen::MatrixXd dense) : is_dense_(true), dense_(std::move(dense)) {}

QpMatrix::QpMatrix(SparseMatrixd sparse) : is_dense_(false) {
  sparse_.swap(sparse);  // std::move would copy (see the header)
  sparse_.makeCompressed();
}

QpMatrix::QpMatrix(QpMatrix&& other) noexcept
    : is_dense_(other.is_dense_), dense_(std::move(other.dense_)) {
  sparse_.swap(other.sparse_);
  other.is_dense_ = true;
  other.dense_.resize(0, 0);
}

QpMatrix& QpMatrix::operator=(QpMatrix&& other) noexcept {
  if (this != &other) {
    is_dense_ = other.is_dense_;
    dense_ = std::move(other.dense_);
    sparse_.swap(other.sparse_);
    SparseMatrixd().swap(other.sparse_);  // frees what this held
    other.is_dense_ = true;
    other.dense_.resize(0, 0);
  }
  return *this;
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

namespace {

// No NaN or infinite value among v[0..n): Σ 0·v_k is NaN exactly then (a vectorized
// reduction, without the per-entry branch of a comparison).
bool AllFiniteValues(const double* v, Eigen::Index n) {
  return n == 0 || (Eigen::Map<const Eigen::ArrayXd>(v, n) * 0.0).sum() == 0.0;
}

}  // namespace

bool QpMatrix::AllFinite() const {
  if (is_dense_) return AllFiniteValues(dense_.data(), dense_.size());
  return AllFiniteValues(sparse_.valuePtr(), sparse_.nonZeros());
}

void QpMatrix::AssignValues(const QpMatrix& other) {
  if (is_dense_) {
    dense_ = other.dense_;  // same size: no allocation
  } else {
    std::copy(other.sparse_.valuePtr(),
              other.sparse_.valuePtr() + other.sparse_.nonZeros(), sparse_.valuePtr());
  }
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

constexpr Eigen::Index kDenseConvexityLimit = 2000;

// max |P_ij − P_ji| and max(1, max |P_ij|), without temporaries. Sparse storage: each
// entry's mirror is read directly in a full column or one of consecutive rows, else
// found by binary search.
bool IsSymmetric(const QpMatrix& p, double* asymmetry) {
  double scale = 1.0;
  double diff = 0.0;
  // Every entry stored (dense storage, or a sparse matrix with a full pattern): compare
  // the columns below the diagonal with the rows right of it.
  const auto dense_diff = [](const double* d, Eigen::Index n) {
    double worst = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = j + 1; i < n; ++i) {
        worst = std::max(worst, std::abs(d[j * n + i] - d[i * n + j]));
      }
    }
    return worst;
  };
  const Eigen::Index n_all = p.rows();
  if (p.is_dense() || p.sparse().nonZeros() == n_all * n_all) {
    const double* d = p.is_dense() ? p.dense().data() : p.sparse().valuePtr();
    if (n_all > 0) {
      scale = std::max(
          scale, Eigen::Map<const Eigen::ArrayXd>(d, n_all * n_all).abs().maxCoeff());
    }
    diff = dense_diff(d, n_all);
  } else {
    const SparseMatrixd& s = p.sparse();
    const int* outer = s.outerIndexPtr();
    const int* inner = s.innerIndexPtr();
    const double* val = s.valuePtr();
    const int n = static_cast<int>(s.rows());
    if (s.nonZeros() > 0) {
      scale = std::max(
          scale,
          Eigen::Map<const Eigen::VectorXd>(val, s.nonZeros()).cwiseAbs().maxCoeff());
    }
    // Each stored entry below the diagonal is compared with its mirror (read directly
    // in a full column, else found by binary search); the entries above the diagonal
    // whose mirror is stored are as many as those found, so only when some are left
    // over are they looked for (O(nnz log n) in all, no allocation).
    const auto find = [&](int col, int row) {
      const int* first = inner + outer[col];
      const int* last = inner + outer[col + 1];
      if (last - first == n) return first + row;  // A full column.
      // Where the column's rows run consecutively from its first (the stage-wise
      // builders' full blocks), row sits row − first row places in; the rows are
      // strictly increasing, so a match there is lower_bound's answer.
      if (first != last) {
        const std::ptrdiff_t k = row - *first;
        if (k >= 0 && k < last - first && first[k] == row) return first + k;
      }
      return std::lower_bound(first, last, row);
    };
    long mirrored = 0;
    long upper = 0;
    for (int j = 0; j < s.outerSize(); ++j) {
      const int* below = find(j, j + 1);  // First entry with row > j.
      const int* end = inner + outer[j + 1];
      upper += std::lower_bound(inner + outer[j], below, j) - (inner + outer[j]);
      for (const int* at_k = below; at_k != end; ++at_k) {
        const int i = *at_k;
        const double v = val[at_k - inner];
        // The mirror (j, i) lives in column i at row j; absent means 0.
        const int* last = inner + outer[i + 1];
        const int* at = find(i, j);
        if (at != last && *at == j) {
          ++mirrored;
          diff = std::max(diff, std::abs(v - val[at - inner]));
        } else {
          diff = std::max(diff, std::abs(v));
        }
      }
    }
    if (mirrored != upper) {
      // Entries (i, j) with i < j whose mirror (j, i) is absent.
      for (int j = 0; j < s.outerSize(); ++j) {
        for (int k = outer[j]; k < outer[j + 1]; ++k) {
          const int i = inner[k];
          if (i >= j) break;
          const int* last = inner + outer[i + 1];
          const int* at = find(i, j);
          if (at == last || *at != j) diff = std::max(diff, std::abs(val[k]));
        }
      }
    }
  }
  *asymmetry = diff;
  return diff <= 1e-10 * scale;
}

}  // namespace

double ConvexityShift(const QpMatrix& p) {
  if (!p.is_dense()) return ConvexityShift(p.sparse());
  if (p.rows() == 0) return 0.0;
  const double norm_inf = p.dense().cwiseAbs().rowwise().sum().maxCoeff();
  return 1e-5 * std::max(1.0, norm_inf);
}

double ConvexityShift(const SparseMatrixd& s) {
  if (s.rows() == 0) return 0.0;
  // Both triangles are stored and P is symmetric: row sums are column sums.
  double norm_inf = 0.0;
  const int* outer = s.outerIndexPtr();
  for (int j = 0; j < s.outerSize(); ++j) {
    const double sum =
        Eigen::Map<const Eigen::ArrayXd>(s.valuePtr() + outer[j], outer[j + 1] - outer[j])
            .abs()
            .sum();
    norm_inf = std::max(norm_inf, sum);
  }
  return 1e-5 * std::max(1.0, norm_inf);
}

std::string NotConvexMessage(const QpMatrix& p) {
  const Eigen::Index n = p.rows();
  std::ostringstream why;
  why << "P is not positive semidefinite (";
  if (n <= kDenseConvexityLimit) {
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(p.ToDense(),
                                                             Eigen::EigenvaluesOnly);
    why << "smallest eigenvalue " << eig.eigenvalues().minCoeff();
  } else {
    why << "no Cholesky factor of P + " << ConvexityShift(p) << " I";
  }
  why << "): the problem is not convex";
  return why.str();
}

// A factorization costs n³/3 dense (LLT) or a sparse LDLᵀ with AMD ordering for sparse
// storage or large n, far less than eigenvalues; only a refusal computes the smallest
// eigenvalue (n ≤ 2000).
std::string CheckPositiveSemidefinite(const QpMatrix& p) {
  const Eigen::Index n = p.rows();
  if (n == 0) return {};
  const bool dense = p.is_dense() && n <= kDenseConvexityLimit;
  const double delta = ConvexityShift(p);
  bool factorized = false;
  if (dense) {
    Eigen::MatrixXd shifted = p.dense();
    shifted.diagonal().array() += delta;
    const Eigen::LLT<Eigen::MatrixXd> llt(shifted);
    factorized = llt.info() == Eigen::Success;
  } else {
    const SparseMatrixd converted = p.is_dense() ? p.ToSparse() : SparseMatrixd();
    const SparseMatrixd& s = p.is_dense() ? converted : p.sparse();
    SparseMatrixd eye(n, n);
    eye.setIdentity();
    const SparseMatrixd shifted = s + delta * eye;
    const Eigen::SimplicialLDLT<SparseMatrixd> ldlt(shifted);
    factorized = ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all();
  }
  return factorized ? std::string() : NotConvexMessage(p);
}

std::string ValidateQpData(const QpProblem& problem) {
  // The message is formatted only on failure.
  const auto say = [](const auto&... parts) {
    std::ostringstream s;
    (s << ... << parts);
    return s.str();
  };
  const Eigen::Index n = problem.q.size();
  const Eigen::Index m = problem.l.size();
  if (problem.P.rows() != n || problem.P.cols() != n) {
    return say("P is ", problem.P.rows(), "×", problem.P.cols(), ", expected ", n, "×",
               n);
  }
  if (problem.A.cols() != n || problem.A.rows() != m) {
    if (!(m == 0 && problem.A.rows() == 0)) {
      return say("A is ", problem.A.rows(), "×", problem.A.cols(), ", expected ", m, "×",
                 n);
    }
  }
  if (problem.u.size() != m) {
    return say("u has size ", problem.u.size(), ", expected ", m, " (the size of l)");
  }
  if (!problem.P.AllFinite()) return "P has a NaN or infinite entry";
  if (!problem.A.AllFinite()) return "A has a NaN or infinite entry";
  if (!problem.q.allFinite()) return "q has a NaN or infinite entry";
  if (!std::isfinite(problem.r)) return "r is NaN or infinite";
  for (Eigen::Index i = 0; i < m; ++i) {
    if (std::isnan(problem.l(i)) || std::isnan(problem.u(i))) {
      return say("bound ", i, " is NaN");
    }
    if (problem.l(i) > problem.u(i)) {
      return say("l > u at row ", i, " (", problem.l(i), " > ", problem.u(i), ")");
    }
  }
  double asymmetry = 0.0;
  if (!IsSymmetric(problem.P, &asymmetry)) {
    return say("P is not symmetric (max |P - Pᵀ| = ", asymmetry, ")");
  }
  if (problem.stages) {
    if (std::string why =
            problem.stages->Validate(static_cast<int>(n), static_cast<int>(m));
        !why.empty()) {
      return "stage structure: " + why;
    }
  }
  return {};
}

std::string ValidateQpMatrixValues(const QpProblem& problem) {
  if (!problem.P.AllFinite()) return "P has a NaN or infinite entry";
  if (!problem.A.AllFinite()) return "A has a NaN or infinite entry";
  double asymmetry = 0.0;
  if (!IsSymmetric(problem.P, &asymmetry)) {
    std::ostringstream s;
    s << "P is not symmetric (max |P - Pᵀ| = " << asymmetry << ")";
    return s.str();
  }
  return {};
}

std::string ValidateQpProblem(const QpProblem& problem) {
  if (std::string why = ValidateQpData(problem); !why.empty()) return why;
  return CheckPositiveSemidefinite(problem.P);
}

}  // namespace ampc
