#pragma once

/// @file
/// The convex quadratic program every QP backend takes:
/// @f[ \min_x \tfrac12 x^T P x + q^T x + r \quad \text{s.t.}\quad l \le A x \le u @f]
/// Equalities are rows with l = u; bounds are rows of A (the identity rows of the
/// Maros–Meszaros layout) or any other row; ±∞ (or |v| ≥ kQpInfinity) means no bound.

#include <limits>
#include <memory>
#include <string>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

namespace ampc {

/// Bounds at or beyond this magnitude are treated as infinite (the 1e20 of the
/// Maros–Meszaros files and of OSQP).
inline constexpr double kQpInfinity = 1e20;

/// Column-major sparse matrix (CSC), the storage of the sparse backends.
using SparseMatrixd = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// A matrix stored either dense or sparse (CSC). Backends ask for the form they work in.
class QpMatrix {
 public:
  QpMatrix() = default;
  /// Dense (`dense`) or sparse (`sparse`, compressed here) storage.
  ///@{
  QpMatrix(Eigen::MatrixXd dense);  // NOLINT(google-explicit-constructor): value type.
  QpMatrix(SparseMatrixd sparse);   // NOLINT(google-explicit-constructor): value type.
  ///@}
  /// Copies copy; moves move the storage, the sparse one too (Eigen 3.4's SparseMatrix
  /// has no move constructor or assignment, so a defaulted move would copy it). A
  /// moved-from matrix is empty (0 × 0, dense).
  ///@{
  QpMatrix(const QpMatrix&) = default;
  QpMatrix& operator=(const QpMatrix&) = default;
  QpMatrix(QpMatrix&& other) noexcept;
  QpMatrix& operator=(QpMatrix&& other) noexcept;
  ~QpMatrix() = default;
  ///@}

  bool is_dense() const { return is_dense_; }  ///< Stored dense.
  /// Rows and columns, for either storage.
  ///@{
  Eigen::Index rows() const { return is_dense_ ? dense_.rows() : sparse_.rows(); }
  Eigen::Index cols() const { return is_dense_ ? dense_.cols() : sparse_.cols(); }
  ///@}

  /// The dense matrix; @pre is_dense().
  const Eigen::MatrixXd& dense() const { return dense_; }
  /// The sparse matrix (compressed); @pre !is_dense().
  const SparseMatrixd& sparse() const { return sparse_; }

  Eigen::MatrixXd ToDense() const;  ///< A dense copy, whatever the storage.
  SparseMatrixd ToSparse() const;   ///< A compressed sparse copy (exact zeros dropped).

  /// y += alpha · M x, for either storage.
  void MultiplyAdd(const Eigen::VectorXd& x, double alpha, Eigen::VectorXd* y) const;
  /// y += alpha · Mᵀ x, for either storage.
  void TransposeMultiplyAdd(const Eigen::VectorXd& x, double alpha,
                            Eigen::VectorXd* y) const;
  bool AllFinite() const;  ///< No NaN or infinite entry.
  /// Copies the values of `other`, which has this matrix's storage, sizes and (sparse)
  /// pattern (@pre, checked by the caller), without allocating: a values-only update.
  void AssignValues(const QpMatrix& other);

 private:
  bool is_dense_ = true;
  Eigen::MatrixXd dense_;
  SparseMatrixd sparse_;
};

struct QpStageStructure;  // stage_qp.h

/// The QP data. P holds both triangles (it must be symmetric).
struct QpProblem {
  std::string name;   ///< Optional, for reports.
  QpMatrix P;         ///< n × n, symmetric positive semidefinite.
  Eigen::VectorXd q;  ///< n.
  double r = 0.0;     ///< Objective constant.
  QpMatrix A;         ///< m × n constraint matrix (m may be 0).
  Eigen::VectorXd l;  ///< m lower bounds (−∞ allowed).
  Eigen::VectorXd u;  ///< m upper bounds (+∞ allowed).
  /// Optional: where the stages of a stage-wise QP sit (StageQp::ToQpProblem), for a
  /// backend that exploits them; null for a general QP. It describes the sparsity
  /// pattern, so values-only updates keep it.
  std::shared_ptr<const QpStageStructure> stages;

