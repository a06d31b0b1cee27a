// The one parameterized suite every QP backend must pass, each with its own tolerance:
// manufactured random convex QPs (dense and sparse storage; equalities, bounds,
// duplicated and weakly active rows, inactive rows, singular P) judged by the KKT
// residuals and the known optimal value; infeasible and unbounded problems; and
// warm-started re-solves after a small change of q.
//
// Backends not yet merged into this branch answer "not available" from MakeQpSolver:
// their instances FAIL (they are not skipped) until the backend is merged.

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "ampc/solvers/qp/qp_solver.h"
#include "support/random_qp.h"

namespace ampc {
namespace {

struct BackendCase {
  std::string id;
  double eps;        // Requested tolerance (QpSettings::eps_abs).
  double kkt_limit;  // Accepted primal/dual residual.
};

std::ostream& operator<<(std::ostream& os, const BackendCase& c) { return os << c.id; }

class QpBackendSuite : public ::testing::TestWithParam<BackendCase> {
 protected:
  std::unique_ptr<QpSolver> Make() const {
    return MakeQpSolver(GetParam().id);  // Throws (and fails) when not available.
  }
  QpSettings Settings() const {
    QpSettings s;
    s.eps_abs = GetParam().eps;
    s.max_iterations = 100000;
    s.time_limit_s = 30.0;
    return s;
  }
  // The optimal value is met to the accuracy the residuals allow: |f − f*| is bounded
  // by the residuals times the sizes of y* and x* (a first-order argument), with margin.
  void ExpectOptimal(const testing::ManufacturedQp& mqp, const QpResult& r) const {
    const double tol = GetParam().kkt_limit;
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    ASSERT_EQ(r.x.size(), mqp.problem.n());
    ASSERT_EQ(r.y.size(), mqp.problem.m());
    const QpResiduals res = ComputeQpResiduals(mqp.problem, r.x, r.y);
    EXPECT_LE(res.primal, tol);
    EXPECT_LE(res.dual, tol);
    const double scale = 1.0 + mqp.y_star.lpNorm<1>() + mqp.x_star.lpNorm<1>();
    EXPECT_NEAR(r.objective, mqp.objective,
                10.0 * tol * scale * std::max(1.0, std::abs(mqp.objective)));
    EXPECT_NEAR(mqp.problem.Objective(r.x), r.objective,
                1e-12 * (1.0 + std::abs(r.objective)));
  }
};

TEST_P(QpBackendSuite, RandomDenseProblemsReachTheManufacturedOptimum) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    testing::RandomQpOptions o;
    o.seed = seed;
    o.dense = true;
    const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
    ExpectOptimal(mqp, Make()->Solve(mqp.problem, Settings()));
  }
}

TEST_P(QpBackendSuite, RandomSparseProblemsReachTheManufacturedOptimum) {
  for (unsigned seed = 11; seed <= 16; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    testing::RandomQpOptions o;
    o.seed = seed;
    o.dense = false;
    o.n = 20;
    o.density = 0.25;
    o.inactive = 8;
    o.bounds = 10;
    const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
    ExpectOptimal(mqp, Make()->Solve(mqp.problem, Settings()));
  }
}

TEST_P(QpBackendSuite, StrictlyConvexProblemWithoutDegeneracy) {
  testing::RandomQpOptions o;
  o.seed = 21;
  o.rank_deficit = 0;
  o.duplicated = 0;
  o.weakly_active = 0;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  const QpResult r = Make()->Solve(mqp.problem, Settings());
  ExpectOptimal(mqp, r);
  // P ≻ 0: the minimiser is unique.
  EXPECT_LE((r.x - mqp.x_star).lpNorm<Eigen::Infinity>(), 1e-4);
}

TEST_P(QpBackendSuite, HeavilySingularHessianAndManyEqualities) {
  testing::RandomQpOptions o;
  o.seed = 31;
  o.n = 15;
  o.rank_deficit = 10;  // rank(P) = 5.
  o.equalities = 5;
  o.bounds = 15;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  ExpectOptimal(mqp, Make()->Solve(mqp.problem, Settings()));
}

