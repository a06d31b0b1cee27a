#include "ampc/solvers/admm/admm_solver.h"

#include <gtest/gtest.h>

#include <cstddef>
#include <random>
#include <vector>

#include "ampc/solvers/qp/qp_solver.h"

// Counts malloc calls while armed, to check that Solve does not allocate. Not under the
// sanitizers, which own malloc themselves.
#if defined(__SANITIZE_ADDRESS__)
#define AMPC_ADMM_COUNT_MALLOC 0
#else
#define AMPC_ADMM_COUNT_MALLOC 1
namespace {
thread_local bool g_count_malloc = false;
thread_local long g_malloc_calls = 0;
}  // namespace
extern "C" void* __libc_malloc(std::size_t size);  // NOLINT: glibc's allocator.
extern "C" void* malloc(std::size_t size) {        // NOLINT: interposed for the test.
  if (g_count_malloc) ++g_malloc_calls;
  return __libc_malloc(size);
}
#endif

namespace ampc {
namespace {

// Exposes the protected DoSolve, to measure allocations without the seam's residuals.
class ExposedAdmm : public AdmmSolver {
 public:
  using AdmmSolver::DoSolve;
};

QpSettings AdmmTight() {
  QpSettings s;
  s.eps_abs = 1e-7;
  s.eps_rel = 0.0;
  s.max_iterations = 20000;
  return s;
}

// A manufactured QP with known primal-dual solution (x*, y*): rows of A are random,
// each row is chosen active at its upper bound (y > 0), lower bound (y < 0), as an
// equality, or inactive (y = 0, strictly inside), and q = −P x* − Aᵀ y* makes the KKT
// conditions hold exactly. The last n rows are the identity (bounds), as in
// Maros–Meszaros. `rank` < n gives a singular P.
struct AdmmManufactured {
  QpProblem problem;
  Eigen::VectorXd x, y;
  double objective = 0.0;
};

AdmmManufactured MakeAdmmManufactured(int n, int m_general, int rank, unsigned seed,
                                      bool sparse) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 3);
  const int m = m_general + n;
  Eigen::MatrixXd F(n, rank);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < rank; ++j) F(i, j) = uni(gen);
  Eigen::MatrixXd P = F * F.transpose();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, n);
  for (int i = 0; i < m_general; ++i)
    for (int j = 0; j < n; ++j)
      if (uni(gen) > 0.0 || j == i % n) A(i, j) = uni(gen);
  A.bottomRows(n).setIdentity();
  AdmmManufactured out;
  out.x.resize(n);
  for (int j = 0; j < n; ++j) out.x(j) = uni(gen);
  out.y = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd ax = A * out.x;
  Eigen::VectorXd l(m), u(m);
  for (int i = 0; i < m; ++i) {
    const int k = kind(gen);
    const double mag = 0.5 + std::abs(uni(gen));
    if (k == 0) {  // Upper active.
      out.y(i) = mag;
      u(i) = ax(i);
      l(i) = i % 2 == 0 ? -kQpInfinity : ax(i) - 2.0;
    } else if (k == 1) {  // Lower active.
      out.y(i) = -mag;
      l(i) = ax(i);
      u(i) = i % 2 == 0 ? kQpInfinity : ax(i) + 2.0;
    } else if (k == 2 && i < m_general) {  // Equality.
      out.y(i) = uni(gen);
      l(i) = u(i) = ax(i);
    } else {  // Inactive.
      l(i) = ax(i) - 0.5 - std::abs(uni(gen));
      u(i) = i % 3 == 0 ? kQpInfinity : ax(i) + 0.5 + std::abs(uni(gen));
    }
  }
  QpProblem& p = out.problem;
  p.q = -P * out.x - A.transpose() * out.y;
  p.r = 0.25;
  if (sparse) {
    p.P = QpMatrix(SparseMatrixd(P.sparseView()));
    p.A = QpMatrix(SparseMatrixd(A.sparseView()));
  } else {
    p.P = P;
    p.A = A;
  }
  p.l = l;
  p.u = u;
  out.objective = p.Objective(out.x);
  return out;
}

