// The ipopt QP backend beyond the shared suite: registry, multiplier sign, option
// mapping (limits, silence), updates, and invalid input at the seam.

#include "ampc/solvers/nlp/ipopt_solver.h"

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "ampc/solvers/qp/qp_solver.h"
#include "support/random_qp.h"

namespace ampc {
namespace {

// min ½(x₁² + x₂²) − x₁ − x₂ s.t. x₁ + x₂ ≤ 1, x₁ ≥ 0.7 (row 2 lower bound).
// By hand: without row 2, x = (½, ½); with x₁ ≥ 0.7 active: x = (0.7, 0.3),
// gradient (−0.3, −0.7) = −Aᵀy with y₁ = 0.7 (upper, > 0) and y₂ = −0.4 (lower, < 0).
QpProblem HandProblem() {
  QpProblem p;
  p.P = Eigen::MatrixXd(Eigen::Matrix2d::Identity());
  p.q = Eigen::Vector2d(-1.0, -1.0);
  Eigen::MatrixXd A(2, 2);
  A << 1.0, 1.0, 1.0, 0.0;
  p.A = A;
  p.l = Eigen::Vector2d(-kQpInfinity, 0.7);
  p.u = Eigen::Vector2d(1.0, std::numeric_limits<double>::infinity());
  return p;
}

TEST(IpoptSolverTest, RegistryCreatesIt) {
  std::unique_ptr<QpSolver> s = MakeQpSolver("ipopt");
  EXPECT_EQ(s->id(), "ipopt");
  bool listed = false;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.id == "ipopt") listed = info.available;
  }
  EXPECT_TRUE(listed);
}

TEST(IpoptSolverTest, HandSolvedProblemAndMultiplierSign) {
  QpSettings s;
  s.eps_abs = 1e-9;
  const QpResult r = MakeIpoptSolver()->Solve(HandProblem(), s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x(0), 0.7, 1e-7);
  EXPECT_NEAR(r.x(1), 0.3, 1e-7);
  EXPECT_NEAR(r.y(0), 0.7, 1e-7);
  EXPECT_NEAR(r.y(1), -0.4, 1e-7);
  EXPECT_NEAR(r.objective, 0.5 * (0.49 + 0.09) - 1.0, 1e-8);
  EXPECT_LE(r.dual_residual, 1e-8);
  EXPECT_GT(r.iterations, 0);
}

TEST(IpoptSolverTest, SilentUnlessVerbose) {
  ::testing::internal::CaptureStdout();
  QpSettings s;
  MakeIpoptSolver()->Solve(HandProblem(), s);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
  ::testing::internal::CaptureStdout();
  s.verbose = true;
  MakeIpoptSolver()->Solve(HandProblem(), s);
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_NE(out.find("iter"), std::string::npos);
  EXPECT_EQ(out.find("Ipopt is released"), std::string::npos);  // No banner.
}

TEST(IpoptSolverTest, IterationAndTimeLimits) {
  testing::RandomQpOptions o;
  o.n = 30;
  o.seed = 3;
  const QpProblem p = testing::MakeRandomQp(o).problem;
  QpSettings s;
  s.eps_abs = 1e-9;
  s.max_iterations = 2;
  const QpResult r = MakeIpoptSolver()->Solve(p, s);
  EXPECT_EQ(r.status, QpStatus::kMaxIterations);
  EXPECT_LE(r.iterations, 2);
  s.max_iterations = 1000;
  s.time_limit_s = 1e-9;
  EXPECT_EQ(MakeIpoptSolver()->Solve(p, s).status, QpStatus::kTimeLimit);
}

TEST(IpoptSolverTest, UpdatesChangeTheSolution) {
  std::unique_ptr<QpSolver> solver = MakeIpoptSolver();
  QpSettings s;
  s.eps_abs = 1e-9;
  ASSERT_EQ(solver->Setup(HandProblem(), s), QpStatus::kNotSolved);
  ASSERT_EQ(solver->Solve().status, QpStatus::kSolved);
  // Loosen row 2 to x₁ ≥ 0: now only x₁ + x₂ ≤ 1 binds, x = (½, ½), y₁ = ½.
  solver->UpdateVectors(Eigen::VectorXd(), Eigen::Vector2d(-kQpInfinity, 0.0),
                        Eigen::VectorXd());
  QpResult r = solver->Solve();
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x(0), 0.5, 1e-7);
  EXPECT_NEAR(r.y(0), 0.5, 1e-7);
  EXPECT_NEAR(r.y(1), 0.0, 1e-7);
  // P = 2I: the unconstrained minimiser x = (½, ½) lies on x₁ + x₂ = 1, so that row is
  // only weakly active (y₁ = 0).
  solver->UpdateMatrices(QpMatrix(Eigen::MatrixXd(2.0 * Eigen::Matrix2d::Identity())),
                         QpMatrix());
  // An interior point approaches a weakly active row like √μ: x and y to ~1e-5 only,
  // the objective (flat to first order there) to the tolerance.
  r = solver->Solve();
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x(0), 0.5, 1e-4);
  EXPECT_NEAR(r.x(1), 0.5, 1e-4);
  EXPECT_NEAR(r.y(0), 0.0, 1e-4);
  EXPECT_NEAR(r.objective, 2.0 * 0.25 - 1.0, 1e-9);
}

TEST(IpoptSolverTest, LargeDenseProblemPassesTheSeam) {
  // n > 2000 takes the seam's sparse convexity check, also for dense storage (this
  // used to read the empty sparse member). Diagonal P: x = −q ./ diag(P).
  const int n = 2001;
  QpProblem p;
  Eigen::VectorXd d = Eigen::VectorXd::LinSpaced(n, 1.0, 3.0);
  p.P = Eigen::MatrixXd(d.asDiagonal());
  p.q = Eigen::VectorXd::LinSpaced(n, -1.0, 1.0);
  p.A = Eigen::MatrixXd(0, n);
  p.l.resize(0);
  p.u.resize(0);
  QpSettings s;
  s.eps_abs = 1e-9;
  const QpResult r = MakeIpoptSolver()->Solve(p, s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  const Eigen::VectorXd x = -p.q.cwiseQuotient(d);
  EXPECT_LE((r.x - x).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(IpoptSolverTest, InvalidInputIsRejectedAtTheSeam) {
  QpProblem p = HandProblem();
  p.l(1) = 2.0;  // l > u at row 1.
  p.u(1) = 1.0;
  const QpResult r = MakeIpoptSolver()->Solve(p, QpSettings());
  EXPECT_EQ(r.status, QpStatus::kInvalidInput);
  EXPECT_NE(r.message.find("l > u"), std::string::npos);
  QpSettings bad;
  bad.eps_abs = -1.0;
  EXPECT_THROW(MakeIpoptSolver()->Solve(HandProblem(), bad), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