TEST_P(QpBackendSuite, UnconstrainedProblem) {
  // m = 0: the minimiser of ½xᵀPx + qᵀx solves P x = −q.
  Eigen::MatrixXd P(3, 3);
  P << 4, 1, 0, 1, 3, 1, 0, 1, 2;
  QpProblem p;
  p.P = P;
  p.q = Eigen::Vector3d(1, -2, 3);
  p.A = Eigen::MatrixXd(0, 3);
  p.l.resize(0);
  p.u.resize(0);
  const QpResult r = Make()->Solve(p, Settings());
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const Eigen::VectorXd x = P.ldlt().solve(-p.q);
  EXPECT_LE((r.x - x).lpNorm<Eigen::Infinity>(), 100 * GetParam().kkt_limit);
}

// A P that is not positive semidefinite is refused by the backend's own factorization
// (the seam tests only sizes, finiteness, bounds and symmetry), at Setup and through
// UpdateMatrices; bounds on every variable (rows of A) do not hide it. A singular P
// and one whose smallest eigenvalue is rounding (−1e-9) are accepted.
TEST_P(QpBackendSuite, NonConvexHessianIsRefused) {
  Eigen::MatrixXd indefinite(3, 3);
  indefinite << 2, 0, 1, 0, 1, 0, 1, 0, -1;  // Eigenvalues ≈ 2.30, 1, −1.30.
  Eigen::MatrixXd convex(3, 3);
  convex << 2, 0, 1, 0, 1, 0, 1, 0, 1;
  QpProblem p;
  p.q = Eigen::Vector3d(1, -1, 0.5);
  p.A = Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3));
  p.l = Eigen::Vector3d::Constant(-1.0);
  p.u = Eigen::Vector3d::Constant(1.0);
  for (bool dense : {true, false}) {
    SCOPED_TRACE(dense ? "dense" : "sparse");
    p.P = dense ? QpMatrix(indefinite) : QpMatrix(SparseMatrixd(indefinite.sparseView()));
    std::unique_ptr<QpSolver> solver = Make();
    EXPECT_EQ(solver->Setup(p, Settings()), QpStatus::kInvalidInput);
    EXPECT_NE(solver->result().message.find("P is not positive semidefinite"),
              std::string::npos)
        << solver->result().message;
    EXPECT_EQ(solver->Solve().status, QpStatus::kInvalidInput);
    // A convex P makes it usable; an indefinite one again refuses it.
    solver->UpdateMatrices(
        dense ? QpMatrix(convex) : QpMatrix(SparseMatrixd(convex.sparseView())),
        QpMatrix());
    EXPECT_EQ(solver->Solve().status, QpStatus::kSolved) << solver->result().message;
    solver->UpdateMatrices(p.P, QpMatrix());
    EXPECT_EQ(solver->Solve().status, QpStatus::kInvalidInput);
    EXPECT_NE(solver->result().message.find("not convex"), std::string::npos);
  }
  // Within the tolerance of ConvexityShift: accepted and solved.
  Eigen::MatrixXd nearly = convex;
  nearly(1, 1) = -1e-9;
  p.P = nearly;
  EXPECT_EQ(Make()->Solve(p, Settings()).status, QpStatus::kSolved);
}

// The seam's opt-in check refuses before the backend is set up.
TEST_P(QpBackendSuite, OptInSeamConvexityCheck) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::Vector2d(1.0, -1.0).asDiagonal());
  p.q = Eigen::Vector2d(1, 1);
  p.A = Eigen::MatrixXd(0, 2);
  QpSettings s = Settings();
  s.check_convexity = true;
  std::unique_ptr<QpSolver> solver = Make();
  EXPECT_EQ(solver->Setup(p, s), QpStatus::kInvalidInput);
  EXPECT_NE(solver->result().message.find("smallest eigenvalue -1"), std::string::npos)
      << solver->result().message;
}

TEST_P(QpBackendSuite, InfeasibleProblemsAreReported) {
  for (bool dense : {true, false}) {
    SCOPED_TRACE(dense ? "dense" : "sparse");
    const QpProblem p = testing::MakeInfeasibleQp(41, dense);
    EXPECT_EQ(Make()->Solve(p, Settings()).status, QpStatus::kPrimalInfeasible);
  }
}

TEST_P(QpBackendSuite, UnboundedProblemsAreReported) {
  for (bool dense : {true, false}) {
    SCOPED_TRACE(dense ? "dense" : "sparse");
    const QpProblem p = testing::MakeUnboundedQp(51, dense);
    EXPECT_EQ(Make()->Solve(p, Settings()).status, QpStatus::kDualInfeasible);
  }
}

