// The C runtime's dense QP solver (codegen/runtime/ampc_qp_dense.c) against the toolkit's
// "active_set" backend on seeded random strictly convex QPs with bounds, equalities,
// one-sided, weakly active and duplicated rows: the same solution to 1e-9.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "ampc/solvers/qp/qp_solver.h"
#include "ampc_qp_dense.h"
#include "support/random_qp.h"

namespace ampc {
namespace {

// Copies a dense QP into the C solver (n ≤ AMPC_QP_NV, m ≤ AMPC_QP_NC).
void Load(const QpProblem& p, ampc_qp* qp) {
  ampc_qp_init(qp);
  qp->n = static_cast<int>(p.n());
  qp->m = static_cast<int>(p.m());
  for (int i = 0; i < qp->n; ++i) {
    for (int j = 0; j < qp->n; ++j) qp->P[i][j] = p.P.dense()(i, j);
    qp->q[i] = p.q(i);
  }
  for (int i = 0; i < qp->m; ++i) {
    for (int j = 0; j < qp->n; ++j) qp->A[i][j] = p.A.dense()(i, j);
    qp->l[i] = p.l(i);
    qp->u[i] = p.u(i);
  }
}

// A seeded random QP made strictly convex: P + I (MakeRandomQp's P = M Mᵀ may be
// singular), q − x* so that x* stays the optimum (the gradient at x* is unchanged).
testing::ManufacturedQp StrictlyConvex(testing::ManufacturedQp mq) {
  Eigen::MatrixXd P = mq.problem.P.dense();
  P += Eigen::MatrixXd::Identity(P.rows(), P.cols());
  mq.problem.P = QpMatrix(P);
  mq.problem.q -= mq.x_star;
  mq.objective = mq.problem.Objective(mq.x_star);
  return mq;
}

testing::RandomQpOptions Options(unsigned seed) {
  testing::RandomQpOptions o;
  o.seed = seed;
  o.n = 4 + static_cast<int>(seed % 9);  // 4 … 12 = AMPC_QP_NV for the paper's sizes
  o.rank_deficit = 0;
  o.bounds = std::min(o.n, 6);
  o.equalities = static_cast<int>(seed % 3);
  return o;
}

TEST(QpDenseTest, MatchesTheActiveSetBackendOnRandomStrictlyConvexQps) {
  double worst = 0.0;
  int solved = 0;
  for (unsigned seed = 1; seed <= 200; ++seed) {
    const testing::ManufacturedQp mq =
        StrictlyConvex(testing::MakeRandomQp(Options(seed)));
    ASSERT_LE(mq.problem.n(), AMPC_QP_NV);
    ASSERT_LE(mq.problem.m(), AMPC_QP_NC);
    QpSettings settings = QpSettings::ForMpc();
    settings.eps_abs = 1e-10;
    const std::unique_ptr<QpSolver> backend = MakeQpSolver("active_set");
    backend->Setup(mq.problem, settings);
    const QpResult& ref = backend->Solve();
    ASSERT_EQ(ref.status, QpStatus::kSolved) << "seed " << seed;

    static ampc_qp qp;  // 10 KiB: not on the stack
    Load(mq.problem, &qp);
    qp.eps_abs = 1e-10;
    ASSERT_EQ(ampc_qp_factor(&qp), AMPC_QP_NOT_SOLVED) << "seed " << seed;
    ASSERT_EQ(ampc_qp_solve(&qp), AMPC_QP_SOLVED)
        << "seed " << seed << " primal " << qp.primal_residual << " dual "
        << qp.dual_residual;
    double diff = 0.0;
    for (int i = 0; i < qp.n; ++i) diff = std::max(diff, std::abs(qp.x[i] - ref.x(i)));
    EXPECT_LE(diff, 1e-9) << "seed " << seed;
    // Strictly convex: both equal the manufactured optimum too.
    for (int i = 0; i < qp.n; ++i) EXPECT_NEAR(qp.x[i], mq.x_star(i), 1e-7) << seed;
    worst = std::max(worst, diff);
    ++solved;

    // Warm-started from its own multipliers the C solver needs no working-set change.
    ampc_real y[AMPC_QP_NC];
    std::copy(qp.y, qp.y + qp.m, y);
    ampc_qp_warm_start(&qp, y);
    ASSERT_EQ(ampc_qp_solve(&qp), AMPC_QP_SOLVED);
    EXPECT_EQ(qp.iterations, 0) << "seed " << seed;
    for (int i = 0; i < qp.n; ++i) EXPECT_NEAR(qp.x[i], ref.x(i), 1e-9);
  }
  EXPECT_EQ(solved, 200);
  RecordProperty("max_abs_x_difference", std::to_string(worst));
  std::printf("C solver vs active_set over 200 QPs: max |x_C - x_toolkit| = %.3g\n",
              worst);
}

TEST(QpDenseTest, ReportsInfeasibilityAndTheIterationBound) {
  // x ≥ 1 and x ≤ 0 on one variable: primal infeasible.
  static ampc_qp qp;
  ampc_qp_init(&qp);
  qp.n = 1;
  qp.m = 2;
  qp.P[0][0] = 1.0;
  qp.q[0] = 0.0;
  qp.A[0][0] = 1.0;
  qp.l[0] = 1.0;
  qp.u[0] = AMPC_QP_INF;
  qp.A[1][0] = 1.0;
  qp.l[1] = -AMPC_QP_INF;
  qp.u[1] = 0.0;
  ASSERT_EQ(ampc_qp_factor(&qp), AMPC_QP_NOT_SOLVED);
  EXPECT_EQ(ampc_qp_solve(&qp), AMPC_QP_PRIMAL_INFEASIBLE);

  // A QP needing several working-set changes stops at max_iterations = 1.
  const testing::ManufacturedQp mq = StrictlyConvex(testing::MakeRandomQp(Options(7)));
  Load(mq.problem, &qp);
  qp.max_iterations = 1;
  ASSERT_EQ(ampc_qp_factor(&qp), AMPC_QP_NOT_SOLVED);
  EXPECT_EQ(ampc_qp_solve(&qp), AMPC_QP_MAX_ITERATIONS);

  // A singular P is refused (the exact mode needs P positive definite).
  Load(mq.problem, &qp);
  for (int j = 0; j < qp.n; ++j) qp.P[0][j] = qp.P[j][0] = 0.0;
  EXPECT_EQ(ampc_qp_factor(&qp), AMPC_QP_NUMERICAL_ERROR);
  EXPECT_EQ(ampc_qp_solve(&qp), AMPC_QP_NUMERICAL_ERROR);
}

}  // namespace
}  // namespace ampc
