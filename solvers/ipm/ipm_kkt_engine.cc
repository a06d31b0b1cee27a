// The ipm backend's KKT engine: the quasi-definite K of the file comment of
// ipm_solver.h, both triangles, factored by a sparse LDLᵀ (SuiteSparse LDL, AMD
// ordering): the symbolic analysis once, a numeric factorization per iteration, each
// solve with iterative refinement against K itself.

#include <algorithm>
#include <memory>
#include <vector>

#include "ampc/solvers/ipm/ipm_engine_internal.h"
#include "ampc/solvers/linalg/csc_kernels_internal.h"
#include "ampc/solvers/linalg/sparse_ldl_internal.h"

namespace ampc::internal {

namespace {

// Position of entry (row, col) in a CSC pattern with sorted rows; −1 when absent.
int FindEntry(const std::vector<int>& ap, const std::vector<int>& ai, int row, int col) {
  const auto first = ai.begin() + ap[col];
  const auto last = ai.begin() + ap[col + 1];
  const auto it = std::lower_bound(first, last, row);
  return it != last && *it == row ? static_cast<int>(it - ai.begin()) : -1;
}

class KktEngine final : public IpmLinearEngine {
 public:
  KktEngine(const IpmData& data, int refinements, IpmMode mode)
      : IpmLinearEngine(data), refinements_(refinements), mode_(mode) {}

  // K's pattern (kp, ki, the value positions) and its analysis; false when AMD refuses.
  bool Analyze();

  IpmEngine kind() const override { return IpmEngine::kKkt; }
  int order() const override { return nk_; }
  double FactorFlops() const override { return ldl_.Flops(); }
  bool KeepsAnalysis() const override { return true; }
  bool CheckConvex(double shift) override;
  bool Factor(const IpmNewton& nt) override;
  void Solve(IpmNewton* nt) override;

 private:
  void FillKkt(const IpmNewton& nt);  // kx: the values of K.

