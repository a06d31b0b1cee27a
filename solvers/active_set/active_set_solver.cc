#include "ampc/solvers/active_set/active_set_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace ampc {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Dependence test on the new normal: ‖(Jᵀn)₂‖ ≤ kDependence · ‖Jᵀn‖.
constexpr double kDependence = 1e-12;
// Fraction of eps_abs below which a row is not treated as violated.
constexpr double kFeasibilityFraction = 0.1;
// Proximal steps spent on the duality gap once the residuals hold.
constexpr int kGapIterations = 10;
// Relative tolerance of the unboundedness certificate.
constexpr double kUnboundedTol = 1e-6;
// Refinements (recompute x, u from the factors) per inner solve.
constexpr int kMaxRefinements = 3;
// Outer iterations without a 10 % decrease of the dual residual before giving up.
constexpr int kStallIterations = 20;
// A stalled solve within this factor of eps_abs is kSolvedInaccurate.
constexpr double kInaccurateFactor = 1e3;
// Unconstrained minimisers computed from L (two triangular solves, n² flops each)
// before J0 = L⁻ᵀ is formed (n³/3 flops) for the faster products with J: a set-up whose
// first solve needs no constraint and few proximal steps never forms J0.
constexpr int kLazySolves = 4;
// Exact mode (no proximal term) when the smallest squared pivot of P's Cholesky factor
// is at least this fraction of the largest.
constexpr double kExactPivotRatio = 1e-10;
constexpr const char* kInverseFactorFailed =
    "the inverse Cholesky factor of P + delta*I overflows";

double Now() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Givens rotation (c, s) with [c s; −s c] [a; b] = [h; 0].
void Givens(double a, double b, double* c, double* s, double* h) {
  if (b == 0.0) {
    *c = 1.0;
    *s = 0.0;
    *h = a;
    return;
  }
  const double r = std::hypot(a, b);
  *c = a / r;
  *s = b / r;
  *h = r;
}

// Columns (x, y) ← (c x + s y, −s x + c y).
void RotateColumns(double c, double s, double* x, double* y, Eigen::Index n) {
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t1 = x[k];
    const double t2 = y[k];
    x[k] = c * t1 + s * t2;
    y[k] = -s * t1 + c * t2;
  }
}

// Lower Cholesky factor of the symmetric positive definite *g (lower triangle read),
// in place, left-looking: column j is updated by one matrix-vector product with the
// columns already factored (n³/3 flops in Eigen's vectorized gemv kernels); the strict
// upper triangle is not touched. False on a pivot that is not > 0 or not finite.
bool CholeskyInPlace(Eigen::MatrixXd* g) {
  const Eigen::Index n = g->rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index r = n - j;
    if (j > 0) {
      g->col(j).tail(r).noalias() -= g->block(j, 0, r, j) * g->row(j).head(j).transpose();
    }
    const double pivot = (*g)(j, j);
    if (!(pivot > 0.0) || !std::isfinite(pivot)) return false;
    const double ljj = std::sqrt(pivot);
    (*g)(j, j) = ljj;
    if (r > 1) g->col(j).tail(r - 1) /= ljj;
  }
  return true;
}

// max |P_ij| for either storage.
double MaxAbs(const QpMatrix& m) {
  const double* v = m.is_dense() ? m.dense().data() : m.sparse().valuePtr();
  const Eigen::Index size = m.is_dense() ? m.dense().size() : m.sparse().nonZeros();
  return size > 0 ? Eigen::Map<const Eigen::ArrayXd>(v, size).abs().maxCoeff() : 0.0;
}

// Row-major storage for dense A keeps room for every entry up to this size, so that a
// values-only update whose exact zeros moved never reallocates (larger dense A: the
// storage grows when needed).
constexpr double kFullRowStorage = 1 << 20;