  int n() const { return static_cast<int>(q.size()); }  ///< Number of variables.
  int m() const { return static_cast<int>(l.size()); }  ///< Number of constraint rows.

  /// ½xᵀPx + qᵀx + r.
  double Objective(const Eigen::VectorXd& x) const;
};

/// The residuals by which a solution is judged (data/README.md), with y signed
/// so that Px + q + Aᵀy = 0 at the optimum (y > 0 on active upper bounds, < 0 on lower).
struct QpResiduals {
  double primal = 0.0;  ///< ‖max(Ax − u, l − Ax, 0)‖∞.
  double dual = 0.0;    ///< ‖Px + q + Aᵀy‖∞.
  double duality_gap = 0.0;  ///< |xᵀPx + qᵀx + uᵀy₊ + lᵀy₋| (infinite bounds skipped).
};

/// Computes the residuals of (x, y) for `problem`.
/// @throws std::invalid_argument when x or y have the wrong size.
QpResiduals ComputeQpResiduals(const QpProblem& problem, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y);

/// Scratch vectors of ComputeQpResiduals, so that repeated calls on problems of the same
/// size do not allocate; after a call px holds P x (n) and ax holds A x (m).
struct QpResidualWorkspace {
  Eigen::VectorXd ax;    ///< m.
  Eigen::VectorXd px;    ///< n.
  Eigen::VectorXd grad;  ///< n.
};

/// ComputeQpResiduals with caller-owned scratch vectors (resized when needed).
/// @throws std::invalid_argument when x or y have the wrong size.
QpResiduals ComputeQpResiduals(const QpProblem& problem, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& y, QpResidualWorkspace* workspace);

/// The seam's check of the data, O(nnz) and without allocation: sizes, NaN/Inf in P, A,
/// q and r, NaN bounds, l ≤ u, and symmetry of P (|P_ij − P_ji| ≤ 1e-10·max(1, max|P|);
/// for sparse P the mirror of an entry is read directly in a full column, else found by
/// binary search, O(nnz log n)).
/// Convexity is not tested here: each backend detects a P that is not positive
/// semidefinite in its own factorization (see QpSettings::check_convexity).
/// @return an empty string when valid, else the reason.
std::string ValidateQpData(const QpProblem& problem);

/// What a values-only matrix update can change (QpSolver::UpdateMatrices, after the
/// sizes and the pattern are checked): NaN/Inf in P or A, and the symmetry of P (as in
/// ValidateQpData). O(nnz), without allocation.
/// @return an empty string when valid, else the reason.
std::string ValidateQpMatrixValues(const QpProblem& problem);

/// The shift δ = 1e-5·max(1, ‖P‖∞) of the convexity test: P counts as positive
/// semidefinite when P + δI has a Cholesky factor, i.e. λ_min(P) > −δ up to rounding
/// (‖P‖∞, the largest absolute row sum, bounds |λ|_max). The tolerance takes the data's
/// precision into account: benchmark files carry about 8 significant digits, and a
/// convex problem stored so (VALUES: λ_min = −1.27e-5 against λ_max = 10.8) must not be
/// refused. n × n P; 0 for n = 0.
double ConvexityShift(const QpMatrix& P);
/// ConvexityShift of a compressed sparse P (both triangles stored), without a copy.
double ConvexityShift(const SparseMatrixd& P);

/// The explicit convexity test: P + ConvexityShift(P)·I must have a Cholesky factor
/// (dense LLT for dense storage up to n = 2000, else a sparse LDLᵀ with AMD ordering).
/// @return an empty string when P passes, else NotConvexMessage(P).
std::string CheckPositiveSemidefinite(const QpMatrix& P);

/// "P is not positive semidefinite (smallest eigenvalue …): the problem is not convex",
/// the message of every refusal of a non-convex P (the eigenvalue for n ≤ 2000, else
/// the shift that failed). Costs an eigenvalue decomposition: only for refusals.
std::string NotConvexMessage(const QpMatrix& P);

/// The full check, for diagnosis: ValidateQpData, then CheckPositiveSemidefinite.
/// @return an empty string when valid, else the reason.
std::string ValidateQpProblem(const QpProblem& problem);

}  // namespace ampc
