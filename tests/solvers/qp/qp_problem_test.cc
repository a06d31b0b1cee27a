#include "ampc/solvers/qp/qp_problem.h"

#include <utility>

#include <gtest/gtest.h>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {
namespace {

QpProblem SmallProblem() {
  QpProblem p;
  Eigen::MatrixXd P(2, 2);
  P << 4.0, 1.0, 1.0, 2.0;
  p.P = P;
  p.q = Eigen::Vector2d(1.0, 1.0);
  Eigen::MatrixXd A(3, 2);
  A << 1.0, 1.0, 1.0, 0.0, 0.0, 1.0;
  p.A = A;
  p.l = Eigen::Vector3d(1.0, 0.0, 0.0);
  p.u = Eigen::Vector3d(1.0, 0.7, 0.7);
  return p;
}

TEST(QpProblemTest, ValidProblemPasses) {
  EXPECT_EQ(ValidateQpProblem(SmallProblem()), "");
}

TEST(QpProblemTest, ValidationNamesTheProblem) {
  QpProblem p = SmallProblem();
  p.l(1) = 2.0;
  EXPECT_NE(ValidateQpProblem(p).find("l > u at row 1"), std::string::npos);

  p = SmallProblem();
  Eigen::MatrixXd asym = p.P.dense();
  asym(0, 1) = 3.0;
  p.P = asym;
  EXPECT_NE(ValidateQpProblem(p).find("not symmetric"), std::string::npos);

  p = SmallProblem();
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 0.0, 0.0, -1.0;
  p.P = indefinite;
  EXPECT_NE(ValidateQpProblem(p).find("not convex"), std::string::npos);

  p = SmallProblem();
  p.q(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(ValidateQpProblem(p).find("q has a NaN"), std::string::npos);

  p = SmallProblem();
  p.u.resize(2);
  EXPECT_NE(ValidateQpProblem(p).find("u has size 2"), std::string::npos);
}

TEST(QpProblemTest, SparseIndefiniteLargeMatrixIsRejected) {
  const int n = 2500;
  SparseMatrixd P(n, n);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, i == n / 2 ? -1.0 : 1.0);
  P.setFromTriplets(t.begin(), t.end());
  QpProblem p;
  p.P = P;
  p.q = Eigen::VectorXd::Zero(n);
  p.A = SparseMatrixd(0, n);
  EXPECT_NE(ValidateQpProblem(p).find("not convex"), std::string::npos);
  t.back() = Eigen::Triplet<double>(n - 1, n - 1, 1.0);
  t[n / 2] = Eigen::Triplet<double>(n / 2, n / 2, 0.0);  // singular but PSD
  P.setFromTriplets(t.begin(), t.end());
  p.P = P;
  EXPECT_EQ(ValidateQpProblem(p), "");
}

// The seam's O(nnz) check leaves convexity to the backends; ValidateQpProblem (the
// full check, for diagnosis) still tests it.
TEST(QpProblemTest, DataCheckLeavesConvexityToTheBackends) {
  QpProblem p = SmallProblem();
  Eigen::MatrixXd indefinite(2, 2);
  indefinite << 1.0, 0.0, 0.0, -1.0;
  p.P = indefinite;
  EXPECT_EQ(ValidateQpData(p), "");
  EXPECT_NE(ValidateQpProblem(p).find("P is not positive semidefinite"),
            std::string::npos);
  EXPECT_NE(CheckPositiveSemidefinite(p.P).find("smallest eigenvalue -1"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(ConvexityShift(p.P), 1e-5);
  p.P = Eigen::MatrixXd(Eigen::Vector2d(3e5, 1.0).asDiagonal());
  EXPECT_DOUBLE_EQ(ConvexityShift(p.P), 3.0);
}

// Sparse symmetry, also for an entry whose mirror is not stored at all.
TEST(QpProblemTest, SparseSymmetryCheckFindsAnUnmirroredEntry) {
  QpProblem p = SmallProblem();
  Eigen::MatrixXd sym(2, 2);
  sym << 4.0, 1.0, 1.0, 2.0;
  p.P = SparseMatrixd(sym.sparseView());
  EXPECT_EQ(ValidateQpData(p), "");
  for (int upper : {0, 1}) {
    Eigen::MatrixXd one_sided = sym;
    (upper ? one_sided(0, 1) : one_sided(1, 0)) = 0.0;
    p.P = SparseMatrixd(one_sided.sparseView());
    EXPECT_NE(ValidateQpData(p).find("max |P - Pᵀ| = 1"), std::string::npos) << upper;
  }
}

TEST(QpProblemTest, ResidualsOfAKnownSolution) {
  // minimize ½xᵀPx + qᵀx s.t. x1 + x2 = 1, 0 ≤ x ≤ 0.7: solution x = (0.3, 0.7).
  const QpProblem p = SmallProblem();
  const Eigen::Vector2d x(0.3, 0.7);
  // Stationarity: Px + q + Aᵀy = 0 with y = (y_eq, 0, y_ub2).
  const Eigen::Vector2d grad = p.P.dense() * x + p.q;  // (2.9, 2.7)
  Eigen::Vector3d y(-grad(0), 0.0, grad(0) - grad(1));
  const QpResiduals r = ComputeQpResiduals(p, x, y);
  EXPECT_LT(r.primal, 1e-15);
  EXPECT_LT(r.dual, 1e-14);
  EXPECT_LT(r.duality_gap, 1e-13);
  const QpResiduals off = ComputeQpResiduals(p, Eigen::Vector2d(0.5, 0.9), y);
  EXPECT_NEAR(off.primal, 0.4, 1e-14);
}

TEST(QpProblemTest, QpMatrixProductsAgreeForBothStorages) {
  Eigen::MatrixXd d(2, 3);
  d << 1, 0, 2, 0, 3, 0;
  const QpMatrix dense(d);
  const QpMatrix sparse(SparseMatrixd(d.sparseView()));
  const Eigen::Vector3d x(1, 2, 3);
  Eigen::VectorXd y1 = Eigen::VectorXd::Zero(2), y2 = Eigen::VectorXd::Zero(2);
  dense.MultiplyAdd(x, 2.0, &y1);
  sparse.MultiplyAdd(x, 2.0, &y2);
  EXPECT_EQ(y1, y2);
  EXPECT_EQ(y1, Eigen::Vector2d(14, 12));
  EXPECT_EQ(sparse.ToDense(), d);
}

// Moves hand the sparse storage over (Eigen 3.4's SparseMatrix would be copied by a
// defaulted move): the same arrays, and the moved-from matrix is empty; copies stay deep.
TEST(QpProblemTest, QpMatrixMovesTheSparseStorageAndCopiesCopy) {
  Eigen::MatrixXd d(3, 2);
  d << 1, 0, 0, 2, 3, 0;
  QpMatrix a{SparseMatrixd(d.sparseView())};
  const double* values = a.sparse().valuePtr();
  const QpMatrix copy = a;
  EXPECT_NE(copy.sparse().valuePtr(), values);
  EXPECT_EQ(copy.ToDense(), d);

  QpMatrix b(std::move(a));
  EXPECT_FALSE(b.is_dense());
  EXPECT_EQ(b.sparse().valuePtr(), values);
  EXPECT_EQ(b.ToDense(), d);
  EXPECT_TRUE(a.is_dense());  // NOLINT(bugprone-use-after-move): the moved-from state.
  EXPECT_EQ(a.rows(), 0);
  EXPECT_EQ(a.cols(), 0);

  QpMatrix c = Eigen::MatrixXd::Identity(4, 4).eval();
  c = std::move(b);
  EXPECT_FALSE(c.is_dense());
  EXPECT_EQ(c.sparse().valuePtr(), values);
  EXPECT_EQ(c.ToDense(), d);
  EXPECT_EQ(b.rows(), 0);  // NOLINT(bugprone-use-after-move)
  EXPECT_EQ(b.sparse().nonZeros(), 0);

  c = copy;  // Copy assignment over a sparse matrix: deep, equal.
  EXPECT_NE(c.sparse().valuePtr(), copy.sparse().valuePtr());
  EXPECT_EQ(c.ToDense(), d);
}

TEST(QpSettingsTest, ValidateNamesTheField) {
  QpSettings s;
  s.admm.alpha = 2.5;
  try {
    s.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("alpha"), std::string::npos);
  }
  EXPECT_NO_THROW(QpSettings::ForMpc().Validate());
  EXPECT_NO_THROW(QpSettings::HighAccuracy().Validate());
}

// Each backend's settings validate themselves, from QpSettings::Validate, naming the
// field with its path; the presets keep their values.
TEST(QpSettingsTest, BackendSettingsNameTheirField) {
  const auto message = [](const QpSettings& s) -> std::string {
    try {
      s.Validate();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  QpSettings a;
  a.admm.rho = 0.0;
  EXPECT_EQ(message(a), "settings.admm.rho must be > 0");
  QpSettings i;
  i.ipm.delta_min = 1e-6;  // Above reg_min.
  EXPECT_EQ(message(i), "settings.ipm.delta_min must be in (0, reg_min]");
  i.ipm.delta_min = 1e-12;
  i.ipm.refinements = -1;
  EXPECT_EQ(message(i), "settings.ipm.refinements must be >= 0");
  QpSettings p;
  p.active_set.proximal = -1.0;
  EXPECT_EQ(message(p), "settings.active_set.proximal must be > 0");
  EXPECT_EQ(message(QpSettings{}), "");
  EXPECT_TRUE(QpSettings::ForMpc().admm.polish);
  EXPECT_EQ(QpSettings::ForMpc().max_iterations, 500);
  EXPECT_EQ(QpSettings::HighAccuracy().active_set.proximal, 1e-10);
  EXPECT_EQ(QpSettings::HighAccuracy().eps_abs, 1e-9);
}

TEST(QpRegistryTest, UnknownIdListsKnownBackends) {
  try {
    MakeQpSolver("nope");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("active_set"), std::string::npos);
  }
  EXPECT_EQ(ListQpSolvers().size(), 4u);
  EXPECT_EQ(to_string(QpStatus::kPrimalInfeasible), "primal_infeasible");
}

}  // namespace
}  // namespace ampc