void ExpectSolved(const QpResult& r, const QpSettings& s, double f_star) {
  EXPECT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_LE(r.primal_residual, s.eps_abs);
  EXPECT_LE(r.dual_residual, s.eps_abs);
  EXPECT_NEAR(r.objective, f_star, 1e-5 * std::max(1.0, std::abs(f_star)));
}

TEST(AdmmTest, RegistryMakesIt) {
  std::unique_ptr<QpSolver> solver = MakeQpSolver("admm");
  EXPECT_EQ(solver->id(), "admm");
  bool listed = false;
  for (const QpSolverInfo& info : ListQpSolvers())
    listed |= info.id == "admm" && info.available;
  EXPECT_TRUE(listed);
}

// min ½(x₁² + x₂²) s.t. x₁ + x₂ = 1: x = (½, ½), and x + Aᵀy = 0 gives y = −½.
TEST(AdmmTest, EqualityConstrainedLeastNorm) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::Vector2d::Zero();
  p.A = Eigen::MatrixXd(Eigen::RowVector2d(1.0, 1.0));
  p.l = p.u = Eigen::VectorXd::Ones(1);
  AdmmSolver solver;
  const QpResult r = solver.Solve(p, AdmmTight());
  ExpectSolved(r, AdmmTight(), 0.25);
  EXPECT_NEAR(r.x(0), 0.5, 1e-7);
  EXPECT_NEAR(r.x(1), 0.5, 1e-7);
  EXPECT_NEAR(r.y(0), -0.5, 1e-7);
}

// min ½‖x − a‖² s.t. 0 ≤ x ≤ 1: x = clamp(a, 0, 1), y = a − x (signed as the seam says:
// y > 0 at the upper bound).
TEST(AdmmTest, BoxProjection) {
  const Eigen::Vector4d a(-0.5, 0.3, 1.7, 1.0);
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(4, 4));
  p.q = -a;
  p.r = 0.5 * a.squaredNorm();
  p.A = Eigen::MatrixXd(Eigen::MatrixXd::Identity(4, 4));
  p.l = Eigen::VectorXd::Zero(4);
  p.u = Eigen::VectorXd::Ones(4);
  const QpResult r = AdmmSolver().Solve(p, AdmmTight());
  const Eigen::Vector4d x_star(0.0, 0.3, 1.0, 1.0);
  ExpectSolved(r, AdmmTight(), 0.5 * (x_star - a).squaredNorm());
  EXPECT_LT((r.x - x_star).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_LT((r.y - (a - x_star)).lpNorm<Eigen::Infinity>(), 1e-6);
}

// An LP (P = 0): min −x₁ − x₂ s.t. x₁ + 2x₂ ≤ 4, 3x₁ + x₂ ≤ 6, x ≥ 0. Vertex
// (8/5, 6/5), f* = −14/5, y = (2/5, 1/5) on the two general rows.
TEST(AdmmTest, LinearProgramVertex) {
  QpProblem p;
  p.P = QpMatrix(SparseMatrixd(2, 2));
  p.q = Eigen::Vector2d(-1.0, -1.0);
  Eigen::MatrixXd A(4, 2);
  A << 1, 2, 3, 1, 1, 0, 0, 1;
  p.A = QpMatrix(SparseMatrixd(A.sparseView()));
  p.l = Eigen::Vector4d(-kQpInfinity, -kQpInfinity, 0.0, 0.0);
  p.u = Eigen::Vector4d(4.0, 6.0, kQpInfinity, kQpInfinity);
  const QpResult r = AdmmSolver().Solve(p, AdmmTight());
  ExpectSolved(r, AdmmTight(), -14.0 / 5.0);
  EXPECT_NEAR(r.x(0), 1.6, 1e-6);
  EXPECT_NEAR(r.x(1), 1.2, 1e-6);
  EXPECT_NEAR(r.y(0), 0.4, 1e-6);
  EXPECT_NEAR(r.y(1), 0.2, 1e-6);
}

struct ManufacturedCase {
  int n, m_general, rank;
  unsigned seed;
  bool sparse;
};

class AdmmManufacturedTest : public ::testing::TestWithParam<ManufacturedCase> {};