// The m × n matrix `a` as compressed row-major storage, in one pass over its entries
// (dense: exact zeros dropped; sparse: transposed from CSC without an intermediate
// copy). No allocation when *out already has m rows and room for the entries.
void ToRowMajor(const QpMatrix& a, int m, int n,
                Eigen::SparseMatrix<double, Eigen::RowMajor, int>* out) {
  out->resize(m, n);
  out->makeCompressed();
  if (m == 0) return;
  int* outer = out->outerIndexPtr();  // m + 1, zeroed by resize.
  if (a.is_dense()) {
    const Eigen::MatrixXd& d = a.dense();
    if (static_cast<double>(m) * n <= kFullRowStorage)
      out->data().reserve(Eigen::Index{m} * n);
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < m; ++i) outer[i + 1] += d(i, j) != 0.0 ? 1 : 0;
    }
    for (int i = 0; i < m; ++i) outer[i + 1] += outer[i];
    out->resizeNonZeros(outer[m]);
    int* inner = out->innerIndexPtr();
    double* value = out->valuePtr();
    // Fill row by row (columns ascending), with outer[i] as the cursor of row i, then
    // shift the offsets back.
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < m; ++i) {
        const double v = d(i, j);
        if (v == 0.0) continue;
        inner[outer[i]] = j;
        value[outer[i]++] = v;
      }
    }
  } else {
    const SparseMatrixd& s = a.sparse();
    const int* s_outer = s.outerIndexPtr();
    const int* s_inner = s.innerIndexPtr();
    const double* s_value = s.valuePtr();
    for (int k = 0; k < s_outer[n]; ++k) ++outer[s_inner[k] + 1];
    for (int i = 0; i < m; ++i) outer[i + 1] += outer[i];
    out->resizeNonZeros(outer[m]);
    int* inner = out->innerIndexPtr();
    double* value = out->valuePtr();
    for (int j = 0; j < n; ++j) {
      for (int k = s_outer[j]; k < s_outer[j + 1]; ++k) {
        const int i = s_inner[k];
        inner[outer[i]] = j;
        value[outer[i]++] = s_value[k];
      }
    }
  }
  for (int i = m; i > 0; --i) outer[i] = outer[i - 1];
  outer[0] = 0;
}

// A values-only update of a dense `a` into the row-major pattern *out already holds:
// the entries of the pattern are copied (exact zeros among them are kept as stored
// zeros), and the update is taken when every nonzero of `a` lies in the pattern (the
// nonzeros counted inside it equal those of the whole matrix). False (out partly
// rewritten) when the pattern does not hold them: the caller rebuilds it (ToRowMajor).
bool RefreshRowMajorValues(const Eigen::MatrixXd& d,
                           Eigen::SparseMatrix<double, Eigen::RowMajor, int>* out) {
  const int* outer = out->outerIndexPtr();
  const int* inner = out->innerIndexPtr();
  double* value = out->valuePtr();
  Eigen::Index in_pattern = 0;
  for (Eigen::Index i = 0; i < out->rows(); ++i) {
    for (int k = outer[i]; k < outer[i + 1]; ++k) {
      value[k] = d(i, inner[k]);
      in_pattern += value[k] != 0.0 ? 1 : 0;
    }
  }
  // The nonzeros of the whole matrix, as a plain loop over its storage (vectorized).
  const double* all = d.data();
  Eigen::Index nonzeros = 0;
  for (Eigen::Index k = 0; k < d.size(); ++k) nonzeros += all[k] != 0.0 ? 1 : 0;
  return in_pattern == nonzeros;
}

}  // namespace

QpCapability ActiveSetSolver::DoCanSolve(const QpProblem& problem) const {
  if (problem.n() > kMaxVariables || problem.m() > kMaxConstraints) {
    std::ostringstream s;
    s << "active_set is a dense method: n = " << problem.n() << " (max " << kMaxVariables
      << "), m = " << problem.m() << " (max " << kMaxConstraints << ")";
    return {false, s.str()};
  }
  return {};
}

void ActiveSetSolver::DoSetup() {
  const QpProblem& p = problem();
  n_ = p.n();
  m_ = p.m();
  row_norm_.resize(m_);
  row_norm1_.resize(m_);
  row_kind_.resize(m_);
  ClassifyRows();
  feasibility_tol_ = kFeasibilityFraction * settings().eps_abs;

  J_.resize(n_, n_);
  J0_.resize(n_, n_);
  R_.resize(n_, n_);  // Zeroed with the first J0 (FormJ): unused before.
  active_row_.setConstant(n_, -1);
  active_sign_.setZero(n_);
  active_eq_.setZero(n_);
  u_.setZero(n_);
  position_.setConstant(m_, -1);
  set_aside_.setZero(m_);
  x_.setZero(n_);
  ax_fresh_ = false;
  center_.setZero(n_);
  a_.setZero(n_);
  d_.setZero(n_);
  z_.setZero(n_);
  r_.setZero(n_);
  w_.setZero(n_);
  v_.setZero(n_);
  ax_.setZero(m_);
  px_.setZero(n_);
  grad_.setZero(n_);
  y_.setZero(m_);
  step_.setZero(n_);
  step_prev_.setZero(n_);
  direction_.setZero(n_);
  ad_.setZero(m_);
  warm_rows_.clear();
  warm_signs_.clear();
  warm_rows_.reserve(m_);
  warm_signs_.reserve(m_);

  q_ = 0;
  LoadMatrices(/*update=*/false);
  factors_valid_ = false;
  have_center_ = false;
  pending_working_set_ = true;  // Cold start: the equalities.
}

