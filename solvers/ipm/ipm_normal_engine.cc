// The ipm backend's sparse normal-equations engine: the normal matrix of the dense
// engine, P + ρI + Aᵀ diag(w) A over the bounds, equality and general rows, in sparse
// form, factored by CHOLMOD's supernodal Cholesky (symbolic analysis once).

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/CholmodSupport>

#include "ampc/solvers/ipm/ipm_engine_internal.h"

namespace ampc::internal {

namespace {

class NormalEngine final : public IpmLinearEngine {
 public:
  NormalEngine(const IpmData& data, IpmMode mode) : IpmLinearEngine(data), mode_(mode) {}

  // The normal matrix's pattern and its analysis at ρ, δ_eq and Θ = 1; false when
  // CHOLMOD fails.
  bool Analyze(double rho, double delta_eq);

  IpmEngine kind() const override { return IpmEngine::kNormal; }
  int order() const override { return data_.n; }
  double FactorFlops() const override { return flops_; }
  bool CheckConvex(double shift) override;
  bool Factor(const IpmNewton& nt) override;
  void Solve(IpmNewton* nt) override;

 private:
  // Ns = P + diag + Bᵀ W B at ρ, δ_eq and Θ.
  void Assemble(double rho, double delta_eq, const Eigen::VectorXd& theta);

  const IpmMode mode_;  // kSpeed: refinement only where the residual needs it.
  int solves_since_factor_ = 0;
  std::vector<int> rows_;  // Equality and general rows.
  double flops_ = 0.0;     // Of the normal matrix's factor.
  // The rows as a sparse matrix, weighted, the diagonal and the normal matrix.
  SparseMatrixd Bs_, Bw_, Ns_, Dg_;
  Eigen::VectorXd row_weight_;
  Eigen::CholmodSupernodalLLT<SparseMatrixd, Eigen::Lower> chol_;
  Eigen::VectorXd t_m_;  // m: scratch of the right-hand side.
};

bool NormalEngine::Analyze(double rho, double delta_eq) {
  const IpmData& d = data_;
  rows_.clear();
  for (int i = 0; i < d.m; ++i) {
    if (d.rows.kind[i] == kEqualityRow || d.rows.kind[i] == kGeneralRow)
      rows_.push_back(i);
  }
  std::vector<Eigen::Triplet<double, int>> t;
  std::vector<int> position(d.m, -1);
  for (size_t r = 0; r < rows_.size(); ++r) position[rows_[r]] = static_cast<int>(r);
  for (int j = 0; j < d.n; ++j) {
    for (SparseMatrixd::InnerIterator it(d.A, j); it; ++it) {
      if (position[it.row()] >= 0) t.emplace_back(position[it.row()], j, it.value());
    }
  }
  Bs_.resize(static_cast<Eigen::Index>(rows_.size()), d.n);
  Bs_.setFromTriplets(t.begin(), t.end());
  Bs_.makeCompressed();
  row_weight_.setOnes(static_cast<Eigen::Index>(rows_.size()));
  Dg_.resize(d.n, d.n);
  Dg_.setIdentity();
  Dg_.makeCompressed();
  t_m_.setZero(d.m);
  Assemble(rho, delta_eq, Eigen::VectorXd::Ones(d.m));
  chol_.analyzePattern(Ns_);
  flops_ = chol_.cholmod().fl;
  return chol_.info() == Eigen::Success;
}

void NormalEngine::Assemble(double rho, double delta_eq, const Eigen::VectorXd& theta) {
  const IpmData& d = data_;
  const IpmRows& rows = d.rows;
  for (size_t r = 0; r < rows_.size(); ++r) {
    const int i = rows_[r];
    row_weight_[static_cast<Eigen::Index>(r)] =
        std::sqrt(rows.kind[i] == kEqualityRow ? 1.0 / delta_eq : theta[i]);
  }
  Bw_ = Bs_;
  for (int k = 0; k < Bw_.nonZeros(); ++k)
    Bw_.valuePtr()[k] *= row_weight_[Bw_.innerIndexPtr()[k]];
  for (int j = 0; j < d.n; ++j) Dg_.valuePtr()[j] = rho;
  for (int i = 0; i < d.m; ++i) {
    if (rows.kind[i] == kBoundRow)
      Dg_.valuePtr()[rows.bound_col[i]] += theta[i] * rows.bound_a[i] * rows.bound_a[i];
  }
  const SparseMatrixd bt = Bw_.transpose();
  Ns_ = bt * Bw_;
  Ns_ += d.P;
  Ns_ += Dg_;
  Ns_.makeCompressed();
}

// By CHOLMOD's factor of P0 + shift·I.
bool NormalEngine::CheckConvex(double shift) {
  SparseMatrixd S = data_.P0;
  SparseMatrixd I(data_.n, data_.n);
  I.setIdentity();
  S += shift * I;
  Eigen::CholmodSupernodalLLT<SparseMatrixd, Eigen::Lower> pc(S);
  return pc.info() == Eigen::Success;
}

bool NormalEngine::Factor(const IpmNewton& nt) {
  {
    const IpmPhase phase(IpmProfile::kAssembly);
    Assemble(nt.rho, nt.delta_eq, nt.theta);
  }
  const IpmPhase phase(IpmProfile::kFactorization);
  solves_since_factor_ = 0;
  chol_.factorize(Ns_);
  return chol_.info() == Eigen::Success;
}

void NormalEngine::Solve(IpmNewton* nt) {
  const IpmPhase phase(IpmProfile::kSolve);
  IpmProfile* profile = CurrentIpmProfile();
  if (profile != nullptr) ++profile->solves;
  Eigen::VectorXd& dx = nt->dx;
  IpmNormalRhs(data_, *nt, &t_m_, &dx);
  const Eigen::VectorXd b = dx;
  dx = chol_.solve(b);
  // Refinement on the normal equations; kSpeed as the KKT engine's (none on the first
  // solve after a factorization, 1e-10 of b on the others).
  const bool speed = mode_ == IpmMode::kSpeed;
  const int steps = speed && solves_since_factor_ == 0 ? 0 : 2;
  const double tol = speed ? 1e-10 : 1e-14;
  ++solves_since_factor_;
  const IpmPhase refine(IpmProfile::kRefinement);
  for (int it = 0; it < steps; ++it) {
    const Eigen::VectorXd r = b - Ns_ * dx;
    if (!(r.lpNorm<Eigen::Infinity>() > tol * (1.0 + b.lpNorm<Eigen::Infinity>()))) break;
    if (profile != nullptr) ++profile->refinements;
    dx += chol_.solve(r);
  }
  IpmNormalRowSteps(data_, nt);
}

}  // namespace

std::unique_ptr<IpmLinearEngine> MakeIpmNormalEngine(const IpmData& data, double rho,
                                                     double delta_eq) {
  return MakeIpmNormalEngine(data, rho, delta_eq, IpmMode::kRobust);
}

std::unique_ptr<IpmLinearEngine> MakeIpmNormalEngine(const IpmData& data, double rho,
                                                     double delta_eq, IpmMode mode) {
  auto engine = std::make_unique<NormalEngine>(data, mode);
  if (!engine->Analyze(rho, delta_eq)) return nullptr;
  return engine;
}

}  // namespace ampc::internal