TEST_P(AdmmManufacturedTest, MeetsToleranceAndObjective) {
  const ManufacturedCase c = GetParam();
  const AdmmManufactured mf =
      MakeAdmmManufactured(c.n, c.m_general, c.rank, c.seed, c.sparse);
  ASSERT_EQ(ValidateQpProblem(mf.problem), "");
  const QpSettings s = AdmmTight();
  AdmmSolver solver;
  const QpResult r = solver.Solve(mf.problem, s);
  ExpectSolved(r, s, mf.objective);
  if (c.rank == c.n) {  // P ≻ 0: the minimizer is unique.
    EXPECT_LT((r.x - mf.x).lpNorm<Eigen::Infinity>(), 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, AdmmManufacturedTest,
    ::testing::Values(ManufacturedCase{5, 3, 5, 1, false},
                      ManufacturedCase{5, 3, 5, 1, true},
                      ManufacturedCase{12, 8, 12, 2, true},
                      ManufacturedCase{12, 8, 4, 3, false},  // Singular P.
                      ManufacturedCase{30, 20, 30, 4, true},
                      ManufacturedCase{30, 10, 0, 5, true},  // An LP.
                      ManufacturedCase{40, 30, 20, 6, false}));

TEST(AdmmTest, DenseAndSparseStorageAgree) {
  const AdmmManufactured dense = MakeAdmmManufactured(10, 6, 10, 7, false);
  const AdmmManufactured sparse = MakeAdmmManufactured(10, 6, 10, 7, true);
  const QpResult rd = AdmmSolver().Solve(dense.problem, AdmmTight());
  const QpResult rs = AdmmSolver().Solve(sparse.problem, AdmmTight());
  ASSERT_EQ(rd.status, QpStatus::kSolved);
  ASSERT_EQ(rs.status, QpStatus::kSolved);
  EXPECT_LT((rd.x - rs.x).lpNorm<Eigen::Infinity>(), 1e-6);
}

// Degenerate constraints: a duplicated active row, a redundant equality (the sum of two
// others) and an active bound with zero multiplier. min ½‖x − (1, 1, 1)‖² s.t.
// x₁ + x₂ = 1 (twice), x₃ = 0.5, x₁ + x₂ + x₃ = 1.5 (redundant), x₁ ≤ 0.5 (weakly
// active: x₁ = 0.5 with zero multiplier). Solution x = (½, ½, ½), f* = 3/8.
TEST(AdmmTest, DegenerateConstraints) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3));
  p.q = -Eigen::Vector3d::Ones();
  p.r = 1.5;
  Eigen::MatrixXd A(5, 3);
  A << 1, 1, 0, 1, 1, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0;
  p.A = A;
  p.l = (Eigen::VectorXd(5) << 1.0, 1.0, 0.5, 1.5, -kQpInfinity).finished();
  p.u = (Eigen::VectorXd(5) << 1.0, 1.0, 0.5, 1.5, 0.5).finished();
  const QpSettings s = AdmmTight();
  const QpResult r = AdmmSolver().Solve(p, s);
  ExpectSolved(r, s, 0.375);
  EXPECT_LT((r.x - Eigen::Vector3d::Constant(0.5)).lpNorm<Eigen::Infinity>(), 1e-6);
}

// x₁ + x₂ ≥ 2 and x₁ + x₂ ≤ 1 cannot both hold.
TEST(AdmmTest, PrimalInfeasible) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::Vector2d(1.0, -1.0);
  Eigen::MatrixXd A(3, 2);
  A << 1, 1, 1, 1, 1, -1;
  p.A = A;
  p.l = Eigen::Vector3d(2.0, -kQpInfinity, -1.0);
  p.u = Eigen::Vector3d(kQpInfinity, 1.0, 1.0);
  const QpResult r = AdmmSolver().Solve(p, QpSettings{});
  EXPECT_EQ(r.status, QpStatus::kPrimalInfeasible);
}