void ActiveSetSolver::LoadMatrices(bool update) {
  const QpProblem& p = problem();
  // An update of a dense A keeps the row pattern when its nonzeros still fit in it.
  if (!(update && p.A.is_dense() && RefreshRowMajorValues(p.A.dense(), &A_))) {
    ToRowMajor(p.A, m_, n_, &A_);
  }
  for (int i = 0; i < m_; ++i) {
    const int start = A_.outerIndexPtr()[i];
    const Eigen::Map<const Eigen::ArrayXd> row(A_.valuePtr() + start,
                                               A_.outerIndexPtr()[i + 1] - start);
    row_norm_(i) = std::sqrt(row.square().sum());
    row_norm1_(i) = row.abs().sum();
  }
  p_max_ = MaxAbs(p.P);
  Factorize();
}

bool ActiveSetSolver::FactorShifted(double delta, Eigen::MatrixXd* g) {
  const QpMatrix& P = problem().P;
  if (P.is_dense()) {
    g->triangularView<Eigen::Lower>() = P.dense();
  } else {
    // Both triangles (the strict upper one stays P's: MultiplyP reads it there); a
    // full column is copied as such.
    const SparseMatrixd& s = P.sparse();
    const int* outer = s.outerIndexPtr();
    for (int j = 0; j < s.outerSize(); ++j) {
      const int count = outer[j + 1] - outer[j];
      if (count == n_) {
        g->col(j) = Eigen::Map<const Eigen::VectorXd>(s.valuePtr() + outer[j], n_);
        continue;
      }
      g->col(j).setZero();
      for (int k = outer[j]; k < outer[j + 1]; ++k) {
        (*g)(s.innerIndexPtr()[k], j) = s.valuePtr()[k];
      }
    }
    if (g == &G_) p_diag_ = G_.diagonal();
  }
  g->diagonal().array() += delta;
  return CholeskyInPlace(g);
}

void ActiveSetSolver::MultiplyP(const Eigen::VectorXd& x, Eigen::VectorXd* y) const {
  const QpMatrix& P = problem().P;
  if (P.is_dense()) {
    y->noalias() = P.dense() * x;
  } else if (p_in_g_) {
    // P = D + U + Uᵀ with U in the strict upper triangle of G_ (dense kernels).
    *y = p_diag_.cwiseProduct(x);
    y->noalias() += G_.triangularView<Eigen::StrictlyUpper>() * x;
    y->noalias() += G_.triangularView<Eigen::StrictlyUpper>().transpose() * x;
  } else {
    y->noalias() = P.sparse() * x;
  }
}

void ActiveSetSolver::Factorize() {
  factors_ok_ = false;
  G_.resize(n_, n_);
  p_diag_.resize(n_);
  // A sparse P at least 1/8 full is multiplied as dense from its copy in G_.
  p_in_g_ = !problem().P.is_dense() &&
            8.0 * static_cast<double>(problem().P.sparse().nonZeros()) >=
                static_cast<double>(n_) * n_;
  // Exact mode first: a Cholesky factor of P itself with pivots no smaller than
  // kExactPivotRatio of the largest proves P positive definite (so convex) and well
  // enough conditioned for Goldfarb–Idnani alone; one inner solve is then the answer.
  exact_ = false;
  if (n_ > 0 && FactorShifted(0.0, &G_)) {
    const auto pivots = G_.diagonal().cwiseAbs2();
    if (pivots.minCoeff() >= kExactPivotRatio * pivots.maxCoeff()) {
      delta_ = 0.0;
      exact_ = true;
      factors_ok_ = true;
    }
  }
  if (!exact_) FactorProximal();
  ResetInverseFactor();
}

void ActiveSetSolver::FactorProximal() {
  // P + δI with δ = proximal·max(1, max|P_ij|), retried with δ × 100 (at most 3 times)
  // when P is only numerically semidefinite. The factorization is also the convexity
  // test of the seam's definition (ConvexityShift): when P + δI has no factor for some
  // δ ≥ δc, then neither has P + δc I, and P is refused as not positive semidefinite.
  const double shift = ConvexityShift(problem().P);
  exact_ = false;
  factors_ok_ = false;
  delta_ = settings().active_set.proximal * std::max(1.0, p_max_);
  for (int attempt = 0; attempt < 4 && !factors_ok_; ++attempt) {
    if (attempt > 0) delta_ *= 100.0;
    factors_ok_ = FactorShifted(delta_, &G_);
    if (!factors_ok_ && delta_ >= shift) {
      RejectProblem(NotConvexMessage(problem().P));
      return;
    }
  }
  // A factor found only for δ > δc (after failures, or for a large
  // settings().active_set.proximal), or none at all: decide convexity by P + δc I itself
  // (rare: a second factorization).
  if (n_ > 0 && (!factors_ok_ || delta_ > shift)) {
    Eigen::MatrixXd check(n_, n_);
    if (!FactorShifted(shift, &check)) {
      RejectProblem(NotConvexMessage(problem().P));
      return;
    }
  }
}

