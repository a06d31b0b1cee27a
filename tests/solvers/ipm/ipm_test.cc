// The "ipm" backend on the cases a proximal interior-point method exists for: singular
// P, free variables, equality-only problems, redundant and degenerate constraints, the
// two KKT engines (sparse LDLᵀ, dense Cholesky) agreeing, infeasibility and
// unboundedness certificates, warm starts. Judged by KKT residuals and objectives with
// references computed here (closed forms) or by another backend.

#include "ampc/solvers/ipm/ipm_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/solvers/qp/qp_solver.h"
#include "support/random_qp.h"

namespace ampc {
namespace {

QpSettings IpmTight(IpmMode mode = IpmMode::kRobust) {
  QpSettings s;
  s.eps_abs = 1e-9;
  s.max_iterations = 200;
  s.ipm.mode = mode;
  return s;
}

// The tests of the method run in both modes (settings().ipm.mode).
class IpmModes : public ::testing::TestWithParam<IpmMode> {};

void ExpectIpmKkt(const QpProblem& p, const QpResult& r, double tol) {
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const QpResiduals res = ComputeQpResiduals(p, r.x, r.y);
  EXPECT_LE(res.primal, tol);
  EXPECT_LE(res.dual, tol);
}

TEST(Ipm, RegisteredAndAvailable) {
  bool found = false;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.id == "ipm") found = info.available;
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(MakeQpSolver("ipm")->id(), "ipm");
}

// min ½(x₀ + x₁)² − x₀ s.t. 0 ≤ x ≤ 1: P = [1 1; 1 1] is singular; the optimal set is
// f = ½t² − x₀ with t = x₀ + x₁, minimised at x₀ = 1, x₁ = 0: f* = −½.
TEST_P(IpmModes, SingularHessian) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Ones(2, 2));
  p.q = Eigen::Vector2d(-1.0, 0.0);
  p.A = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.l = Eigen::Vector2d::Zero();
  p.u = Eigen::Vector2d::Ones();
  const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
  ExpectIpmKkt(p, r, 1e-8);
  EXPECT_NEAR(r.objective, -0.5, 1e-8);
  // x₀ is weakly determined (f(1 − ε, 0) = f* + ε²/2): 1e-4 where f is met to 1e-8.
  EXPECT_NEAR(r.x[0], 1.0, 1e-4);
  EXPECT_NEAR(r.x[1], 0.0, 1e-4);
}

// A variable that appears in neither P nor A nor q (free, with zero column) and one
// that appears only in an equality: the proximal term makes K nonsingular.
TEST_P(IpmModes, FreeVariablesAndZeroColumns) {
  QpProblem p;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
  P(0, 0) = 2.0;
  p.P = SparseMatrixd(P.sparseView());
  p.q = Eigen::Vector3d(-2.0, 1.0, 0.0);
  Eigen::MatrixXd A(1, 3);
  A << 1.0, 1.0, 0.0;  // x₀ + x₁ = 3, x₁ free otherwise: f = x₀² − 2x₀ + (3 − x₀).
  p.A = SparseMatrixd(A.sparseView());
  p.l = Eigen::VectorXd::Constant(1, 3.0);
  p.u = Eigen::VectorXd::Constant(1, 3.0);
  const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
  ExpectIpmKkt(p, r, 1e-8);
  // f(x₀) = x₀² − 3x₀ + 3, minimum at x₀ = 1.5: f* = 0.75.
  EXPECT_NEAR(r.objective, 0.75, 1e-8);
  EXPECT_NEAR(r.x[0], 1.5, 1e-7);
  EXPECT_NEAR(r.x[1], 1.5, 1e-7);
}

