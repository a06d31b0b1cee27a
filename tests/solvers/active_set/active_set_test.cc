#include "ampc/solvers/active_set/active_set_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

QpSettings Tight() {
  QpSettings s;
  s.eps_abs = 1e-9;
  return s;
}

// Residuals recomputed here (not taken from the result) and checked against `tol`.
void ExpectKkt(const QpProblem& p, const QpResult& r, double tol) {
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const QpResiduals res = ComputeQpResiduals(p, r.x, r.y);
  EXPECT_LE(res.primal, tol);
  EXPECT_LE(res.dual, tol);
  // Complementarity and multiplier signs: y > 0 only where the upper bound is active,
  // y < 0 only where the lower bound is active.
  Eigen::VectorXd ax = Eigen::VectorXd::Zero(p.m());
  p.A.MultiplyAdd(r.x, 1.0, &ax);
  for (int i = 0; i < p.m(); ++i) {
    if (r.y(i) > 1e-9) {
      EXPECT_NEAR(ax(i), p.u(i), 1e-7) << "row " << i;
    }
    if (r.y(i) < -1e-9) {
      EXPECT_NEAR(ax(i), p.l(i), 1e-7) << "row " << i;
    }
  }
}

QpProblem Make(const Eigen::MatrixXd& P, const Eigen::VectorXd& q,
               const Eigen::MatrixXd& A, const Eigen::VectorXd& l,
               const Eigen::VectorXd& u, double r = 0.0) {
  QpProblem p;
  p.P = P;
  p.q = q;
  p.A = A;
  p.l = l;
  p.u = u;
  p.r = r;
  return p;
}

TEST(ActiveSetTest, RegistryCreatesTheBackend) {
  auto solver = MakeQpSolver("active_set");
  ASSERT_NE(solver, nullptr);
  EXPECT_EQ(solver->id(), "active_set");
  bool listed = false;
  for (const QpSolverInfo& info : ListQpSolvers())
    if (info.id == "active_set") listed = info.available;
  EXPECT_TRUE(listed);
}

TEST(ActiveSetTest, UnconstrainedMatchesLinearSolve) {
  Eigen::MatrixXd P(3, 3);
  P << 4, 1, 0, 1, 3, 1, 0, 1, 2;
  const Eigen::Vector3d q(1, -2, 3);
  const QpProblem p =
      Make(P, q, Eigen::MatrixXd(0, 3), Eigen::VectorXd(0), Eigen::VectorXd(0));
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  const Eigen::Vector3d expected = -P.ldlt().solve(q);
  EXPECT_LE((r.x - expected).lpNorm<Eigen::Infinity>(), 1e-8);
}

// min ½‖x‖² s.t. Σx = 1: x = 1/n, y = −1/n (analytic).
TEST(ActiveSetTest, EqualityConstrainedAnalytic) {
  const int n = 5;
  const QpProblem p = Make(Eigen::MatrixXd::Identity(n, n), Eigen::VectorXd::Zero(n),
                           Eigen::MatrixXd::Ones(1, n), Eigen::VectorXd::Ones(1),
                           Eigen::VectorXd::Ones(1));
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(r.x(i), 1.0 / n, 1e-9);
  EXPECT_NEAR(r.y(0), -1.0 / n, 1e-9);
  EXPECT_NEAR(r.objective, 0.5 / n, 1e-9);
}

