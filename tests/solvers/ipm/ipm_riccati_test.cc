// The engines of the "ipm" backend, chosen by QpSettings::ipm.engine: the Riccati
// recursion on stage QPs (StageQp::ToQpProblem) against the sparse KKT LDLᵀ and against
// active_set, its selection rules and refusals, the sparse and dense normal equations
// against the KKT engine, infeasibility found by the Riccati engine, values-only matrix
// updates.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "ampc/solvers/ipm/ipm_solver.h"
#include "ampc/solvers/linalg/dense_kernels_internal.h"
#include "ampc/solvers/qp/qp_solver.h"
#include "ampc/solvers/qp/stage_qp.h"
#include "support/random_qp.h"

namespace ampc {
namespace {

struct RiccatiCase {
  int nx = 3;
  int nu = 2;
  int horizon = 10;
  unsigned seed = 1;
};

// A random stage QP: stable-ish dynamics (spectral norm 0.95), strictly convex stage
// costs, box bounds on x and u (some active), general rows C x + D u on odd stages and
// an equality row every third stage.
StageQp RandomRiccatiQp(const RiccatiCase& c) {
  std::mt19937 gen(c.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto rnd = [&](int r, int cols, double scale) {
    Eigen::MatrixXd m(r, cols);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < cols; ++j) m(i, j) = scale * normal(gen);
    return m;
  };
  StageQp qp;
  qp.stages.resize(c.horizon + 1);
  for (int k = 0; k <= c.horizon; ++k) {
    StageQpStage& s = qp.stages[k];
    const int nu = k == c.horizon ? 0 : c.nu;
    const int d = c.nx + nu;
    const Eigen::MatrixXd L = rnd(d, d, 1.0);
    const Eigen::MatrixXd H =
        L * L.transpose() / d + 0.2 * Eigen::MatrixXd::Identity(d, d);
    s.Q = H.topLeftCorner(c.nx, c.nx);
    s.S = H.bottomLeftCorner(nu, c.nx);
    s.R = H.bottomRightCorner(nu, nu);
    s.q = rnd(c.nx, 1, 1.0);
    s.r = rnd(nu, 1, 1.0);
    if (k < c.horizon) {
      Eigen::MatrixXd A = rnd(c.nx, c.nx, 1.0);
      A *= 0.95 / Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()[0];
      s.A = A;
      s.B = rnd(c.nx, nu, 1.0);
      s.b = rnd(c.nx, 1, 0.1);
      s.u_min = -Eigen::VectorXd::Ones(nu);
      s.u_max = Eigen::VectorXd::Ones(nu);
    }
    s.x_min = Eigen::VectorXd::Constant(c.nx, -0.6);
    s.x_max = Eigen::VectorXd::Constant(c.nx, 0.6);
    if (k % 4 == 1) s.x_max[0] = kQpInfinity;  // One-sided.
    const bool general = k % 2 == 1;
    const bool equality = nu > 0 && k % 3 == 2;
    const int ng = (general ? 2 : 0) + (equality ? 1 : 0);
    s.C.setZero(ng, c.nx);
    s.D.setZero(ng, nu);
    s.g_min.setZero(ng);
    s.g_max.setZero(ng);
    int row = 0;
    if (general) {
      s.C.topRows(2) = rnd(2, c.nx, 1.0);
      s.D.topRows(2) = rnd(2, nu, 1.0);
      s.g_min.head(2) << -0.8, -kQpInfinity;
      s.g_max.head(2) << 0.8, 0.5;
      row = 2;
    }
    if (equality) {  // D u dominates, so that |u| ≤ 1 can meet it.
      s.C.row(row) = rnd(1, c.nx, 0.05);
      s.D.row(row) = rnd(1, nu, 1.0);
      s.D(row, 0) = 2.0;
      s.g_min[row] = s.g_max[row] = 0.1;
    }
  }
  qp.x0 = rnd(c.nx, 1, 0.3);
  return qp;
}

QpSettings Engine(IpmEngine engine) {
  QpSettings s;
  s.eps_abs = 1e-9;
  s.max_iterations = 200;
  s.ipm.engine = engine;
  return s;
}

TEST(IpmRiccati, MatchesKktAndActiveSetOnRandomStageQps) {
  const RiccatiCase cases[] = {{2, 1, 5, 1},  {3, 2, 12, 2}, {4, 3, 20, 3},
                               {5, 1, 30, 4}, {6, 3, 8, 5},  {2, 2, 25, 6}};
  for (const RiccatiCase& c : cases) {
    SCOPED_TRACE("nx " + std::to_string(c.nx) + " nu " + std::to_string(c.nu) + " N " +
                 std::to_string(c.horizon) + " seed " + std::to_string(c.seed));
    const QpProblem p = RandomRiccatiQp(c).ToQpProblem();
    IpmSolver riccati;
    ASSERT_EQ(riccati.Setup(p, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved)
        << riccati.result().message;
    EXPECT_TRUE(riccati.uses_riccati());
    const QpResult r = riccati.Solve();
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    IpmSolver kkt;
    const QpResult rk = kkt.Solve(p, Engine(IpmEngine::kKkt));
    EXPECT_FALSE(kkt.uses_riccati());
    ASSERT_EQ(rk.status, QpStatus::kSolved) << rk.message;
    const QpResult ra = MakeQpSolver("active_set")->Solve(p, QpSettings::HighAccuracy());
    ASSERT_EQ(ra.status, QpStatus::kSolved) << ra.message;
    EXPECT_LE((r.x - rk.x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_LE((r.x - ra.x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_NEAR(r.objective, rk.objective, 1e-6);
    EXPECT_NEAR(r.objective, ra.objective, 1e-6);
    EXPECT_LE(r.primal_residual, 1e-8);
    EXPECT_LE(r.dual_residual, 1e-8);
    // Active bounds make the comparison meaningful.
    int active = 0;
    for (int i = 0; i < p.m(); ++i)
      active += std::abs(ra.y[i]) > 1e-6 && p.l[i] != p.u[i];
    EXPECT_GT(active, 0);
  }
}

// The SSE2 and the AVX2 + FMA copies of the dense kernels (dense_kernels_internal.h):
// each gives the same bytes on a second run; the two solutions agree to the tolerance
// (they round differently).
TEST(IpmRiccati, BothCopiesOfTheDenseKernelsGiveTheSameSolution) {
  if (!internal::CpuHasAvx2Fma()) GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  const RiccatiCase cases[] = {{5, 1, 30, 4}, {6, 3, 8, 5}, {9, 2, 40, 7}};
  for (const RiccatiCase& c : cases) {
    SCOPED_TRACE("nx " + std::to_string(c.nx) + " nu " + std::to_string(c.nu));
    const QpProblem p = RandomRiccatiQp(c).ToQpProblem();
    QpResult r[2];
    for (int avx = 0; avx < 2; ++avx) {
      QpSettings s = Engine(IpmEngine::kRiccati);  // The copy passed, no global state.
      s.ipm.dense_kernels =
          avx == 1 ? IpmDenseKernels::kAvx2 : IpmDenseKernels::kBaseline;
      IpmSolver solver;
      r[avx] = solver.Solve(p, s);
      ASSERT_EQ(r[avx].status, QpStatus::kSolved) << r[avx].message;
      IpmSolver again;
      const QpResult r2 = again.Solve(p, s);
      EXPECT_EQ(r2.iterations, r[avx].iterations);
      EXPECT_TRUE(r2.x == r[avx].x && r2.y == r[avx].y) << "avx " << avx;
    }
    EXPECT_LE((r[0].x - r[1].x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_NEAR(r[0].objective, r[1].objective, 1e-6);
  }
}

// Rows of equal values share one rank-one term of the factor (a two-sided bound written
// as two one-sided rows, as the stage-wise MPC builder writes its output bounds): the
// same solution as the two-sided row, its multiplier the sum of the two, the same as the
// KKT engine on the split problem; a row repeated with its own bound (degenerate) too.
TEST(IpmRiccati, RowsOfEqualValuesShareTheirTermAndKeepTheirMultipliers) {
  const StageQp base = RandomRiccatiQp({4, 2, 15, 8});
  StageQp split = base;
  for (StageQpStage& s : split.stages) {
    if (s.ng() < 2) continue;
    const int ng = s.ng();
    // Row 0 (two-sided) becomes rows 0 (lower side) and ng (upper side); row 1
    // (g ≤ 0.5) is repeated as row ng + 1 with g ≤ 0.6.
    s.C.conservativeResize(ng + 2, Eigen::NoChange);
    s.D.conservativeResize(ng + 2, Eigen::NoChange);
    s.g_min.conservativeResize(ng + 2);
    s.g_max.conservativeResize(ng + 2);
    s.C.row(ng) = s.C.row(0);
    s.D.row(ng) = s.D.row(0);
    s.g_min[ng] = -kQpInfinity;
    s.g_max[ng] = s.g_max[0];
    s.g_max[0] = kQpInfinity;
    s.C.row(ng + 1) = s.C.row(1);
    s.D.row(ng + 1) = s.D.row(1);
    s.g_min[ng + 1] = -kQpInfinity;
    s.g_max[ng + 1] = 0.6;
  }
  const QpProblem pb = base.ToQpProblem();
  const QpProblem ps = split.ToQpProblem();
  ASSERT_EQ(ps.m(), pb.m() + 2 * 8);  // Stages 1, 3, …, 15 have general rows.
  IpmSolver riccati;
  const QpResult r = riccati.Solve(ps, Engine(IpmEngine::kRiccati));
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  IpmSolver kkt;
  const QpResult rk = kkt.Solve(ps, Engine(IpmEngine::kKkt));
  ASSERT_EQ(rk.status, QpStatus::kSolved) << rk.message;
  IpmSolver unsplit;
  const QpResult rb = unsplit.Solve(pb, Engine(IpmEngine::kRiccati));
  ASSERT_EQ(rb.status, QpStatus::kSolved) << rb.message;
  EXPECT_LE((r.x - rk.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LE((r.x - rb.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(r.objective, rb.objective, 1e-6);
  EXPECT_LE(r.primal_residual, 1e-8);
  EXPECT_LE(r.dual_residual, 1e-8);
  // Per stage with general rows: the split rows' multipliers against the unsplit row's.
  const QpStageStructure& ss = *ps.stages;
  const QpStageStructure& sb = *pb.stages;
  int active = 0;
  for (int k = 0; k < ss.num_stages(); ++k) {
    if (sb.num_general_rows[k] < 2) continue;
    const int gs = ss.general_row[k], gb = sb.general_row[k], ng = sb.num_general_rows[k];
    EXPECT_NEAR(r.y[gs] + r.y[gs + ng], rb.y[gb], 1e-6) << "stage " << k;
    EXPECT_NEAR(r.y[gs + 1] + r.y[gs + ng + 1], rb.y[gb + 1], 1e-6) << "stage " << k;
    EXPECT_LE(r.y[gs], 1e-8);                  // A lower side: y ≤ 0.
    EXPECT_GE(r.y[gs + ng], -1e-8);            // An upper side: y ≥ 0.
    EXPECT_NEAR(r.y[gs + ng + 1], 0.0, 1e-6);  // g ≤ 0.6 is looser than g ≤ 0.5.
    for (int i = 0; i < ng + 2; ++i) EXPECT_NEAR(r.y[gs + i], rk.y[gs + i], 1e-6);
    active += std::abs(rb.y[gb]) > 1e-6 || std::abs(rb.y[gb + 1]) > 1e-6;
  }
  EXPECT_GT(active,
            0);  // Some of those rows bind, so that the multipliers say something.
}

TEST(IpmRiccati, WithoutScalingAndForced) {
  const QpProblem p = RandomRiccatiQp({4, 2, 15, 7}).ToQpProblem();
  QpSettings s = Engine(IpmEngine::kRiccati);
  s.ipm.scaling_iterations = 0;
  IpmSolver riccati;
  const QpResult r = riccati.Solve(p, s);
  EXPECT_TRUE(riccati.uses_riccati());
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const QpResult rk = MakeQpSolver("ipm")->Solve(p, Engine(IpmEngine::kKkt));
  ASSERT_EQ(rk.status, QpStatus::kSolved) << rk.message;
  EXPECT_LE((r.x - rk.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(r.objective, rk.objective, 1e-6);
}

TEST(IpmRiccati, ChosenOnlyWithFittingStages) {
  QpProblem p = RandomRiccatiQp({3, 1, 6, 8}).ToQpProblem();
  IpmSolver with;
  ASSERT_EQ(with.Setup(p, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved);
  EXPECT_TRUE(with.uses_riccati());
  EXPECT_FALSE(with.uses_dense_path());
  EXPECT_FALSE(with.uses_normal_equations());
  const QpResult r = with.Solve();
  ASSERT_EQ(r.status, QpStatus::kSolved);

  IpmSolver kkt;  // A forced engine wins over the stages.
  ASSERT_EQ(kkt.Setup(p, Engine(IpmEngine::kKkt)), QpStatus::kNotSolved);
  EXPECT_FALSE(kkt.uses_riccati());

  const QpProblem flat = [&] {
    QpProblem q = p;
    q.stages = nullptr;
    return q;
  }();
  IpmSolver without;
  ASSERT_EQ(without.Setup(flat, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved);
  EXPECT_FALSE(without.uses_riccati());
  const QpResult rf = without.Solve();
  ASSERT_EQ(rf.status, QpStatus::kSolved);
  EXPECT_LE((r.x - rf.x).lpNorm<Eigen::Infinity>(), 1e-6);

  // Forced Riccati without stages: refused at Setup.
  IpmSolver forced;
  EXPECT_EQ(forced.Setup(flat, Engine(IpmEngine::kRiccati)), QpStatus::kUnsupported);
  EXPECT_NE(forced.result().message.find("riccati"), std::string::npos)
      << forced.result().message;
  EXPECT_FALSE(forced.uses_riccati());
  EXPECT_EQ(forced.Solve().status, QpStatus::kUnsupported);
}

TEST(IpmRiccati, StagesThatDoNotFitFallBackOrAreRefused) {
  const StageQp sqp = RandomRiccatiQp({3, 2, 6, 9});
  // A general row of stage 2 that also touches x_3: not stage-local.
  QpProblem p = sqp.ToQpProblem();
  const QpStageStructure& st = *p.stages;
  Eigen::MatrixXd A = Eigen::MatrixXd(p.A.ToSparse());
  A(st.general_row[3], st.x_offset[4]) = 0.5;
  SparseMatrixd As = A.sparseView(0.0, 0.0);
  p.A = QpMatrix(As);
  IpmSolver fallback;
  ASSERT_EQ(fallback.Setup(p, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved);
  EXPECT_FALSE(fallback.uses_riccati());
  EXPECT_EQ(fallback.Solve().status, QpStatus::kSolved);
  IpmSolver forced;
  EXPECT_EQ(forced.Setup(p, Engine(IpmEngine::kRiccati)), QpStatus::kUnsupported);
  EXPECT_NE(forced.result().message.find("touches stages"), std::string::npos)
      << forced.result().message;

  // P coupling two stages.
  QpProblem q = sqp.ToQpProblem();
  Eigen::MatrixXd P = Eigen::MatrixXd(q.P.ToSparse());
  P(st.u_offset[1], st.x_offset[2]) = P(st.x_offset[2], st.u_offset[1]) = 0.01;
  SparseMatrixd Ps = P.sparseView(0.0, 0.0);
  q.P = QpMatrix(Ps);
  EXPECT_EQ(forced.Setup(q, Engine(IpmEngine::kRiccati)), QpStatus::kUnsupported);
  EXPECT_NE(forced.result().message.find("P couples"), std::string::npos)
      << forced.result().message;
  ASSERT_EQ(fallback.Setup(q, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved);
  EXPECT_FALSE(fallback.uses_riccati());
}

TEST(IpmRiccati, InfeasibleStageQpIsPrimalInfeasible) {
  StageQp sqp = RandomRiccatiQp({3, 1, 10, 10});
  // |u| ≤ 1e-3 with x bounded in [−0.6, 0.6] except at stage 5, which must reach
  // x ≥ 5: unreachable.
  for (int k = 0; k < sqp.horizon(); ++k) {
    sqp.stages[k].u_min.setConstant(-1e-3);
    sqp.stages[k].u_max.setConstant(1e-3);
  }
  sqp.stages[5].x_min.setConstant(5.0);
  sqp.stages[5].x_max.setConstant(6.0);
  const QpProblem p = sqp.ToQpProblem();
  IpmSolver ipm;
  ASSERT_EQ(ipm.Setup(p, Engine(IpmEngine::kAuto)), QpStatus::kNotSolved);
  EXPECT_TRUE(ipm.uses_riccati());
  EXPECT_EQ(ipm.Solve().status, QpStatus::kPrimalInfeasible) << ipm.result().message;
}

TEST(IpmRiccati, UnboundedStageQpIsDualInfeasible) {
  StageQp sqp = RandomRiccatiQp({3, 1, 10, 12});
  // No cost but the linear one, nothing bounded but the equality rows (every third
  // stage): the inputs of the other stages run off to −r·∞.
  for (StageQpStage& s : sqp.stages) {
    s.Q.setZero();
    s.S.setZero();
    s.R.setZero();
    s.x_min.setConstant(-kQpInfinity);
    s.x_max.setConstant(kQpInfinity);
    s.u_min.setConstant(-kQpInfinity);
    s.u_max.setConstant(kQpInfinity);
    for (int i = 0; i < s.ng(); ++i) {
      if (s.g_min[i] != s.g_max[i]) {
        s.g_min[i] = -kQpInfinity;
        s.g_max[i] = kQpInfinity;
      }
    }
  }
  const QpProblem p = sqp.ToQpProblem();
  for (IpmEngine engine : {IpmEngine::kRiccati, IpmEngine::kKkt}) {
    IpmSolver ipm;
    ASSERT_EQ(ipm.Setup(p, Engine(engine)), QpStatus::kNotSolved) << ipm.result().message;
    EXPECT_EQ(ipm.uses_riccati(), engine == IpmEngine::kRiccati);
    EXPECT_EQ(ipm.Solve().status, QpStatus::kDualInfeasible) << ipm.result().message;
  }
}

TEST(IpmRiccati, ValuesOnlyMatrixUpdates) {
  const RiccatiCase c{3, 2, 10, 11};
  StageQp sqp = RandomRiccatiQp(c);
  QpProblem p = sqp.ToQpProblem();
  for (IpmEngine engine : {IpmEngine::kRiccati, IpmEngine::kKkt}) {
    IpmSolver ipm;
    ASSERT_EQ(ipm.Setup(p, Engine(engine)), QpStatus::kNotSolved);
    ASSERT_EQ(ipm.Solve().status, QpStatus::kSolved);
    StageQp next = sqp;
    for (int k = 0; k < next.horizon(); ++k) {
      next.stages[k].A *= 0.9;
      next.stages[k].R *= 2.0;
    }
    QpProblem updated = p;
    ASSERT_TRUE(next.WriteValues(&updated));
    ipm.UpdateMatrices(updated.P, updated.A);
    ipm.UpdateVectors(updated.q, updated.l, updated.u);
    EXPECT_EQ(ipm.uses_riccati(), engine == IpmEngine::kRiccati);
    const QpResult r = ipm.Solve();
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    const QpResult fresh = MakeQpSolver("ipm")->Solve(updated, Engine(IpmEngine::kKkt));
    ASSERT_EQ(fresh.status, QpStatus::kSolved);
    EXPECT_LE((r.x - fresh.x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_NEAR(r.objective, fresh.objective, 1e-6);

    // A block turning zero changes the pattern (zeros are dropped): set up again.
    next.stages[3].B.setZero();
    ASSERT_TRUE(next.WriteValues(&updated));
    ipm.UpdateMatrices(updated.P, updated.A);
    const QpResult r2 = ipm.Solve();
    ASSERT_EQ(r2.status, QpStatus::kSolved) << r2.message;
    EXPECT_EQ(ipm.uses_riccati(), engine == IpmEngine::kRiccati);
    const QpResult fresh2 = MakeQpSolver("ipm")->Solve(updated, Engine(IpmEngine::kKkt));
    EXPECT_LE((r2.x - fresh2.x).lpNorm<Eigen::Infinity>(), 1e-6);

    // A stage cost that is not convex is refused by the update.
    StageQp bad = next;
    bad.stages[2].R(0, 0) = -5.0;
    ASSERT_TRUE(bad.WriteValues(&updated));
    ipm.UpdateMatrices(updated.P, updated.A);
    EXPECT_EQ(ipm.Solve().status, QpStatus::kInvalidInput);
  }
}

// In speed mode a values-only matrix update scales as its set-up did (no Ruiz pass) and
// gives the bytes of a fresh speed-mode set-up on the new values; robust mode's update
// takes its passes again.
TEST(IpmRiccati, SpeedModeMatrixUpdateTakesNoScalingPass) {
  const RiccatiCase c{4, 2, 15, 13};
  StageQp sqp = RandomRiccatiQp(c);
  const QpProblem p = sqp.ToQpProblem();
  for (IpmMode mode : {IpmMode::kSpeed, IpmMode::kRobust}) {
    SCOPED_TRACE(std::string(to_string(mode)));
    QpSettings s = Engine(IpmEngine::kRiccati);
    s.ipm.mode = mode;
    s.warm_start = false;
    const int passes = mode == IpmMode::kSpeed ? 0 : s.ipm.scaling_iterations;
    IpmSolver ipm;
    ASSERT_EQ(ipm.Setup(p, s), QpStatus::kNotSolved);
    EXPECT_EQ(ipm.profile().scaling_passes, passes);
    ASSERT_EQ(ipm.Solve().status, QpStatus::kSolved);
    StageQp next = sqp;
    for (int k = 0; k < next.horizon(); ++k) {
      next.stages[k].A *= 0.95;
      next.stages[k].Q *= 3.0;
    }
    QpProblem updated = p;
    ASSERT_TRUE(next.WriteValues(&updated));
    ipm.UpdateMatrices(updated.P, updated.A);
    ASSERT_TRUE(ipm.uses_riccati());
    EXPECT_EQ(ipm.profile().scaling_passes, passes);
    ipm.UpdateVectors(updated.q, updated.l, updated.u);
    const QpResult r = ipm.Solve();
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    IpmSolver fresh_solver;
    const QpResult fresh = fresh_solver.Solve(updated, s);
    ASSERT_EQ(fresh.status, QpStatus::kSolved);
    // (The objectives differ by the constant r, which the updates do not carry.)
    EXPECT_EQ(r.iterations, fresh.iterations);
    EXPECT_EQ((r.x - fresh.x).lpNorm<Eigen::Infinity>(), 0.0);
    EXPECT_EQ((r.y - fresh.y).lpNorm<Eigen::Infinity>(), 0.0);
  }
}

// ToQpProblem keeps every entry of every stage block in the pattern, zeros included; the
// engines drop the stored zeros, so the same QP without them gives the same bytes. A row
// of one nonzero among stored zeros (x_k's first entry in C_k's first row here, on the
// odd stages) is then a bound, not a general row, in both.
TEST(IpmRiccati, StoredZerosAreDropped) {
  StageQp sqp = RandomRiccatiQp({3, 2, 8, 12});
  for (StageQpStage& s : sqp.stages) {
    s.S.setZero();
    if (s.C.rows() > 0 && s.g_min[0] != s.g_max[0]) {
      s.C.row(0).setZero();
      s.C(0, 0) = 1.0;
      s.D.row(0).setZero();
    }
  }
  const QpProblem p = sqp.ToQpProblem();
  const auto without_zeros = [](const QpMatrix& m) {
    SparseMatrixd s = m.sparse();
    s.prune([](Eigen::Index, Eigen::Index, double v) { return v != 0.0; });
    return QpMatrix(s);
  };
  QpProblem pruned = p;
  pruned.P = without_zeros(p.P);
  pruned.A = without_zeros(p.A);
  ASSERT_LT(pruned.P.sparse().nonZeros(), p.P.sparse().nonZeros());
  ASSERT_LT(pruned.A.sparse().nonZeros(), p.A.sparse().nonZeros());
  for (IpmEngine engine : {IpmEngine::kRiccati, IpmEngine::kKkt}) {
    SCOPED_TRACE(std::string(to_string(engine)));
    IpmSolver with, without;
    const QpResult r = with.Solve(p, Engine(engine));
    const QpResult rp = without.Solve(pruned, Engine(engine));
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    ASSERT_EQ(rp.status, QpStatus::kSolved) << rp.message;
    EXPECT_EQ(with.uses_riccati(), engine == IpmEngine::kRiccati);
    EXPECT_EQ(r.iterations, rp.iterations);
    EXPECT_TRUE((r.x.array() == rp.x.array()).all());
    EXPECT_TRUE((r.y.array() == rp.y.array()).all());
  }
}

// Setup's capability check (engine riccati) hands its work to the set-up that
// follows; a check of the solver's own problem outside Setup, and a later Setup on other
// data or with another engine, do not reuse it: each gives a fresh solver's bytes.
TEST(IpmRiccati, OneSolverSetUpAgainOnOtherData) {
  const QpProblem a = RandomRiccatiQp({3, 2, 8, 13}).ToQpProblem();
  const QpProblem b = RandomRiccatiQp({3, 2, 8, 14}).ToQpProblem();
  IpmSolver ipm;
  ASSERT_EQ(ipm.Setup(a, Engine(IpmEngine::kRiccati)), QpStatus::kNotSolved);
  ASSERT_EQ(ipm.Solve().status, QpStatus::kSolved);
  EXPECT_TRUE(ipm.CanSolve(ipm.problem()).ok);
  for (IpmEngine engine :
       {IpmEngine::kAuto, IpmEngine::kRiccati, IpmEngine::kKkt, IpmEngine::kRiccati}) {
    SCOPED_TRACE(std::string(to_string(engine)));
    ASSERT_EQ(ipm.Setup(b, Engine(engine)), QpStatus::kNotSolved);
    const QpResult r = ipm.Solve();
    IpmSolver fresh;
    const QpResult rf = fresh.Solve(b, Engine(engine));
    ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
    EXPECT_EQ(ipm.uses_riccati(), fresh.uses_riccati());
    EXPECT_EQ(r.iterations, rf.iterations);
    EXPECT_TRUE((r.x.array() == rf.x.array()).all());
    EXPECT_TRUE(ipm.CanSolve(a).ok);  // Another problem: nothing kept.
  }
}

TEST(IpmEngines, NormalEquationsAndDenseAgreeWithKkt) {
  testing::RandomQpOptions o;
  o.n = 40;
  o.active_upper = 6;
  o.active_lower = 6;
  o.inactive = 8;
  o.equalities = 4;
  o.bounds = 10;
  o.density = 0.15;
  o.rank_deficit = 0;
  o.weakly_active = 0;  // Nondegenerate: x converges as fast as the gap.
  o.duplicated = 0;
  o.dense = false;
  for (unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    o.seed = seed;
    testing::ManufacturedQp mq = testing::MakeRandomQp(o);
    // P + I keeps x* optimal (q − x*) and makes it the unique solution.
    SparseMatrixd P = mq.problem.P.ToSparse();
    SparseMatrixd I(o.n, o.n);
    I.setIdentity();
    P += I;
    mq.problem.P = QpMatrix(P);
    mq.problem.q -= mq.x_star;
    mq.objective = mq.problem.Objective(mq.x_star);
    IpmSolver kkt, normal, dense;
    const QpResult rk = kkt.Solve(mq.problem, Engine(IpmEngine::kKkt));
    const QpResult rn = normal.Solve(mq.problem, Engine(IpmEngine::kNormal));
    const QpResult rd = dense.Solve(mq.problem, Engine(IpmEngine::kDense));
    EXPECT_FALSE(kkt.uses_normal_equations());
    EXPECT_FALSE(kkt.uses_dense_path());
    EXPECT_TRUE(normal.uses_normal_equations());
    EXPECT_TRUE(dense.uses_dense_path());  // Sparse storage, converted.
    ASSERT_EQ(rk.status, QpStatus::kSolved) << rk.message;
    ASSERT_EQ(rn.status, QpStatus::kSolved) << rn.message;
    ASSERT_EQ(rd.status, QpStatus::kSolved) << rd.message;
    EXPECT_NEAR(rn.objective, rk.objective, 1e-6);
    EXPECT_NEAR(rd.objective, rk.objective, 1e-6);
    EXPECT_NEAR(rk.objective, mq.objective, 1e-6);
    EXPECT_LE((rn.x - rk.x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_LE((rd.x - rk.x).lpNorm<Eigen::Infinity>(), 1e-6);
    EXPECT_LE((rk.x - mq.x_star).lpNorm<Eigen::Infinity>(), 1e-6);
  }
}

TEST(IpmEngines, NamesRoundTripAndBadNamesAreRefused) {
  for (IpmEngine e : {IpmEngine::kAuto, IpmEngine::kKkt, IpmEngine::kNormal,
                      IpmEngine::kDense, IpmEngine::kRiccati}) {
    EXPECT_EQ(ParseIpmEngine(to_string(e)), e);
  }
  EXPECT_EQ(ParseIpmEngine("riccati"), IpmEngine::kRiccati);
  try {
    ParseIpmEngine("Riccati ");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(
        std::string(e.what()).find("settings.ipm.engine: unknown engine 'Riccati '"),
        std::string::npos)
        << e.what();
  }
}

// Speed mode (IpmMode::kSpeed) on the Riccati engine takes no Ruiz pass and drops the
// engine's iterative refinement and the residual of K that decides it. Against robust
// mode without scaling (the same scaled problem: none) the iterates are the same to
// 1e-9, robust mode computing at least one residual a factorization; against robust
// mode as set by default (10 passes) the solution is the same to the tolerance.
TEST(IpmRiccati, SpeedModeScalesNothingComputesNoResidualAndMatchesRobustMode) {
  const RiccatiCase cases[] = {{2, 1, 5, 1},  {3, 2, 12, 2}, {4, 3, 20, 3},
                               {5, 1, 30, 4}, {6, 3, 8, 5},  {9, 2, 40, 7}};
  for (const RiccatiCase& c : cases) {
    SCOPED_TRACE("nx " + std::to_string(c.nx) + " nu " + std::to_string(c.nu) + " N " +
                 std::to_string(c.horizon) + " seed " + std::to_string(c.seed));
    const QpProblem p = RandomRiccatiQp(c).ToQpProblem();
    // 0: robust, unscaled; 1: speed; 2: robust as by default.
    QpResult r[3];
    int residuals[3] = {0, 0, 0};
    int passes[3] = {-1, -1, -1};
    for (int run = 0; run < 3; ++run) {
      QpSettings s = Engine(IpmEngine::kRiccati);
      s.ipm.mode = run == 1 ? IpmMode::kSpeed : IpmMode::kRobust;
      if (run == 0) s.ipm.scaling_iterations = 0;
      IpmSolver solver;
      r[run] = solver.Solve(p, s);
      ASSERT_EQ(r[run].status, QpStatus::kSolved) << r[run].message;
      ASSERT_TRUE(solver.uses_riccati());
      residuals[run] = solver.profile().residuals;
      passes[run] = solver.profile().scaling_passes;
    }
    EXPECT_GT(residuals[0], 0);
    EXPECT_EQ(residuals[1], 0);
    EXPECT_EQ(passes[0], 0);
    EXPECT_EQ(passes[1], 0);
    EXPECT_EQ(passes[2], QpSettings{}.ipm.scaling_iterations);
    EXPECT_EQ(r[1].iterations, r[0].iterations);
    EXPECT_NEAR(r[1].objective, r[0].objective,
                1e-9 * std::max(1.0, std::abs(r[0].objective)));
    EXPECT_LE((r[1].x - r[0].x).lpNorm<Eigen::Infinity>(), 1e-9);
    EXPECT_LE(r[1].primal_residual, 1e-8);
    EXPECT_LE(r[1].dual_residual, 1e-8);
    EXPECT_NEAR(r[1].objective, r[2].objective,
                1e-6 * std::max(1.0, std::abs(r[2].objective)));
    EXPECT_LE(std::abs(r[1].iterations - r[2].iterations), 2);
  }
}

TEST(IpmModes, NamesRoundTripAndBadNamesAreRefused) {
  for (IpmMode m : {IpmMode::kRobust, IpmMode::kSpeed}) {
    EXPECT_EQ(ParseIpmMode(to_string(m)), m);
  }
  EXPECT_EQ(to_string(IpmMode::kSpeed), "speed");
  try {
    ParseIpmMode("fast");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("settings.ipm.mode: unknown mode 'fast'"),
              std::string::npos)
        << e.what();
  }
}

TEST(IpmEngines, DenseRefusesLargeProblems) {
  QpProblem p;
  const int n = 1001;
  SparseMatrixd I(n, n);
  I.setIdentity();
  p.P = QpMatrix(I);
  p.q = Eigen::VectorXd::Ones(n);
  p.A = QpMatrix(I);
  p.l = -Eigen::VectorXd::Ones(n);
  p.u = Eigen::VectorXd::Ones(n);
  IpmSolver ipm;
  EXPECT_EQ(ipm.Setup(p, Engine(IpmEngine::kDense)), QpStatus::kUnsupported);
  EXPECT_NE(ipm.result().message.find("dense"), std::string::npos);
}

}  // namespace
}  // namespace ampc