void ActiveSetSolver::ResetInverseFactor() {
  // J0 = L⁻ᵀ is formed when the first constraint enters the working set (FormJ): a
  // solve whose unconstrained minimiser is feasible never needs it.
  j0_formed_ = false;
  j_pending_ = true;
  lazy_solves_ = 0;
}

bool ActiveSetSolver::LeaveExactMode() {
  // The working set is kept as the warm start of the proximal loop, from x as centre.
  // P factored without shift, so P + δI factors too and the problem stays accepted.
  warm_rows_.clear();
  warm_signs_.clear();
  for (int j = 0; j < q_; ++j) {
    warm_rows_.push_back(active_row_(j));
    warm_signs_.push_back(active_sign_(j));
    position_(active_row_(j)) = -1;
  }
  q_ = 0;
  FactorProximal();
  ResetInverseFactor();
  center_ = x_;
  have_center_ = true;
  return factors_ok_ && RebuildWorkingSet(warm_rows_, warm_signs_);
}

bool ActiveSetSolver::FormJ() {
  if (!j0_formed_) {
    // X = L⁻¹ by forward substitution on the columns of I, as axpys along the columns
    // of L (n³/3 flops, contiguous and vectorized); J0 = Xᵀ, upper triangular.
    J_.setZero();
    for (int j = 0; j < n_; ++j) {
      auto x = J_.col(j);
      x(j) = 1.0;
      for (int k = j; k < n_; ++k) {
        x(k) /= G_(k, k);
        if (k + 1 < n_) x.tail(n_ - k - 1).noalias() -= x(k) * G_.col(k).tail(n_ - k - 1);
      }
    }
    J0_.noalias() = J_.transpose();
    R_.setZero();
    j0_formed_ = true;
    j0_finite_ = J0_.allFinite();
    j_pending_ = true;
  }
  if (!j0_finite_) return false;
  if (j_pending_) {
    J_ = J0_;
    j_pending_ = false;
  }
  return true;
}

void ActiveSetSolver::ClassifyRows() {
  const QpProblem& p = problem();
  for (int i = 0; i < m_; ++i) {
    const bool has_l = p.l(i) > -kQpInfinity;
    const bool has_u = p.u(i) < kQpInfinity;
    if (!has_l && !has_u) {
      row_kind_(i) = 0;
    } else if (has_l && has_u && p.l(i) == p.u(i)) {
      row_kind_(i) = 2;
    } else {
      row_kind_(i) = 1;
    }
  }
}

void ActiveSetSolver::ResetFactors() {
  j_pending_ = true;  // J = J0, formed when first needed (FormJ).
  for (int j = 0; j < q_; ++j) position_(active_row_(j)) = -1;
  q_ = 0;
  factors_valid_ = true;
}

double ActiveSetSolver::Bound(int row, int sign) const {
  return sign > 0 ? problem().l(row) : -problem().u(row);
}

bool ActiveSetSolver::ComputeNormalProduct(int row, int sign) {
  if (j_pending_ && !FormJ()) return false;
  d_.setZero();
  for (RowMatrix::InnerIterator it(A_, row); it; ++it) {
    d_.noalias() += (sign * it.value()) * J_.row(it.index()).transpose();
  }
  return true;
}

bool ActiveSetSolver::AddToFactors(int row, int sign, bool equality) {
  // d = Jᵀn has been computed; rotate d(q+1..n−1) into d(q).
  const double norm_d = d_.norm();
  const double norm_d2 = d_.tail(n_ - q_).norm();
  if (!(norm_d2 > kDependence * norm_d)) return false;
  for (int j = n_ - 1; j > q_; --j) {
    double c, s, h;
    Givens(d_(j - 1), d_(j), &c, &s, &h);
    if (s == 0.0) continue;
    d_(j - 1) = h;
    d_(j) = 0.0;
    RotateColumns(c, s, J_.col(j - 1).data(), J_.col(j).data(), n_);
  }
  R_.col(q_).head(q_ + 1) = d_.head(q_ + 1);
  active_row_(q_) = row;
  active_sign_(q_) = sign;
  active_eq_(q_) = equality ? 1 : 0;
  u_(q_) = 0.0;
  position_(row) = q_;
  ++q_;
  return true;
}