// min −x₁ + x₂² s.t. x₁ ≥ 0, −1 ≤ x₂ ≤ 1: x₁ → ∞ decreases the cost without bound.
TEST(AdmmTest, DualInfeasible) {
  QpProblem p;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(2, 2);
  P(1, 1) = 2.0;
  p.P = QpMatrix(SparseMatrixd(P.sparseView()));
  p.q = Eigen::Vector2d(-1.0, 0.0);
  p.A = QpMatrix(
      SparseMatrixd(Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2)).sparseView()));
  p.l = Eigen::Vector2d(0.0, -1.0);
  p.u = Eigen::Vector2d(kQpInfinity, 1.0);
  const QpResult r = AdmmSolver().Solve(p, QpSettings{});
  EXPECT_EQ(r.status, QpStatus::kDualInfeasible);
}

TEST(AdmmTest, WarmStartedResolveTakesFewerIterations) {
  const AdmmManufactured mf = MakeAdmmManufactured(30, 20, 30, 11, true);
  QpSettings s;
  s.eps_abs = 1e-6;
  s.admm.polish = false;  // Count ADMM iterations alone.
  AdmmSolver warm;
  ASSERT_EQ(warm.Setup(mf.problem, s), QpStatus::kNotSolved);
  ASSERT_EQ(warm.Solve().status, QpStatus::kSolved);
  // A nearby problem, as from one MPC sample to the next.
  Eigen::VectorXd q = mf.problem.q;
  q *= 1.0 + 1e-3;
  warm.UpdateVectors(q, {}, {});
  const QpResult& rw = warm.Solve();
  ASSERT_EQ(rw.status, QpStatus::kSolved);

  QpSettings cold_settings = s;
  cold_settings.warm_start = false;
  QpProblem next = mf.problem;
  next.q = q;
  const QpResult rc = AdmmSolver().Solve(next, cold_settings);
  ASSERT_EQ(rc.status, QpStatus::kSolved);
  EXPECT_LT(rw.iterations, rc.iterations);
  EXPECT_LE(rw.primal_residual, s.eps_abs);
  EXPECT_LE(rw.dual_residual, s.eps_abs);

  // An explicit warm start from the solution converges at the first check.
  AdmmSolver explicit_warm;
  explicit_warm.Setup(next, cold_settings);
  explicit_warm.WarmStart(rw.x, rw.y);
  const QpResult& re = explicit_warm.Solve();
  EXPECT_EQ(re.status, QpStatus::kSolved);
  EXPECT_LT(re.iterations, rc.iterations);
}

TEST(AdmmTest, ResidualsWithinToleranceWithoutPolish) {
  const AdmmManufactured mf = MakeAdmmManufactured(20, 15, 10, 12, false);
  for (double eps : {1e-3, 1e-5, 1e-7}) {
    QpSettings s;
    s.eps_abs = eps;
    s.admm.polish = false;
    s.max_iterations = 50000;
    const QpResult r = AdmmSolver().Solve(mf.problem, s);
    EXPECT_EQ(r.status, QpStatus::kSolved) << eps;
    EXPECT_LE(r.primal_residual, eps);
    EXPECT_LE(r.dual_residual, eps);
  }
}

TEST(AdmmTest, UpdateMatricesSamePatternRefactorsNumerically) {
  const AdmmManufactured mf = MakeAdmmManufactured(15, 10, 15, 13, true);
  AdmmSolver solver;
  const QpSettings s = AdmmTight();
  solver.Setup(mf.problem, s);
  ASSERT_EQ(solver.Solve().status, QpStatus::kSolved);
  // Same pattern, new values: P ← 2P, A ← A with its values scaled per entry.
  SparseMatrixd P2 = mf.problem.P.sparse() * 2.0;
  SparseMatrixd A2 = mf.problem.A.sparse();
  for (int k = 0; k < A2.nonZeros(); ++k) A2.valuePtr()[k] *= 1.0 + 0.01 * (k % 5);
  solver.UpdateMatrices(P2, A2);
  const QpResult& r = solver.Solve();
  QpProblem fresh = mf.problem;
  fresh.P = P2;
  fresh.A = A2;
  const QpResult ref = AdmmSolver().Solve(fresh, s);
  ASSERT_EQ(ref.status, QpStatus::kSolved);
  ExpectSolved(r, s, ref.objective);

  // Dense storage whose new nonzeros leave the first pattern: a new Setup, same answer.
  AdmmManufactured md = MakeAdmmManufactured(6, 3, 6, 14, false);
  AdmmSolver dense;
  dense.Setup(md.problem, s);
  ASSERT_EQ(dense.Solve().status, QpStatus::kSolved);
  Eigen::MatrixXd A3 = md.problem.A.dense();
  A3(0, 0) += 0.3;
  A3(md.problem.m() - 1, 0) = 0.2;  // Was zero (identity row of x₆).
  dense.UpdateMatrices(QpMatrix(), A3);
  QpProblem fresh_dense = md.problem;
  fresh_dense.A = A3;
  const QpResult ref_dense = AdmmSolver().Solve(fresh_dense, s);
  const QpResult& rd = dense.Solve();
  ASSERT_EQ(ref_dense.status, QpStatus::kSolved);
  ExpectSolved(rd, s, ref_dense.objective);
}