// Equality-only: the KKT system [P Aᵀ; A 0] gives the answer in closed form.
TEST_P(IpmModes, EqualityOnlyMatchesTheKktSolution) {
  Eigen::MatrixXd P(3, 3);
  P << 4, 1, 0, 1, 3, 1, 0, 1, 2;
  Eigen::MatrixXd A(2, 3);
  A << 1, 1, 1, 1, -1, 0;
  const Eigen::Vector3d q(1, -2, 3);
  const Eigen::Vector2d b(1.0, 0.5);
  for (bool dense : {true, false}) {
    SCOPED_TRACE(dense ? "dense" : "sparse");
    QpProblem p;
    p.P = testing::internal_random_qp::Store(P, dense);
    p.A = testing::internal_random_qp::Store(A, dense);
    p.q = q;
    p.l = b;
    p.u = b;
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(5, 5);
    K.topLeftCorner(3, 3) = P;
    K.topRightCorner(3, 2) = A.transpose();
    K.bottomLeftCorner(2, 3) = A;
    Eigen::VectorXd rhs(5);
    rhs << -q, b;
    const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
    const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
    ExpectIpmKkt(p, r, 1e-8);
    EXPECT_LE((r.x - sol.head(3)).lpNorm<Eigen::Infinity>(), 1e-7);
    EXPECT_LE((r.y - sol.tail(2)).lpNorm<Eigen::Infinity>(), 1e-6);
  }
}

// Redundant equalities (one row repeated, one a combination of two others) and a
// degenerate vertex (three constraints active in R²): no special handling needed.
TEST_P(IpmModes, RedundantAndDegenerateConstraints) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::Vector2d(-2.0, -2.0);
  Eigen::MatrixXd A(6, 2);
  A << 1, 0,  // x₀ ≤ 0.5
      0, 1,   // x₁ ≤ 0.5
      1, 1,   // x₀ + x₁ ≤ 1 (active too: degenerate)
      1, -1,  // x₀ − x₁ = 0
      2, -2,  // the same, scaled (redundant)
      1, -1;  // and again.
  p.A = SparseMatrixd(A.sparseView());
  p.l = (Eigen::VectorXd(6) << -kQpInfinity, -kQpInfinity, -kQpInfinity, 0, 0, 0)
            .finished();
  p.u = (Eigen::VectorXd(6) << 0.5, 0.5, 1.0, 0, 0, 0).finished();
  const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
  ExpectIpmKkt(p, r, 1e-8);
  EXPECT_NEAR(r.x[0], 0.5, 1e-7);
  EXPECT_NEAR(r.x[1], 0.5, 1e-7);
  EXPECT_NEAR(r.objective, 0.25 - 2.0, 1e-8);
}

// The dense path (dense storage, small n) and the sparse LDLᵀ path reach the same
// optimum on the same manufactured problem.
TEST_P(IpmModes, DenseAndSparseEnginesAgree) {
  testing::RandomQpOptions o;
  o.seed = 5;
  o.dense = true;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  QpProblem sparse = mqp.problem;
  sparse.P = mqp.problem.P.ToSparse();
  sparse.A = mqp.problem.A.ToSparse();
  IpmSolver dense_solver, sparse_solver;
  ASSERT_EQ(dense_solver.Setup(mqp.problem, IpmTight(GetParam())), QpStatus::kNotSolved);
  ASSERT_EQ(sparse_solver.Setup(sparse, IpmTight(GetParam())), QpStatus::kNotSolved);
  EXPECT_TRUE(dense_solver.uses_dense_path());
  EXPECT_FALSE(sparse_solver.uses_dense_path());
  const QpResult a = dense_solver.Solve();
  const QpResult b = sparse_solver.Solve();
  ExpectIpmKkt(mqp.problem, a, 1e-8);
  ExpectIpmKkt(sparse, b, 1e-8);
  EXPECT_NEAR(a.objective, mqp.objective, 1e-7 * (1.0 + std::abs(mqp.objective)));
  EXPECT_NEAR(a.objective, b.objective, 1e-8 * (1.0 + std::abs(b.objective)));
  EXPECT_GT(sparse_solver.factorizations(), 0);
}

// x ≥ 1 and x ≤ 0 on the same variable (two bound rows): primal infeasible.
TEST_P(IpmModes, ContradictoryBoundsAreInfeasible) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::Vector2d(0.0, 0.0);
  Eigen::MatrixXd A(3, 2);
  A << 1, 0, 1, 0, 0, 1;
  p.A = SparseMatrixd(A.sparseView());
  p.l = Eigen::Vector3d(1.0, -kQpInfinity, -1.0);
  p.u = Eigen::Vector3d(kQpInfinity, 0.0, 1.0);
  const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
  EXPECT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
}