void ActiveSetSolver::DropFromFactors(int k) {
  position_(active_row_(k)) = -1;
  for (int j = k; j < q_ - 1; ++j) {
    R_.col(j).head(j + 2) = R_.col(j + 1).head(j + 2);
    active_row_(j) = active_row_(j + 1);
    active_sign_(j) = active_sign_(j + 1);
    active_eq_(j) = active_eq_(j + 1);
    u_(j) = u_(j + 1);
    position_(active_row_(j)) = j;
  }
  for (int j = k; j < q_ - 1; ++j) {
    double c, s, h;
    Givens(R_(j, j), R_(j + 1, j), &c, &s, &h);
    R_(j, j) = h;
    R_(j + 1, j) = 0.0;
    if (s == 0.0) continue;
    for (int col = j + 1; col < q_ - 1; ++col) {
      const double t1 = R_(j, col);
      const double t2 = R_(j + 1, col);
      R_(j, col) = c * t1 + s * t2;
      R_(j + 1, col) = -s * t1 + c * t2;
    }
    RotateColumns(c, s, J_.col(j).data(), J_.col(j + 1).data(), n_);
  }
  --q_;
  R_.col(q_).setZero();
}

void ActiveSetSolver::ComputeEqpSolution() {
  ax_fresh_ = false;
  if (q_ == 0 && j_pending_ && lazy_solves_ < kLazySolves) {
    // Empty working set, J not formed: x = −G⁻¹a = −L⁻ᵀL⁻¹a by two triangular solves.
    ++lazy_solves_;
    x_ = -a_;
    G_.triangularView<Eigen::Lower>().solveInPlace(x_);
    G_.triangularView<Eigen::Lower>().transpose().solveInPlace(x_);
    return;
  }
  // x = −J₂J₂ᵀa + J₁R⁻ᵀb, u = R⁻¹(R⁻ᵀb + J₁ᵀa).
  if (j_pending_ && !FormJ()) {
    x_.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  w_.noalias() = J_.transpose() * a_;
  for (int j = 0; j < q_; ++j) v_(j) = Bound(active_row_(j), active_sign_(j));
  if (q_ > 0) {
    R_.topLeftCorner(q_, q_).transpose().triangularView<Eigen::Lower>().solveInPlace(
        v_.head(q_));
    u_.head(q_) = v_.head(q_) + w_.head(q_);
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(u_.head(q_));
    w_.head(q_) = v_.head(q_);
  }
  w_.tail(n_ - q_) = -w_.tail(n_ - q_);
  x_.noalias() = J_ * w_;
}

bool ActiveSetSolver::DropNegativeMultipliers() {
  bool dropped = false;
  while (q_ > 0) {
    const double scale = std::max(1.0, u_.head(q_).cwiseAbs().maxCoeff());
    int worst = -1;
    double most = -1e-12 * scale;
    for (int j = 0; j < q_; ++j) {
      if (!active_eq_(j) && u_(j) < most) {
        most = u_(j);
        worst = j;
      }
    }
    if (worst < 0) break;
    DropFromFactors(worst);
    ComputeEqpSolution();
    ++iterations_;
    dropped = true;
  }
  return dropped;
}

bool ActiveSetSolver::RebuildWorkingSet(const std::vector<int>& rows,
                                        const std::vector<int>& signs) {
  ResetFactors();
  for (int i = 0; i < m_ && q_ < n_; ++i) {
    if (row_kind_(i) != 2) continue;
    if (!ComputeNormalProduct(i, 1)) return false;
    AddToFactors(i, 1, true);
  }
  for (size_t k = 0; k < rows.size() && q_ < n_; ++k) {
    const int i = rows[k];
    if (row_kind_(i) != 1 || position_(i) >= 0) continue;
    if (!std::isfinite(Bound(i, signs[k])) || std::abs(Bound(i, signs[k])) >= kQpInfinity)
      continue;
    if (!ComputeNormalProduct(i, signs[k])) return false;
    AddToFactors(i, signs[k], false);
  }
  return true;
}

bool ActiveSetSolver::OutOfTime() const { return Now() > deadline_; }

ActiveSetSolver::InnerStatus ActiveSetSolver::SolveInner() {
  const QpProblem& p = problem();
  ComputeEqpSolution();
  DropNegativeMultipliers();
  set_aside_.setZero();
  int refinements = 0;
  int infeasible_refinements = 0;
  // x and u were just computed from the factors: a refinement would repeat them.
  bool just_refined = true;
  while (true) {
    if (j0_formed_ && !j0_finite_) return InnerStatus::kNumericalError;
    if (iterations_ >= settings().max_iterations) return InnerStatus::kMaxIterations;
    if (OutOfTime()) return InnerStatus::kTimeLimit;
    // Step 1: the most violated row (per unit row norm).
    ax_.noalias() = A_ * x_;
    ax_fresh_ = true;
    int pick = -1;
    int pick_sign = 0;
    double best = 0.0;
    for (int i = 0; i < m_; ++i) {
      if (row_kind_(i) == 0 || position_(i) >= 0 || set_aside_(i)) continue;
      const double below = p.l(i) > -kQpInfinity ? p.l(i) - ax_(i) : -kInf;
      const double above = p.u(i) < kQpInfinity ? ax_(i) - p.u(i) : -kInf;
      const double viol = std::max(below, above);
      if (!(viol > feasibility_tol_)) continue;
      if (row_norm_(i) == 0.0) return InnerStatus::kInfeasible;
      const double score = viol / row_norm_(i);
      if (score > best) {
        best = score;
        pick = i;
        pick_sign = below >= above ? 1 : -1;
      }
    }
    if (pick < 0) {
      if (just_refined || refinements >= kMaxRefinements) return InnerStatus::kOptimal;
      ++refinements;
      just_refined = true;
      ComputeEqpSolution();
      DropNegativeMultipliers();
      continue;
    }
    just_refined = false;
    const bool equality = row_kind_(pick) == 2;
    const double b = Bound(pick, pick_sign);
    double u_plus = 0.0;
    // Step 2: move towards satisfying row `pick`, dropping blocking constraints.
    while (true) {
      ++iterations_;
      if (iterations_ > settings().max_iterations) return InnerStatus::kMaxIterations;
      if (!ComputeNormalProduct(pick, pick_sign)) return InnerStatus::kNumericalError;
      const double norm_d = d_.norm();
      const double norm_d2 = d_.tail(n_ - q_).norm();
      const bool dependent = !(norm_d2 > kDependence * norm_d);
      if (q_ > 0) {
        r_.head(q_) = d_.head(q_);
        R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r_.head(q_));
      }
      double t1 = kInf;
      int drop = -1;
      if (q_ > 0) {
        const double r_tol = 1e-12 * r_.head(q_).cwiseAbs().maxCoeff();
        for (int j = 0; j < q_; ++j) {
          if (active_eq_(j) || !(r_(j) > r_tol)) continue;
          const double ratio = std::max(0.0, u_(j)) / r_(j);
          if (ratio < t1) {
            t1 = ratio;
            drop = j;
          }
        }
      }
      double slack = 0.0;  // nᵀx − b < 0.
      for (RowMatrix::InnerIterator it(A_, pick); it; ++it)
        slack += it.value() * x_(it.index());
      slack = pick_sign * slack - b;
      double t2 = kInf;
      if (!dependent) t2 = std::max(0.0, -slack) / (norm_d2 * norm_d2);
      if (t1 == kInf && t2 == kInf && infeasible_refinements < kMaxRefinements) {
        // First recompute x and u from the factors: the violation may be drift of the
        // updated iterate rather than a property of the working set.
        ++infeasible_refinements;
        ComputeEqpSolution();
        DropNegativeMultipliers();
        break;
      }
      if (t1 == kInf && t2 == kInf) {
        // n_p = N r with no multiplier able to decrease: max n_pᵀx over the working set
        // is the current value, so the problem is infeasible by -slack. A shortfall
        // within eps_abs or within rounding of the row is no certificate: set the row
        // aside for this inner solve (the residual test of the outer loop judges it).
        const double noise =
            1e-9 *
            std::max({1.0, std::abs(b), row_norm1_(pick) * x_.lpNorm<Eigen::Infinity>()});
        if (-slack > std::max(settings().eps_abs, noise)) return InnerStatus::kInfeasible;
        set_aside_(pick) = 1;
        break;
      }
      const double t = std::min(t1, t2);
      if (!dependent) {
        z_.noalias() = J_.rightCols(n_ - q_) * d_.tail(n_ - q_);
        x_.noalias() += t * z_;
        ax_fresh_ = false;
      }
      if (q_ > 0) u_.head(q_).noalias() -= t * r_.head(q_);
      u_plus += t;
      if (t2 <= t1) {
        AddToFactors(pick, pick_sign, equality);
        u_(q_ - 1) = u_plus;
        break;
      }
      DropFromFactors(drop);
      if (OutOfTime()) return InnerStatus::kTimeLimit;
    }
  }
}