TEST(AdmmTest, IterationAndTimeLimits) {
  const AdmmManufactured mf = MakeAdmmManufactured(30, 20, 10, 15, true);
  QpSettings s;
  s.max_iterations = 3;
  s.admm.polish = false;
  EXPECT_EQ(AdmmSolver().Solve(mf.problem, s).status, QpStatus::kMaxIterations);
  s.max_iterations = 100000;
  s.eps_abs = 1e-12;
  s.time_limit_s = 1e-9;
  const QpResult r = AdmmSolver().Solve(mf.problem, s);
  EXPECT_EQ(r.status, QpStatus::kTimeLimit);
  EXPECT_LT(r.iterations, 100000);
}

TEST(AdmmTest, RelaxedToleranceIsInaccurate) {
  // Stop just short of convergence: the residuals meet 10× but not 1× the tolerance.
  const AdmmManufactured mf = MakeAdmmManufactured(20, 15, 20, 16, true);
  QpSettings s;
  s.eps_abs = 1e-5;
  s.admm.polish = false;
  const QpResult full = AdmmSolver().Solve(mf.problem, s);
  ASSERT_EQ(full.status, QpStatus::kSolved);
  bool seen = false;
  for (int k = 5; k < full.iterations && !seen; k += 5) {
    s.max_iterations = k;
    const QpResult r = AdmmSolver().Solve(mf.problem, s);
    if (r.status == QpStatus::kSolvedInaccurate) {
      seen = true;
      EXPECT_LE(r.primal_residual, 10.0 * s.eps_abs);
      EXPECT_LE(r.dual_residual, 10.0 * s.eps_abs);
    } else {
      EXPECT_EQ(r.status, QpStatus::kMaxIterations);
    }
  }
  EXPECT_TRUE(seen);
}

TEST(AdmmTest, InvalidInputAndSettings) {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2));
  p.q = Eigen::Vector2d::Zero();
  p.A = Eigen::MatrixXd(Eigen::RowVector2d(1.0, 1.0));
  p.l = Eigen::VectorXd::Constant(1, 2.0);
  p.u = Eigen::VectorXd::Constant(1, 1.0);  // l > u.
  EXPECT_EQ(AdmmSolver().Solve(p, QpSettings{}).status, QpStatus::kInvalidInput);
  QpSettings bad;
  bad.admm.alpha = 2.0;
  p.u(0) = 3.0;
  EXPECT_THROW(AdmmSolver().Solve(p, bad), std::invalid_argument);
}

TEST(AdmmTest, NoConstraints) {
  // min ½xᵀPx + qᵀx with P ≻ 0 and m = 0: x = −P⁻¹q.
  QpProblem p;
  Eigen::Matrix2d P;
  P << 2, 1, 1, 3;
  p.P = Eigen::MatrixXd(P);
  p.q = Eigen::Vector2d(1.0, -1.0);
  p.A = Eigen::MatrixXd(0, 2);
  p.l = p.u = Eigen::VectorXd(0);
  const QpResult r = AdmmSolver().Solve(p, AdmmTight());
  const Eigen::Vector2d x_star = -P.inverse() * p.q;
  ExpectSolved(r, AdmmTight(), p.Objective(x_star));
}