// min −x₀ + x₁² with x₀ ≥ 0 only: the objective decreases without bound along x₀.
TEST_P(IpmModes, UnboundedLinearDirectionIsDualInfeasible) {
  QpProblem p;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 2);
  P(1, 1) = 2.0;
  p.P = SparseMatrixd(P.sparseView());
  p.q = Eigen::Vector2d(-1.0, 0.0);
  Eigen::MatrixXd A(1, 2);
  A << 1, 0;
  p.A = SparseMatrixd(A.sparseView());
  p.l = Eigen::VectorXd::Constant(1, 0.0);
  p.u = Eigen::VectorXd::Constant(1, kQpInfinity);
  const QpResult r = MakeQpSolver("ipm")->Solve(p, IpmTight(GetParam()));
  EXPECT_EQ(r.status, QpStatus::kDualInfeasible) << r.message;
}

// A warm start from the previous solution after a small change of q takes fewer
// iterations than a cold start and reaches the same objective.
TEST_P(IpmModes, WarmStartAfterSmallChange) {
  testing::RandomQpOptions o;
  o.seed = 9;
  o.dense = false;
  o.weakly_active = 0;
  o.duplicated = 0;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  QpSettings s = IpmTight(GetParam());
  s.eps_abs = 1e-7;
  IpmSolver warm;
  ASSERT_EQ(warm.Setup(mqp.problem, s), QpStatus::kNotSolved);
  ASSERT_EQ(warm.Solve().status, QpStatus::kSolved);
  Eigen::VectorXd q = mqp.problem.q;
  for (int i = 0; i < q.size(); ++i) q[i] += 1e-4 * std::cos(0.3 * i);
  warm.UpdateVectors(q, Eigen::VectorXd(), Eigen::VectorXd());
  const QpResult w = warm.Solve();
  QpProblem changed = mqp.problem;
  changed.q = q;
  s.warm_start = false;
  const QpResult c = MakeQpSolver("ipm")->Solve(changed, s);
  ExpectIpmKkt(changed, w, 1e-6);
  ExpectIpmKkt(changed, c, 1e-6);
  EXPECT_NEAR(w.objective, c.objective, 1e-6 * (1.0 + std::abs(c.objective)));
  EXPECT_LT(w.iterations, c.iterations);
}

// Too few iterations: an honest iteration-limit status, never "solved".
TEST_P(IpmModes, IterationLimitIsReported) {
  testing::RandomQpOptions o;
  o.seed = 3;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  QpSettings s = IpmTight(GetParam());
  s.max_iterations = 2;
  const QpResult r = MakeQpSolver("ipm")->Solve(mqp.problem, s);
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.iterations, 2);
}