void ActiveSetSolver::MultipliersToY(Eigen::VectorXd* y) const {
  y->setZero();
  for (int j = 0; j < q_; ++j) (*y)(active_row_(j)) = -active_sign_(j) * u_(j);
}

void ActiveSetSolver::Residuals(const Eigen::VectorXd& y, double* primal, double* dual,
                                double* gap) {
  const QpProblem& p = problem();
  if (!ax_fresh_) ax_.noalias() = A_ * x_;  // Else the last scan's A x is current.
  double worst = 0.0;
  for (int i = 0; i < m_; ++i) {
    if (p.u(i) < kQpInfinity) worst = std::max(worst, ax_(i) - p.u(i));
    if (p.l(i) > -kQpInfinity) worst = std::max(worst, p.l(i) - ax_(i));
  }
  *primal = worst;
  MultiplyP(x_, &grad_);
  grad_ += p.q;
  // y (MultipliersToY) is zero off the working set: Aᵀy, (Ax)ᵀy and the support term
  // are sums over its rows.
  double ax_y = 0.0;
  double support = 0.0;
  for (int j = 0; j < q_; ++j) {
    const int i = active_row_(j);
    const double yi = y(i);
    for (RowMatrix::InnerIterator it(A_, i); it; ++it)
      grad_(it.index()) += yi * it.value();
    ax_y += ax_(i) * yi;
    if (yi > 0.0 && p.u(i) < kQpInfinity) support += p.u(i) * yi;
    if (yi < 0.0 && p.l(i) > -kQpInfinity) support += p.l(i) * yi;
  }
  *dual = n_ > 0 ? grad_.lpNorm<Eigen::Infinity>() : 0.0;
  // The seam's duality gap |xᵀPx + qᵀx + support(y)|, with xᵀPx + qᵀx = xᵀ∇ − (Ax)ᵀy.
  *gap = std::abs(x_.dot(grad_) - ax_y + support);
}