// min ½‖x − c‖² s.t. 0 ≤ x ≤ 1: x = clamp(c), y = c − x (analytic), signs checked.
TEST(ActiveSetTest, BoxProjectionAnalyticWithSignedMultipliers) {
  const Eigen::Vector4d c(-0.5, 0.3, 1.7, 1.0);
  const QpProblem p =
      Make(Eigen::MatrixXd::Identity(4, 4), -c, Eigen::MatrixXd::Identity(4, 4),
           Eigen::VectorXd::Zero(4), Eigen::VectorXd::Ones(4));
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  const Eigen::Vector4d x = c.cwiseMax(0.0).cwiseMin(1.0);
  EXPECT_LE((r.x - x).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LE((r.y - (c - x)).lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT(r.y(0), 0.0);  // Lower bound active.
  EXPECT_GT(r.y(2), 0.0);  // Upper bound active.
}

// Hock–Schittkowski problem 21 (Hock & Schittkowski 1981): f* = −99.96 at (2, 0).
TEST(ActiveSetTest, HockSchittkowski21) {
  Eigen::MatrixXd A(3, 2);
  A << 10, -1, 1, 0, 0, 1;
  const QpProblem p = Make(Eigen::Vector2d(0.02, 2.0).asDiagonal().toDenseMatrix(),
                           Eigen::Vector2d::Zero(), A, Eigen::Vector3d(10, 2, -50),
                           Eigen::Vector3d(kInf, 50, 50), -100.0);
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_NEAR(r.objective, -99.96, 1e-9);
  EXPECT_NEAR(r.x(0), 2.0, 1e-9);
  EXPECT_NEAR(r.x(1), 0.0, 1e-9);
}

// HS35: f* = 1/9 at (4/3, 7/9, 4/9).
TEST(ActiveSetTest, HockSchittkowski35) {
  Eigen::MatrixXd P(3, 3);
  P << 4, 2, 2, 2, 4, 0, 2, 0, 2;
  Eigen::MatrixXd A(4, 3);
  A << 1, 1, 2, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const QpProblem p =
      Make(P, Eigen::Vector3d(-8, -6, -4), A, Eigen::Vector4d(-kInf, 0, 0, 0),
           Eigen::Vector4d(3, kInf, kInf, kInf), 9.0);
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_NEAR(r.objective, 1.0 / 9.0, 1e-9);
  EXPECT_LE((r.x - Eigen::Vector3d(4.0 / 3, 7.0 / 9, 4.0 / 9)).norm(), 1e-8);
}

// HS51: singular P (the leading 3 × 3 block has determinant 0), three equalities;
// f* = 0 at x = (1, 1, 1, 1, 1).
TEST(ActiveSetTest, HockSchittkowski51SingularHessian) {
  Eigen::MatrixXd P(5, 5);
  P << 2, -2, 0, 0, 0, -2, 4, 2, 0, 0, 0, 2, 2, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 2;
  ASSERT_NEAR(P.topLeftCorner(3, 3).determinant(), 0.0, 1e-12);
  Eigen::MatrixXd A(3, 5);
  A << 1, 3, 0, 0, 0, 0, 0, 1, 1, -2, 0, 1, 0, 0, -1;
  Eigen::VectorXd q(5);
  q << 0, -4, -4, -2, -2;
  const QpProblem p =
      Make(P, q, A, Eigen::Vector3d(4, 0, 0), Eigen::Vector3d(4, 0, 0), 6.0);
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_NEAR(r.objective, 0.0, 1e-9);
  EXPECT_LE((r.x - Eigen::VectorXd::Ones(5)).lpNorm<Eigen::Infinity>(), 1e-6);
}

// An LP (P = 0): min x1 + x2 s.t. x1 + 2 x2 ≥ 2, x ≥ 0; solution (0, 1), f = 1.
TEST(ActiveSetTest, LinearProgramWithZeroHessian) {
  Eigen::MatrixXd A(3, 2);
  A << 1, 2, 1, 0, 0, 1;
  const QpProblem p = Make(Eigen::MatrixXd::Zero(2, 2), Eigen::Vector2d(1, 1), A,
                           Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(kInf, kInf, kInf));
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_NEAR(r.objective, 1.0, 1e-9);
  EXPECT_NEAR(r.x(0), 0.0, 1e-8);
  EXPECT_NEAR(r.x(1), 1.0, 1e-8);
}

// Degenerate: at the solution (0.5, 0.5) of min ½‖x‖² four constraints are active in 2-D
// (x1 + x2 ≥ 1 twice, x1 ≥ 0.5, x2 ≥ 0.5), and a redundant equality pair is consistent.
TEST(ActiveSetTest, DegenerateAndRedundantConstraints) {
  Eigen::MatrixXd A(6, 3);
  A << 1, 1, 0, 1, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 2;
  Eigen::VectorXd l(6), u(6);
  l << 1, 1, 0.5, 0.5, 2, 4;
  u << kInf, kInf, kInf, kInf, 2, 4;
  const QpProblem p =
      Make(Eigen::MatrixXd::Identity(3, 3), Eigen::VectorXd::Zero(3), A, l, u);
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_LE((r.x - Eigen::Vector3d(0.5, 0.5, 2.0)).lpNorm<Eigen::Infinity>(), 1e-9);
}

TEST(ActiveSetTest, InfeasibleBoundsArePrimalInfeasible) {
  Eigen::MatrixXd A(2, 2);
  A << 1, 0, 1, 1;
  const QpProblem p = Make(Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(1, 1), A,
                           Eigen::Vector2d(1, -kInf), Eigen::Vector2d(kInf, 0));
  // x1 ≥ 1 and x1 + x2 ≤ 0 are compatible; add x2 ≥ 0 to make them contradictory.
  QpProblem q = p;
  Eigen::MatrixXd A3(3, 2);
  A3 << 1, 0, 1, 1, 0, 1;
  q.A = A3;
  q.l = Eigen::Vector3d(1, -kInf, 0);
  q.u = Eigen::Vector3d(kInf, 0, kInf);
  EXPECT_EQ(MakeActiveSetSolver()->Solve(p, Tight()).status, QpStatus::kSolved);
  EXPECT_EQ(MakeActiveSetSolver()->Solve(q, Tight()).status, QpStatus::kPrimalInfeasible);
}

TEST(ActiveSetTest, InconsistentEqualitiesArePrimalInfeasible) {
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 2, 2;
  const QpProblem p = Make(Eigen::MatrixXd::Zero(2, 2), Eigen::Vector2d(0, 1), A,
                           Eigen::Vector2d(1, 3), Eigen::Vector2d(1, 3));
  EXPECT_EQ(MakeActiveSetSolver()->Solve(p, QpSettings{}).status,
            QpStatus::kPrimalInfeasible);
}

TEST(ActiveSetTest, UnboundedLinearProgramIsDualInfeasible) {
  // min −x1 − x2 s.t. x ≥ 0, x1 − x2 ≤ 1: the ray (1, 1) is unbounded.
  Eigen::MatrixXd A(3, 2);
  A << 1, 0, 0, 1, 1, -1;
  const QpProblem p = Make(Eigen::MatrixXd::Zero(2, 2), Eigen::Vector2d(-1, -1), A,
                           Eigen::Vector3d(0, 0, -kInf), Eigen::Vector3d(kInf, kInf, 1));
  EXPECT_EQ(MakeActiveSetSolver()->Solve(p, QpSettings{}).status,
            QpStatus::kDualInfeasible);
}

TEST(ActiveSetTest, UnboundedSingularQpIsDualInfeasible) {
  // min ½x1² − x2 s.t. x2 ≥ 0: P is flat along x2, where q descends.
  Eigen::MatrixXd A(1, 2);
  A << 0, 1;
  const QpProblem p =
      Make(Eigen::Vector2d(1, 0).asDiagonal().toDenseMatrix(), Eigen::Vector2d(0, -1), A,
           Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, kInf));
  EXPECT_EQ(MakeActiveSetSolver()->Solve(p, QpSettings{}).status,
            QpStatus::kDualInfeasible);
}

// A manufactured strictly convex QP with a known solution: pick x*, the active rows and
// y* with the right signs, then q = −Px* − Aᵀy* and bounds tight on active rows.
struct Manufactured {
  QpProblem problem;
  Eigen::VectorXd x;
  Eigen::VectorXd y;
};

Manufactured MakeManufactured(int n, int m, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.1, 1.0);
  const auto random = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int j = 0; j < c; ++j)
      for (int i = 0; i < r; ++i) M(i, j) = normal(gen);
    return M;
  };
  const Eigen::MatrixXd B = random(n, n);
  Manufactured out;
  QpProblem& p = out.problem;
  p.P = Eigen::MatrixXd(B * B.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n));
  const Eigen::MatrixXd A = random(m, n);
  p.A = A;
  out.x = random(n, 1);
  out.y = Eigen::VectorXd::Zero(m);
  const Eigen::VectorXd ax = A * out.x;
  p.l.resize(m);
  p.u.resize(m);
  for (int i = 0; i < m; ++i) {
    const int kind = i < n / 2 ? static_cast<int>(gen() % 3) : 3;  // ≤ n/2 active rows.
    if (kind == 0) {                                               // Upper active.
      out.y(i) = uniform(gen);
      p.l(i) = ax(i) - 1.0;
      p.u(i) = ax(i);
    } else if (kind == 1) {  // Lower active.
      out.y(i) = -uniform(gen);
      p.l(i) = ax(i);
      p.u(i) = kInf;
    } else if (kind == 2) {  // Equality.
      out.y(i) = normal(gen);
      p.l(i) = p.u(i) = ax(i);
    } else {  // Inactive.
      p.l(i) = ax(i) - uniform(gen);
      p.u(i) = gen() % 2 ? ax(i) + uniform(gen) : kInf;
    }
  }
  p.q = -(p.P.dense() * out.x) - A.transpose() * out.y;
  return out;
}