// Solves the Maros–Meszaros problem `name` within `max_iterations` in `mode` and checks
// the runner's criterion: residuals ≤ 1e-6 and |f − f*| ≤ 1e-6·|f*|, f* the suite's
// published optimum.
void ExpectMarosMeszarosSolved(const std::string& name, double f_star, int max_iterations,
                               IpmMode mode) {
  const QpProblem p = ReadQpMatFile(std::filesystem::path(AMPC_DATA_DIR) /
                                    "maros_meszaros" / (name + ".mat"));
  QpSettings s;
  s.eps_abs = 1e-6;
  s.max_iterations = max_iterations;
  s.ipm.mode = mode;
  const QpResult r = MakeQpSolver("ipm")->Solve(p, s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const QpResiduals res = ComputeQpResiduals(p, r.x, r.y);
  EXPECT_LE(res.primal, 1e-6);
  EXPECT_LE(res.dual, 1e-6);
  EXPECT_NEAR(r.objective, f_star, 1e-6 * std::abs(f_star));
}

// LISWET11 (Maros–Meszaros: a least-squares fit under 10000 second-difference
// constraints, n = 10002): once δ is at its floor the primal residual stalls near its
// tolerance and the method of multipliers creeps (996 iterations before δ went lower on
// a stalled primal residual, 128 after). f* is the suite's published optimum.
TEST_P(IpmModes, StalledPrimalResidualLowersTheDualRegularization) {
  ExpectMarosMeszarosSolved("LISWET11", 49.523957, 400, GetParam());
}

// QSIERRA and QBEACONF (Maros–Meszaros; cost scalings c = 2e-5 and 9e-3): feasible
// within about 25 iterations, then the dual residual stalls while linear variables
// move by the proximal step −r_d/ρ (QSIERRA: the iteration limit at 10 s, 4305–8840
// iterations; QBEACONF 731 iterations). After dual_stall_iterations without halving it
// the Newton matrix takes the unscaled cost's regularization (cρ, δ/c): about 50
// iterations each. f* are the suite's published optima.
TEST_P(IpmModes, StalledDualResidualRebalancesTheRegularization) {
  for (const auto& [name, f_star] :
       {std::pair{"QSIERRA", 23750458.0}, std::pair{"QBEACONF", 164712.06}}) {
    SCOPED_TRACE(name);
    ExpectMarosMeszarosSolved(name, f_star, 150, GetParam());
  }
  QpSettings bad;
  bad.ipm.dual_stall_iterations = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

// The phase profile: off, no time is charged; on, the phases are timed and add up to
// about the set-up and solve times; the counts are kept either way.
TEST_P(IpmModes, ProfileTimesThePhasesWhenAsked) {
  testing::RandomQpOptions o;
  o.seed = 4;
  o.dense = false;
  const testing::ManufacturedQp mqp = testing::MakeRandomQp(o);
  for (bool timed : {false, true}) {
    SCOPED_TRACE(timed ? "timed" : "not timed");
    QpSettings s = IpmTight(GetParam());
    IpmSolver solver;
    solver.set_profiling(timed);
    const QpResult r = solver.Solve(mqp.problem, s);
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    const IpmProfile& prof = solver.profile();
    double total = 0.0;
    for (double t : prof.seconds) total += t;
    EXPECT_EQ(prof.factorizations, solver.factorizations());
    EXPECT_GE(prof.solves, 2 * r.iterations);  // Predictor and corrector.
    if (!timed) {
      EXPECT_EQ(total, 0.0);
      continue;
    }
    EXPECT_GT(prof.seconds[IpmProfile::kFactorization], 0.0);
    EXPECT_GT(prof.seconds[IpmProfile::kScaling], 0.0);
    EXPECT_GT(prof.seconds[IpmProfile::kResiduals], 0.0);
    EXPECT_LE(total, r.setup_time_s + r.solve_time_s + 1e-3);
    EXPECT_GE(total, 0.2 * (r.setup_time_s + r.solve_time_s));
  }
}

INSTANTIATE_TEST_SUITE_P(BothModes, IpmModes,
                         ::testing::Values(IpmMode::kRobust, IpmMode::kSpeed),
                         [](const ::testing::TestParamInfo<IpmMode>& info) {
                           return std::string(to_string(info.param));
                         });

// auto takes the dense engine in both modes for a small sparse-stored QP with a full P
// and no equality rows, and both reach the same optimum; with an equality row both keep
// the sparse engine.
TEST(Ipm, AutoTakesTheDenseEngineForAFullHessianWithoutEqualities) {
  const int n = 12;
  Eigen::MatrixXd M(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) M(i, j) = std::cos(1.0 + 0.7 * i + 1.3 * j);
  }
  const Eigen::MatrixXd P = M.transpose() * M + Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd A(n + 2, n);
  A.topRows(n).setIdentity();
  A.row(n).setOnes();
  for (int j = 0; j < n; ++j) A(n + 1, j) = j % 2 == 0 ? 1.0 : -1.0;
  QpProblem p;
  p.P = SparseMatrixd(P.sparseView());
  p.A = SparseMatrixd(A.sparseView());
  p.q = Eigen::VectorXd::LinSpaced(n, -3.0, 2.0);
  p.l = Eigen::VectorXd::Constant(n + 2, -0.5);
  p.u = Eigen::VectorXd::Constant(n + 2, 0.4);
  for (bool with_equality : {false, true}) {
    SCOPED_TRACE(with_equality ? "with an equality row" : "inequalities only");
    if (with_equality) p.l[n + 1] = p.u[n + 1] = 0.1;
    IpmSolver robust, speed;
    const QpResult a = robust.Solve(p, IpmTight(IpmMode::kRobust));
    const QpResult b = speed.Solve(p, IpmTight(IpmMode::kSpeed));
    ExpectIpmKkt(p, a, 1e-8);
    ExpectIpmKkt(p, b, 1e-8);
    EXPECT_EQ(robust.uses_dense_path(), !with_equality);
    EXPECT_EQ(speed.uses_dense_path(), !with_equality);
    EXPECT_NEAR(a.objective, b.objective, 1e-8 * (1.0 + std::abs(a.objective)));
  }
}

}  // namespace
}  // namespace ampc