bool ActiveSetSolver::UnboundedDirection() {
  const QpProblem& p = problem();
  direction_ = x_ - center_;
  const double norm = direction_.lpNorm<Eigen::Infinity>();
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  direction_ /= norm;
  const double q_scale = std::max(1.0, p.q.lpNorm<Eigen::Infinity>());
  if (!(p.q.dot(direction_) < -kUnboundedTol * q_scale)) return false;
  MultiplyP(direction_, &px_);
  if (px_.lpNorm<Eigen::Infinity>() > kUnboundedTol * std::max(1.0, p_max_)) return false;
  ad_.noalias() = A_ * direction_;
  for (int i = 0; i < m_; ++i) {
    const double tol = kUnboundedTol * std::max(1.0, row_norm1_(i));
    if (p.u(i) < kQpInfinity && ad_(i) > tol) return false;
    if (p.l(i) > -kQpInfinity && ad_(i) < -tol) return false;
  }
  return true;
}

void ActiveSetSolver::DoUpdateVectors() { ClassifyRows(); }

void ActiveSetSolver::DoUpdateMatrices() {
  // Same sizes and pattern (the seam checked): refactor in place, without allocation.
  // The working set becomes the warm start of the next Solve (its factors are rebuilt
  // there); the proximal centre is kept.
  warm_rows_.clear();
  warm_signs_.clear();
  for (int j = 0; j < q_; ++j) {
    warm_rows_.push_back(active_row_(j));  // Capacity m_ (DoSetup): no allocation.
    warm_signs_.push_back(active_sign_(j));
    position_(active_row_(j)) = -1;
  }
  q_ = 0;
  LoadMatrices(/*update=*/true);
  factors_valid_ = false;
  pending_working_set_ = true;
}

void ActiveSetSolver::DoWarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  if (x.size() > 0) {
    center_ = x;
    have_center_ = true;
  }
  if (y.size() > 0) {
    warm_rows_.clear();
    warm_signs_.clear();
    for (int i = 0; i < m_; ++i) {
      if (y(i) > 0.0 && problem().u(i) < kQpInfinity) {
        warm_rows_.push_back(i);
        warm_signs_.push_back(-1);
      } else if (y(i) < 0.0 && problem().l(i) > -kQpInfinity) {
        warm_rows_.push_back(i);
        warm_signs_.push_back(1);
      }
    }
    pending_working_set_ = true;
  }
}