  const int refinements_;  // Iterative refinement steps at most.
  const IpmMode mode_;     // kSpeed: refinement only where the residual needs it.
  int solves_since_factor_ = 0;
  std::vector<int> kidx_;  // Per row of A: its KKT index, or −1.
  int nk_ = 0;
  std::vector<int> kp_, ki_;
  std::vector<double> kx_;
  std::vector<int> p_pos_, a_pos_, at_pos_, diag_;
  SparseLdl ldl_;
  SparseLdl::Factor factor_;
  Eigen::VectorXd b_, sol_, ref_;  // nk: right-hand side, solution, refinement.
};

bool KktEngine::Analyze() {
  const IpmData& d = data_;
  const SparseMatrixd& P = d.P;
  const SparseMatrixd& A = d.A;
  const int n = d.n;
  kidx_ = IpmKktIndices(d, &nk_);
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(P.nonZeros() + 2 * A.nonZeros() + nk_);
  for (int j = 0; j < n; ++j) {
    for (SparseMatrixd::InnerIterator it(P, j); it; ++it)
      t.emplace_back(it.row(), j, 1.0);
    for (SparseMatrixd::InnerIterator it(A, j); it; ++it) {
      const int r = kidx_[it.row()];
      if (r < 0) continue;
      t.emplace_back(r, j, 1.0);
      t.emplace_back(j, r, 1.0);
    }
  }
  for (int k = 0; k < nk_; ++k) t.emplace_back(k, k, 1.0);
  SparseMatrixd K(nk_, nk_);
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  kp_.assign(K.outerIndexPtr(), K.outerIndexPtr() + nk_ + 1);
  ki_.assign(K.innerIndexPtr(), K.innerIndexPtr() + K.nonZeros());
  if (ki_.empty()) ki_.push_back(0);
  kx_.assign(ki_.size(), 0.0);
  p_pos_.assign(P.nonZeros(), -1);
  a_pos_.assign(A.nonZeros(), -1);
  at_pos_.assign(A.nonZeros(), -1);
  diag_.assign(nk_, -1);
  for (int j = 0; j < n; ++j) {
    for (int k = P.outerIndexPtr()[j]; k < P.outerIndexPtr()[j + 1]; ++k)
      p_pos_[k] = FindEntry(kp_, ki_, P.innerIndexPtr()[k], j);
    for (int k = A.outerIndexPtr()[j]; k < A.outerIndexPtr()[j + 1]; ++k) {
      const int r = kidx_[A.innerIndexPtr()[k]];
      if (r < 0) continue;
      a_pos_[k] = FindEntry(kp_, ki_, r, j);
      at_pos_[k] = FindEntry(kp_, ki_, j, r);
    }
  }
  for (int k = 0; k < nk_; ++k) diag_[k] = FindEntry(kp_, ki_, k, k);
  if (!ldl_.Analyze(nk_, kp_, ki_)) return false;
  ldl_.Allocate(&factor_);
  b_.setZero(nk_);
  sol_.setZero(nk_);
  ref_.setZero(nk_);
  return true;
}

// By the inertia of [P + shift·I, 0; 0, −I] on K's pattern (Sylvester).
bool KktEngine::CheckConvex(double shift) {
  const IpmData& d = data_;
  std::fill(kx_.begin(), kx_.end(), 0.0);
  for (int k = 0; k < d.P0.nonZeros(); ++k) kx_[p_pos_[k]] += d.P0.valuePtr()[k];
  for (int j = 0; j < d.n; ++j) kx_[diag_[j]] += shift;
  for (int k = d.n; k < nk_; ++k) kx_[diag_[k]] = -1.0;
  if (!ldl_.Numeric(kp_, ki_, kx_, &factor_)) return false;
  return factor_.PositivePivots() == d.n;
}

bool KktEngine::Factor(const IpmNewton& nt) {
  {
    const IpmPhase phase(IpmProfile::kAssembly);
    FillKkt(nt);
  }
  const IpmPhase phase(IpmProfile::kFactorization);
  solves_since_factor_ = 0;
  if (!ldl_.Numeric(kp_, ki_, kx_, &factor_)) return false;
  return factor_.PositivePivots() == data_.n;  // Quasi-definite: n positive pivots.
}

void KktEngine::FillKkt(const IpmNewton& nt) {
  const IpmData& d = data_;
  const IpmRows& rows = d.rows;
  std::fill(kx_.begin(), kx_.end(), 0.0);
  for (int k = 0; k < d.P.nonZeros(); ++k) kx_[p_pos_[k]] += d.P.valuePtr()[k];
  for (int j = 0; j < d.n; ++j) kx_[diag_[j]] += nt.rho;
  for (int i = 0; i < d.m; ++i) {
    if (rows.kind[i] == kBoundRow) {
      kx_[diag_[rows.bound_col[i]]] += nt.theta[i] * rows.bound_a[i] * rows.bound_a[i];
    }
  }
  for (int k = 0; k < d.A.nonZeros(); ++k) {
    if (a_pos_[k] < 0) continue;
    kx_[a_pos_[k]] = d.A.valuePtr()[k];
    kx_[at_pos_[k]] = d.A.valuePtr()[k];
  }
  for (int i = 0; i < d.m; ++i) {
    if (kidx_[i] < 0) continue;
    kx_[diag_[kidx_[i]]] =
        rows.kind[i] == kEqualityRow ? -nt.delta_eq : -1.0 / nt.theta[i];
  }
}

void KktEngine::Solve(IpmNewton* nt) {
  const IpmPhase phase(IpmProfile::kSolve);
  IpmProfile* profile = CurrentIpmProfile();
  if (profile != nullptr) ++profile->solves;
  Eigen::VectorXd& b = b_;
  IpmKktRhs(data_, kidx_, *nt, &b);
  sol_ = b;
  ldl_.Solve(factor_, sol_.data());
  // Iterative refinement against K itself (rounding of the factorization). kSpeed:
  // none on the first solve after a factorization (the predictor, which only sets the
  // centring), and on the others only while the residual exceeds 1e-10 of b (kRobust:
  // 1e-14), as HPIPM's speed mode refines the corrector alone.
  const bool speed = mode_ == IpmMode::kSpeed;
  const int steps = speed && solves_since_factor_ == 0 ? 0 : refinements_;
  const double tol = speed ? 1e-10 : 1e-14;
  ++solves_since_factor_;
  if (steps > 0) {
    const IpmPhase refine(IpmProfile::kRefinement);
    Eigen::VectorXd& r = ref_;
    for (int it = 0; it < steps; ++it) {
      r = b;
      for (int j = 0; j < nk_; ++j) {
        const double sj = sol_[j];
        for (int k = kp_[j]; k < kp_[j + 1]; ++k) r[ki_[k]] -= kx_[k] * sj;
      }
      const double rn = r.lpNorm<Eigen::Infinity>();
      if (!(rn > tol * (1.0 + b.lpNorm<Eigen::Infinity>()))) break;
      if (profile != nullptr) ++profile->refinements;
      ldl_.Solve(factor_, r.data());
      sol_ += r;
    }
  }
  nt->dx = sol_.head(data_.n);
  Multiply(data_.A, nt->dx, &nt->adx);
  IpmKktRowSteps(data_, kidx_, sol_, nt);
}

}  // namespace

std::unique_ptr<IpmLinearEngine> MakeIpmKktEngine(const IpmData& data, int refinements) {
  return MakeIpmKktEngine(data, refinements, IpmMode::kRobust);
}

std::unique_ptr<IpmLinearEngine> MakeIpmKktEngine(const IpmData& data, int refinements,
                                                  IpmMode mode) {
  auto engine = std::make_unique<KktEngine>(data, refinements, mode);
  if (!engine->Analyze()) return nullptr;
  return engine;
}

}  // namespace ampc::internal