// Seam fixes found while writing this backend (solvers/qp/qp_solver.cc, qp_problem.cc).
TEST(AdmmTest, SeamRejectsAChangedSparsePatternWithTheSameCount) {
  const AdmmManufactured mf = MakeAdmmManufactured(6, 3, 6, 18, true);
  AdmmSolver solver;
  solver.Setup(mf.problem, AdmmTight());
  SparseMatrixd a2 = mf.problem.A.sparse();
  // A with one entry moved to another row of the same column keeps nnz.
  SparseMatrixd a_moved = a2;
  int* inner = a_moved.innerIndexPtr();
  const int* outer = a_moved.outerIndexPtr();
  bool moved_one = false;
  for (int j = 0; j < a_moved.cols() && !moved_one; ++j) {
    for (int k = outer[j]; k < outer[j + 1]; ++k) {
      const bool gap_above = k == outer[j] ? inner[k] > 0 : inner[k] > inner[k - 1] + 1;
      if (gap_above) {
        --inner[k];
        moved_one = true;
        break;
      }
    }
  }
  ASSERT_TRUE(moved_one);
  EXPECT_THROW(solver.UpdateMatrices(QpMatrix(), a_moved), std::invalid_argument);
}

TEST(AdmmTest, SeamValidatesALargeDenseP) {
  // n > 2000 takes the sparse LDLᵀ branch of the convexity check, which read the empty
  // sparse storage of a dense matrix.
  QpProblem p;
  const int n = 2001;
  p.P = Eigen::MatrixXd(Eigen::MatrixXd::Identity(n, n));
  p.q = Eigen::VectorXd::Ones(n);
  p.A = Eigen::MatrixXd(0, n);
  p.l = p.u = Eigen::VectorXd(0);
  EXPECT_EQ(ValidateQpProblem(p), "");
  Eigen::MatrixXd indefinite = Eigen::MatrixXd::Identity(n, n);
  indefinite(5, 5) = -1.0;
  p.P = indefinite;
  EXPECT_NE(ValidateQpProblem(p).find("not convex"), std::string::npos);
}

TEST(AdmmTest, SeamSetsUpAfterARefusedSetupOnUpdateMatrices) {
  AdmmManufactured mf = MakeAdmmManufactured(5, 3, 5, 19, false);
  QpProblem bad = mf.problem;
  Eigen::MatrixXd asym = bad.P.dense();
  asym(0, 1) += 1.0;
  bad.P = asym;
  AdmmSolver solver;
  EXPECT_EQ(solver.Setup(bad, AdmmTight()), QpStatus::kInvalidInput);
  solver.UpdateMatrices(mf.problem.P, QpMatrix());
  ExpectSolved(solver.Solve(), AdmmTight(), mf.objective);
}

TEST(AdmmTest, SolveDoesNotAllocateAfterTheFirst) {
#if AMPC_ADMM_COUNT_MALLOC
  const AdmmManufactured mf = MakeAdmmManufactured(20, 15, 10, 17, true);
  ExposedAdmm solver;
  solver.Setup(mf.problem, QpSettings{});
  QpResult result;
  solver.DoSolve(&result);  // The first solve sizes the result.
  ASSERT_EQ(result.status, QpStatus::kSolved);
  Eigen::VectorXd q = mf.problem.q * 1.01;
  solver.UpdateVectors(q, {}, {});
  g_malloc_calls = 0;
  g_count_malloc = true;
  solver.DoSolve(&result);
  g_count_malloc = false;
  EXPECT_EQ(result.status, QpStatus::kSolved);
  EXPECT_EQ(g_malloc_calls, 0);
  // The counter does see allocations: a Setup allocates.
  g_malloc_calls = 0;
  g_count_malloc = true;
  solver.Setup(mf.problem, QpSettings{});
  g_count_malloc = false;
  EXPECT_GT(g_malloc_calls, 0);
#else
  GTEST_SKIP() << "malloc is owned by the sanitizer runtime";
#endif
}

}  // namespace
}  // namespace ampc