void ActiveSetSolver::DoSolve(QpResult* result) {
  deadline_ = Now() + settings().time_limit_s;
  iterations_ = 0;
  outer_iterations_ = 0;
  result->x.setZero(n_);
  result->y.setZero(m_);
  if (!factors_ok_) {
    result->status = QpStatus::kNumericalError;
    result->message = "Cholesky factorization of P + delta*I failed";
    return;
  }
  if (!settings().warm_start) {
    warm_rows_.clear();
    warm_signs_.clear();
    pending_working_set_ = true;
    have_center_ = false;
  }
  if (pending_working_set_ || !factors_valid_) {
    pending_working_set_ = false;
    if (!RebuildWorkingSet(warm_rows_, warm_signs_)) {
      result->status = QpStatus::kNumericalError;
      result->message = kInverseFactorFailed;
      return;
    }
  } else {
    // Keep the factors; drop rows whose active bound is gone, refresh equality flags.
    for (int j = q_ - 1; j >= 0; --j) {
      const int i = active_row_(j);
      const double bnd = Bound(i, active_sign_(j));
      if (row_kind_(i) == 0 || std::abs(bnd) >= kQpInfinity) {
        DropFromFactors(j);
      } else {
        active_eq_(j) = row_kind_(i) == 2 ? 1 : 0;
      }
    }
  }
  if (!have_center_) center_.setZero();

  QpStatus status = QpStatus::kMaxIterations;
  double best_dual = kInf;
  int since_best = 0;
  int unbounded_hits = 0;
  double beta = 0.0;  // Extrapolation of the centre (see below).
  double primal = kInf;
  double dual = kInf;
  double gap = kInf;
  double last_gap = kInf;
  int gap_iterations = 0;
  while (true) {
    a_ = problem().q - delta_ * center_;
    const InnerStatus inner = SolveInner();
    ++outer_iterations_;
    if (inner == InnerStatus::kInfeasible) {
      status = QpStatus::kPrimalInfeasible;
      break;
    }
    if (inner == InnerStatus::kMaxIterations) {
      status = QpStatus::kMaxIterations;
      break;
    }
    if (inner == InnerStatus::kTimeLimit) {
      status = QpStatus::kTimeLimit;
      break;
    }
    if (inner == InnerStatus::kNumericalError) {
      status = QpStatus::kNumericalError;
      result->message = kInverseFactorFailed;
      break;
    }
    MultipliersToY(&y_);
    Residuals(y_, &primal, &dual, &gap);
    if (settings().verbose) {
      std::printf(
          "active_set: outer %3d  working set %5d  changes %7d  primal %.2e  "
          "dual %.2e  gap %.2e\n",
          outer_iterations_, q_, iterations_, primal, dual, gap);
    }
    if (exact_) {
      // Without a proximal term the inner solution is the QP's; more outer iterations
      // would repeat it. Residuals above eps_abs (rounding on an ill-conditioned P)
      // hand the solve to the proximal loop, from this working set.
      if (primal <= settings().eps_abs && dual <= settings().eps_abs) {
        status = QpStatus::kSolved;
        break;
      }
      if (!LeaveExactMode()) {
        status = QpStatus::kNumericalError;
        result->message = kInverseFactorFailed;
        break;
      }
      continue;
    }
    if (primal <= settings().eps_abs && dual <= settings().eps_abs) {
      // The residuals are met, so (x, y) is a solution whatever ends the loop now. The
      // gap, xᵀ(dual residual) on the working set, can still exceed eps_abs when ‖x‖ is
      // large: further proximal steps shrink it while they halve it, at most
      // kGapIterations times (rounding bounds it on large objectives).
      if (gap <= settings().eps_abs || gap > 0.5 * last_gap ||
          gap_iterations >= kGapIterations || OutOfTime()) {
        status = QpStatus::kSolved;
        break;
      }
      last_gap = gap;
      ++gap_iterations;
    } else {
      if (UnboundedDirection()) {
        if (++unbounded_hits >= 2) {
          status = QpStatus::kDualInfeasible;
          break;
        }
      } else {
        unbounded_hits = 0;
      }
      if (dual < 0.9 * best_dual) {
        best_dual = dual;
        since_best = 0;
      } else if (++since_best >= kStallIterations) {
        const bool close = primal <= kInaccurateFactor * settings().eps_abs &&
                           dual <= kInaccurateFactor * settings().eps_abs;
        status = close ? QpStatus::kSolvedInaccurate : QpStatus::kNumericalError;
        result->message = "proximal iterations stalled";
        break;
      }
      if (outer_iterations_ >= kMaxProximalIterations) {
        status = QpStatus::kMaxIterations;
        result->message = "proximal iteration limit";
        break;
      }
      if (OutOfTime()) {
        status = QpStatus::kTimeLimit;
        break;
      }
    }
    // Drift detection: on a face where P is flat the proximal steps repeat (x moves by
    // the same vector each outer iteration); then the next centre is extrapolated
    // along the step, with a factor doubling while the steps keep repeating.
    step_ = x_ - center_;
    const double step_norm = step_.norm();
    if (outer_iterations_ > 1 && (step_ - step_prev_).norm() <= 0.1 * step_norm) {
      beta = beta > 0.0 ? std::min(2.0 * beta, 1e12) : 1.0;
    } else {
      beta = 0.0;
    }
    step_prev_ = step_;
    center_ = x_ + beta * step_;
  }
  MultipliersToY(&y_);
  result->status = status;
  result->x = x_;
  result->y = y_;
  result->iterations = iterations_;
  const bool finite = x_.allFinite();
  if (status == QpStatus::kDualInfeasible || !finite) {
    have_center_ = false;
    if (!finite) ResetFactors();
  } else {
    center_ = x_;
    have_center_ = true;
  }
}

std::unique_ptr<QpSolver> MakeActiveSetSolver() {
  return std::make_unique<ActiveSetSolver>();
}

}  // namespace ampc