TEST_P(QpBackendSuite, WarmStartedResolveTakesFewerIterations) {
  testing::RandomQpOptions o;
  o.seed = 61;
  o.weakly_active = 0;
  o.duplicated = 0;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  QpSettings s = Settings();
  s.warm_start = true;
  std::unique_ptr<QpSolver> warm = Make();
  ASSERT_EQ(warm->Setup(mqp.problem, s), QpStatus::kNotSolved);
  ASSERT_EQ(warm->Solve().status, QpStatus::kSolved);

  // A small change of q keeps the active set: the previous solution is a good start.
  QpProblem changed = mqp.problem;
  Eigen::VectorXd dq(changed.n());
  for (int i = 0; i < changed.n(); ++i) dq(i) = 1e-3 * std::sin(1.0 + i);
  changed.q += dq;
  warm->UpdateVectors(changed.q, Eigen::VectorXd(), Eigen::VectorXd());
  const QpResult w = warm->Solve();

  QpSettings cold_settings = s;
  cold_settings.warm_start = false;
  const QpResult c = Make()->Solve(changed, cold_settings);
  ASSERT_EQ(w.status, QpStatus::kSolved) << w.message;
  ASSERT_EQ(c.status, QpStatus::kSolved) << c.message;
  EXPECT_LE(w.primal_residual, GetParam().kkt_limit);
  EXPECT_LE(w.dual_residual, GetParam().kkt_limit);
  EXPECT_NEAR(w.objective, c.objective, 1e-6 * (1.0 + std::abs(c.objective)));
  EXPECT_LT(w.iterations, c.iterations);
}

TEST_P(QpBackendSuite, ExplicitWarmStartFromTheOptimum) {
  testing::RandomQpOptions o;
  o.seed = 71;
  o.weakly_active = 0;
  o.duplicated = 0;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  QpSettings s = Settings();
  s.warm_start = true;
  std::unique_ptr<QpSolver> solver = Make();
  ASSERT_EQ(solver->Setup(mqp.problem, s), QpStatus::kNotSolved);
  solver->WarmStart(mqp.x_star, mqp.y_star);
  const QpResult w = solver->Solve();
  s.warm_start = false;
  const QpResult c = Make()->Solve(mqp.problem, s);
  ExpectOptimal(mqp, w);
  ExpectOptimal(mqp, c);
  EXPECT_LT(w.iterations, c.iterations);
}

// Invalid vectors (l > u) are refused at the next Solve; valid ones make the solver
// usable again, also when new matrices follow them.
TEST_P(QpBackendSuite, ValidUpdateAfterAnInvalidOneSolvesAgain) {
  testing::RandomQpOptions o;
  o.seed = 81;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  ASSERT_GT(mqp.problem.m(), 0);
  for (bool through_matrices : {false, true}) {
    SCOPED_TRACE(through_matrices ? "then UpdateMatrices" : "UpdateVectors only");
    std::unique_ptr<QpSolver> solver = Make();
    ASSERT_EQ(solver->Setup(mqp.problem, Settings()), QpStatus::kNotSolved);
    ASSERT_EQ(solver->Solve().status, QpStatus::kSolved);
    Eigen::VectorXd bad_l = mqp.problem.l;
    bad_l(0) = mqp.problem.u(0) + 1.0;
    solver->UpdateVectors(Eigen::VectorXd(), bad_l, Eigen::VectorXd());
    EXPECT_EQ(solver->Solve().status, QpStatus::kInvalidInput);
    solver->UpdateVectors(Eigen::VectorXd(), mqp.problem.l, Eigen::VectorXd());
    if (through_matrices) solver->UpdateMatrices(mqp.problem.P, mqp.problem.A);
    ExpectOptimal(mqp, solver->Solve());
  }
}

INSTANTIATE_TEST_SUITE_P(AllBackends, QpBackendSuite,
                         ::testing::Values(BackendCase{"active_set", 1e-9, 1e-8},
                                           BackendCase{"admm", 1e-6, 1e-6},
                                           BackendCase{"ipm", 1e-9, 1e-8},
                                           BackendCase{"ipopt", 1e-9, 1e-8}),
                         [](const ::testing::TestParamInfo<BackendCase>& info) {
                           return info.param.id;
                         });

}  // namespace
}  // namespace ampc