TEST(ActiveSetTest, ManufacturedSolutionRecovered) {
  const Manufactured mf = MakeManufactured(30, 60, 7);
  const QpResult r = MakeActiveSetSolver()->Solve(mf.problem, Tight());
  ExpectKkt(mf.problem, r, 1e-8);
  EXPECT_LE((r.x - mf.x).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_LE((r.y - mf.y).lpNorm<Eigen::Infinity>(), 1e-7);
}

// A well-conditioned positive definite P is solved in exact mode: no proximal term, one
// outer iteration; a singular P (HS51) keeps the proximal loop.
TEST(ActiveSetTest, PositiveDefiniteHessianIsSolvedWithoutProximalTerm) {
  const Manufactured mf = MakeManufactured(30, 60, 7);
  ActiveSetSolver solver;
  ASSERT_EQ(solver.Setup(mf.problem, Tight()), QpStatus::kNotSolved);
  EXPECT_EQ(solver.proximal_weight(), 0.0);
  ExpectKkt(mf.problem, solver.Solve(), 1e-8);
  EXPECT_EQ(solver.proximal_iterations(), 1);

  Eigen::MatrixXd P(5, 5);
  P << 2, -2, 0, 0, 0, -2, 4, 2, 0, 0, 0, 2, 2, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0, 2;
  Eigen::MatrixXd A(3, 5);
  A << 1, 3, 0, 0, 0, 0, 0, 1, 1, -2, 0, 1, 0, 0, -1;
  Eigen::VectorXd q(5);
  q << 0, -4, -4, -2, -2;
  ActiveSetSolver singular;
  ASSERT_EQ(singular.Setup(
                Make(P, q, A, Eigen::Vector3d(4, 0, 0), Eigen::Vector3d(4, 0, 0), 6.0),
                Tight()),
            QpStatus::kNotSolved);
  EXPECT_GT(singular.proximal_weight(), 0.0);
  EXPECT_EQ(singular.Solve().status, QpStatus::kSolved);
}

// Exact mode whose residuals miss eps_abs hands the solve to the proximal loop: a
// positive definite P with condition number 1e9 (inside the exact-mode pivot test) and
// an eps_abs at the level of its rounding. The answer is still checked against KKT.
TEST(ActiveSetTest, ExactModeMissingTheResidualsContinuesProximally) {
  std::mt19937 gen(5);
  std::normal_distribution<double> normal(0.0, 1.0);
  const int n = 12, m = 20;
  Eigen::MatrixXd Q = Eigen::MatrixXd::NullaryExpr(n, n, [&] { return normal(gen); });
  Q = Eigen::HouseholderQR<Eigen::MatrixXd>(Q).householderQ();
  Eigen::VectorXd eig(n);
  for (int i = 0; i < n; ++i) eig(i) = std::pow(10.0, 4.0 - 9.0 * i / (n - 1));
  const Eigen::MatrixXd P = Q * eig.asDiagonal() * Q.transpose();
  const Eigen::MatrixXd A =
      Eigen::MatrixXd::NullaryExpr(m, n, [&] { return normal(gen); });
  const Eigen::VectorXd q =
      1e3 * Eigen::VectorXd::NullaryExpr(n, [&] { return normal(gen); });
  const QpProblem p =
      Make(0.5 * (P + P.transpose()), q, A, Eigen::VectorXd::Constant(m, -1.0),
           Eigen::VectorXd::Constant(m, 1.0));
  QpSettings s;
  s.eps_abs = 1e-11;
  ActiveSetSolver solver;
  ASSERT_EQ(solver.Setup(p, s), QpStatus::kNotSolved);
  ASSERT_EQ(solver.proximal_weight(), 0.0);  // Exact mode was entered.
  const QpResult r = solver.Solve();
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const QpResiduals res = ComputeQpResiduals(p, r.x, r.y);
  EXPECT_LE(res.primal, s.eps_abs);
  EXPECT_LE(res.dual, s.eps_abs);
  EXPECT_GE(solver.proximal_iterations(), 2);  // Handed over to the proximal loop ...
  EXPECT_GT(solver.proximal_weight(), 0.0);    // ... with its factor.
}

TEST(ActiveSetTest, WarmResolveAfterSmallChangeTakesFewerIterations) {
  const Manufactured mf = MakeManufactured(40, 80, 11);
  auto solver = MakeActiveSetSolver();
  ASSERT_EQ(solver->Setup(mf.problem, Tight()), QpStatus::kNotSolved);
  ExpectKkt(mf.problem, solver->Solve(), 1e-8);

  QpProblem changed = mf.problem;
  std::mt19937 gen(3);
  std::normal_distribution<double> normal(0.0, 1e-3);
  for (int i = 0; i < changed.n(); ++i) changed.q(i) += normal(gen);
  solver->UpdateVectors(changed.q, Eigen::VectorXd(), Eigen::VectorXd());
  const QpResult warm = solver->Solve();
  ExpectKkt(changed, warm, 1e-8);

  const QpResult cold = MakeActiveSetSolver()->Solve(changed, Tight());
  ExpectKkt(changed, cold, 1e-8);
  EXPECT_NEAR(warm.objective, cold.objective,
              1e-8 * std::max(1.0, std::abs(cold.objective)));
  EXPECT_GT(cold.iterations, 5);
  EXPECT_LT(warm.iterations, cold.iterations) << "warm " << warm.iterations;

  // The explicit WarmStart(x, y) of a fresh solver does as well.
  auto fresh = MakeActiveSetSolver();
  fresh->Setup(changed, Tight());
  fresh->WarmStart(cold.x, cold.y);
  const QpResult given = fresh->Solve();
  ExpectKkt(changed, given, 1e-8);
  EXPECT_LT(given.iterations, cold.iterations);

  // warm_start = false repeats the cold iteration count.
  QpSettings no_warm = Tight();
  no_warm.warm_start = false;
  auto plain = MakeActiveSetSolver();
  plain->Setup(mf.problem, no_warm);
  plain->Solve();
  plain->UpdateVectors(changed.q, Eigen::VectorXd(), Eigen::VectorXd());
  EXPECT_EQ(plain->Solve().iterations, cold.iterations);
}

TEST(ActiveSetTest, UpdateMatricesResolvesTheNewProblem) {
  const Manufactured mf = MakeManufactured(20, 40, 5);
  auto solver = MakeActiveSetSolver();
  solver->Setup(mf.problem, Tight());
  ExpectKkt(mf.problem, solver->Solve(), 1e-8);
  QpProblem changed = mf.problem;
  changed.P = Eigen::MatrixXd(mf.problem.P.dense() * 1.5);
  solver->UpdateMatrices(changed.P, QpMatrix());
  const QpResult warm = solver->Solve();
  ExpectKkt(changed, warm, 1e-8);
  const QpResult cold = MakeActiveSetSolver()->Solve(changed, Tight());
  EXPECT_NEAR(warm.objective, cold.objective,
              1e-8 * std::max(1.0, std::abs(cold.objective)));
}

// A dense A whose zeros move between updates (entries of the set-up's pattern zeroed;
// entries outside it, zero at set-up, filled in; values only): each update solves the
// new problem as a fresh set-up does.
TEST(ActiveSetTest, UpdateOfDenseConstraintsWhoseZerosMove) {
  const Manufactured mf = MakeManufactured(15, 30, 13);
  // Bounds around A x of the manufactured solution: feasible, some of them active.
  const auto with_a = [&mf](const Eigen::MatrixXd& a) {
    QpProblem p = mf.problem;
    p.A = a;
    const Eigen::VectorXd ax = a * mf.x;
    p.l = ax.array() - 0.1;
    p.u = ax.array() + 0.01;
    return p;
  };
  Eigen::MatrixXd a = mf.problem.A.dense();
  a.block(20, 5, 10, 5).setZero();  // Outside the row pattern of the set-up.
  const QpProblem initial = with_a(a);
  auto solver = MakeActiveSetSolver();
  ASSERT_EQ(solver->Setup(initial, Tight()), QpStatus::kNotSolved);
  ExpectKkt(initial, solver->Solve(), 1e-8);
  for (int round = 0; round < 3; ++round) {
    if (round == 0) a.block(0, 0, 10, 5).setZero();           // Zeros in the pattern.
    if (round == 1) a.block(20, 5, 10, 5).setConstant(0.25);  // Outside the pattern.
    if (round == 2) a *= 0.5;                                 // Values only.
    const QpProblem changed = with_a(a);
    solver->UpdateMatrices(QpMatrix(), changed.A);
    solver->UpdateVectors(Eigen::VectorXd(), changed.l, changed.u);
    const QpResult warm = solver->Solve();
    ExpectKkt(changed, warm, 1e-8);
    const QpResult cold = MakeActiveSetSolver()->Solve(changed, Tight());
    ASSERT_EQ(cold.status, QpStatus::kSolved);
    EXPECT_LE((warm.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-7) << "round " << round;
  }
}

TEST(ActiveSetTest, SparseInputGivesTheSameAnswer) {
  const Manufactured mf = MakeManufactured(20, 40, 9);
  QpProblem sparse = mf.problem;
  sparse.P = mf.problem.P.ToSparse();
  sparse.A = mf.problem.A.ToSparse();
  const QpResult r = MakeActiveSetSolver()->Solve(sparse, Tight());
  ExpectKkt(sparse, r, 1e-8);
  EXPECT_LE((r.x - mf.x).lpNorm<Eigen::Infinity>(), 1e-7);
}

// The backend multiplies a sparse P in three ways (dense copy in the factor's spare
// triangle for a full or a banded pattern at least 1/8 full, sparse product below):
// each must give the answer of dense storage. Banded P = BBᵀ + I with B of bandwidth
// `half` (1: a diagonal P, the sparse product; 5: nine diagonals; n: full).
TEST(ActiveSetTest, SparsePatternsOfPGiveTheDenseAnswer) {
  const int n = 40;
  for (int half : {1, 5, n}) {
    SCOPED_TRACE(half);
    Manufactured mf = MakeManufactured(n, 30, 13);
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(n, n);
    for (int j = 0; j < n; ++j) {
      for (int i = std::max(0, j - half / 2); i <= std::min(n - 1, j + half / 2); ++i) {
        B(i, j) = 1.0 + 0.1 * ((i * 7 + j * 3) % 5);
      }
    }
    const Eigen::MatrixXd P = B * B.transpose() + Eigen::MatrixXd::Identity(n, n);
    QpProblem dense = mf.problem;
    dense.P = P;
    dense.q = -(P * mf.x) - mf.problem.A.dense().transpose() * mf.y;
    QpProblem sparse = dense;
    sparse.P = SparseMatrixd(P.sparseView());
    const QpResult rd = MakeActiveSetSolver()->Solve(dense, Tight());
    const QpResult rs = MakeActiveSetSolver()->Solve(sparse, Tight());
    ExpectKkt(dense, rd, 1e-8);
    ExpectKkt(sparse, rs, 1e-8);
    EXPECT_LE((rd.x - mf.x).lpNorm<Eigen::Infinity>(), 1e-7);
    EXPECT_LE((rs.x - mf.x).lpNorm<Eigen::Infinity>(), 1e-7);
  }
}

TEST(ActiveSetTest, IterationLimitIsReported) {
  const Manufactured mf = MakeManufactured(30, 60, 7);
  QpSettings s = Tight();
  s.max_iterations = 2;
  const QpResult r = MakeActiveSetSolver()->Solve(mf.problem, s);
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_EQ(r.x.size(), 30);
}

TEST(ActiveSetTest, TimeLimitIsReported) {
  const Manufactured mf = MakeManufactured(30, 60, 7);
  QpSettings s = Tight();
  s.time_limit_s = 1e-12;
  const QpResult r = MakeActiveSetSolver()->Solve(mf.problem, s);
  EXPECT_EQ(r.status, QpStatus::kTimeLimit);
}

TEST(ActiveSetTest, RefusesProblemsBeyondItsSize) {
  QpProblem big;
  big.q = Eigen::VectorXd::Zero(ActiveSetSolver::kMaxVariables + 1);
  const QpCapability cap = MakeActiveSetSolver()->CanSolve(big);
  EXPECT_FALSE(cap.ok);
  EXPECT_NE(cap.reason.find("n = 5001"), std::string::npos);
  QpProblem many;
  many.q = Eigen::VectorXd::Zero(2);
  many.l = Eigen::VectorXd::Zero(ActiveSetSolver::kMaxConstraints + 1);
  EXPECT_FALSE(MakeActiveSetSolver()->CanSolve(many).ok);
}

TEST(ActiveSetTest, RowsWithoutBoundsAreIgnored) {
  Eigen::MatrixXd A(2, 2);
  A << 1, 1, 1, 0;
  const QpProblem p = Make(Eigen::MatrixXd::Identity(2, 2), Eigen::Vector2d(1, 1), A,
                           Eigen::Vector2d(-kInf, 0.5), Eigen::Vector2d(kInf, kInf));
  const QpResult r = MakeActiveSetSolver()->Solve(p, Tight());
  ExpectKkt(p, r, 1e-8);
  EXPECT_NEAR(r.x(0), 0.5, 1e-9);
  EXPECT_NEAR(r.x(1), -1.0, 1e-9);
  EXPECT_EQ(r.y(0), 0.0);
}

// Seam regression: a dense P with n > 2000 takes the sparse LDLᵀ branch of the PSD test,
// which used to read the (empty) sparse view of a dense matrix.
TEST(ActiveSetTest, SeamChecksLargeDensePositiveSemidefiniteness) {
  const int n = 2001;
  Eigen::VectorXd diag = Eigen::VectorXd::Ones(n);
  QpProblem p;
  p.q = Eigen::VectorXd::Zero(n);
  p.A = Eigen::MatrixXd(0, n);
  p.P = Eigen::MatrixXd(diag.asDiagonal());
  EXPECT_EQ(ValidateQpProblem(p), "");
  diag(7) = -1.0;
  p.P = Eigen::MatrixXd(diag.asDiagonal());
  EXPECT_NE(ValidateQpProblem(p).find("not convex"), std::string::npos);
}

}  // namespace
}  // namespace ampc
