// The ipm backend's dense engine: the bounds and inequalities eliminated into the n × n
// normal matrix P + ρI + A_eᵀA_e/δ + Aᵀ Θ A, factored in place by a dense Cholesky (Eigen
// LLT on the normal matrix's own storage). It keeps dense copies of P and of A's equality
// and general rows only (bound rows go on the diagonal), and the convexity test factors
// in the normal matrix's storage too: a set-up touches as little fresh memory as it can.

#include <cmath>
#include <memory>
#include <vector>

#include <Eigen/Cholesky>

#include "ampc/solvers/ipm/ipm_engine_internal.h"
#include "ampc/solvers/linalg/csc_kernels_internal.h"

namespace ampc::internal {

namespace {

class DenseEngine final : public IpmLinearEngine {
 public:
  DenseEngine(const IpmData& data, bool dense_products);

  IpmEngine kind() const override { return IpmEngine::kDense; }
  int order() const override { return data_.n; }
  bool CheckConvex(double shift) override;
  bool Factor(const IpmNewton& nt) override;
  void Solve(IpmNewton* nt) override;
  void Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                Eigen::VectorXd* ax, Eigen::VectorXd* px, Eigen::VectorXd* aty) override;

 private:
  const bool dense_products_;  // P x by the dense copy (kSpeed), else the sparse P.
  // The scaled dense P, A's equality and general rows (dense_rows_, in that order) dense
  // and weighted, and the normal matrix, which llt_ factors in place.
  Eigen::MatrixXd Pd_, Ar_, B_, N_;
  std::vector<int> dense_rows_;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt_;
  Eigen::VectorXd t_m_;  // m: scratch of the right-hand side.
};

DenseEngine::DenseEngine(const IpmData& d, bool dense_products)
    : IpmLinearEngine(d),
      dense_products_(dense_products),
      N_(Eigen::MatrixXd::Zero(d.n, d.n)),
      llt_(N_) {  // llt_ works on N_'s storage from here on.
  Pd_ = d.P;
  for (int i = 0; i < d.m; ++i) {
    if (d.rows.kind[i] == kEqualityRow || d.rows.kind[i] == kGeneralRow)
      dense_rows_.push_back(i);
  }
  const auto r = static_cast<Eigen::Index>(dense_rows_.size());
  if (r > 0) {
    // A's rows by a transposed copy: its columns are the rows, so they gather in one
    // pass.
    const SparseMatrixd At = d.A.transpose();
    Ar_.setZero(r, d.n);
    for (Eigen::Index k = 0; k < r; ++k) {
      for (SparseMatrixd::InnerIterator it(At, dense_rows_[k]); it; ++it)
        Ar_(k, it.row()) = it.value();
    }
  }
  B_.setZero(r, d.n);
  t_m_.setZero(d.m);
}

// By a dense Cholesky factor of all of P0 + shift·I, in N_ (Factor rebuilds it).
bool DenseEngine::CheckConvex(double shift) {
  N_ = data_.P0;
  N_.diagonal().array() += shift;
  llt_.compute(N_);
  return llt_.info() == Eigen::Success;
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
    B_.row(static_cast<Eigen::Index>(r)) =
        std::sqrt(w) * Ar_.row(static_cast<Eigen::Index>(r));
  }
  if (!dense_rows_.empty()) N_.selfadjointView<Eigen::Lower>().rankUpdate(B_.transpose());
  const IpmPhase factor(IpmProfile::kFactorization);
  llt_.compute(N_);
  return llt_.info() == Eigen::Success;
}

void DenseEngine::Products(const Eigen::VectorXd& x, const Eigen::VectorXd& yfull,
                           Eigen::VectorXd* ax, Eigen::VectorXd* px,
                           Eigen::VectorXd* aty) {
  if (!dense_products_) {
    IpmLinearEngine::Products(x, yfull, ax, px, aty);
    return;
  }
  Multiply(data_.A, x, ax);
  px->noalias() = Pd_ * x;
  MultiplyTransposed(data_.A, yfull, aty);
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
  return std::make_unique<DenseEngine>(data, false);
}

std::unique_ptr<IpmLinearEngine> MakeIpmDenseEngine(const IpmData& data,
                                                    bool dense_products) {
  return std::make_unique<DenseEngine>(data, dense_products);
}

}  // namespace ampc::internal
