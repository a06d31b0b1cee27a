// The ipm backend's dense engine: the bounds and inequalities eliminated into the n × n
// normal matrix P + ρI + A_eᵀA_e/δ + Aᵀ Θ A, factored by a dense Cholesky (Eigen LLT).

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>

#include "ampc/solvers/ipm/ipm_engine_internal.h"

namespace ampc::internal {

namespace {

class DenseEngine final : public IpmLinearEngine {
 public:
  explicit DenseEngine(const IpmData& data);

  IpmEngine kind() const override { return IpmEngine::kDense; }
  int order() const override { return data_.n; }
  bool CheckConvex(double shift) override;
  bool Factor(const IpmNewton& nt) override;
  void Solve(IpmNewton* nt) override;

 private:
  // The scaled dense P and A, the rows of A in the normal matrix (equality and general
  // rows) weighted, the normal matrix and its factor.
  Eigen::MatrixXd Pd_, Ad_, B_, N_;
  std::vector<int> dense_rows_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd t_m_;  // m: scratch of the right-hand side.
};

DenseEngine::DenseEngine(const IpmData& d) : IpmLinearEngine(d) {
  Pd_ = Eigen::MatrixXd(d.P);
  Ad_ = Eigen::MatrixXd(d.A);
  for (int i = 0; i < d.m; ++i) {
    if (d.rows.kind[i] == kEqualityRow || d.rows.kind[i] == kGeneralRow)
      dense_rows_.push_back(i);
  }
  B_.setZero(static_cast<Eigen::Index>(dense_rows_.size()), d.n);
  N_.setZero(d.n, d.n);
  llt_.compute(Eigen::MatrixXd::Identity(d.n, d.n));  // Sizes the factor's storage.
  t_m_.setZero(d.m);
}

// By a dense Cholesky factor of all of P0 + shift·I.
bool DenseEngine::CheckConvex(double shift) {
  Eigen::MatrixXd S = Eigen::MatrixXd(data_.P0);
  S.diagonal().array() += shift;
  Eigen::LLT<Eigen::MatrixXd> chol(S);
  return chol.info() == Eigen::Success;
}

bool DenseEngine::Factor(const IpmNewton& nt) {
  const IpmRows& rows = data_.rows;
  IpmPhase phase(IpmProfile::kAssembly);
  N_ = Pd_;
  N_.diagonal().array() += nt.rho;
  for (int i = 0; i < data_.m; ++i) {
    if (rows.kind[i] == kBoundRow) {
      N_(rows.bound_col[i], rows.bound_col[i]) +=
          nt.theta[i] * rows.bound_a[i] * rows.bound_a[i];
    }
  }
  for (size_t r = 0; r < dense_rows_.size(); ++r) {
    const int i = dense_rows_[r];
    const double w = rows.kind[i] == kEqualityRow ? 1.0 / nt.delta_eq : nt.theta[i];
    B_.row(static_cast<Eigen::Index>(r)) = std::sqrt(w) * Ad_.row(i);
  }
  if (!dense_rows_.empty()) N_.selfadjointView<Eigen::Lower>().rankUpdate(B_.transpose());
  const IpmPhase factor(IpmProfile::kFactorization);
  llt_.compute(N_);
  return llt_.info() == Eigen::Success;
}

void DenseEngine::Solve(IpmNewton* nt) {
  const IpmPhase phase(IpmProfile::kSolve);
  if (IpmProfile* profile = CurrentIpmProfile()) ++profile->solves;
  IpmNormalRhs(data_, *nt, &t_m_, &nt->dx);
  llt_.solveInPlace(nt->dx);
  IpmNormalRowSteps(data_, nt);
}

}  // namespace

std::unique_ptr<IpmLinearEngine> MakeIpmDenseEngine(const IpmData& data) {
  return std::make_unique<DenseEngine>(data);
}

}  // namespace ampc::internal
