// The NLP seam and its Ipopt backend on classic problems with published optima.

#include "ampc/solvers/nlp/nlp_solver.h"

#include <cmath>
#include <limits>
#include <memory>

#include <gtest/gtest.h>

#include "ampc/solvers/nlp/nlp_problem.h"

namespace ampc {
namespace {

constexpr double kNoBound = std::numeric_limits<double>::infinity();

// Rosenbrock's function f = 100(x₂ − x₁²)² + (1 − x₁)², minimum 0 at (1, 1), from the
// classic start (−1.2, 1).
class Rosenbrock : public NlpProblem {
 public:
  explicit Rosenbrock(bool hessian) : hessian_(hessian) {}
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 0; }
  void Bounds(Eigen::Ref<Eigen::VectorXd> xl, Eigen::Ref<Eigen::VectorXd> xu,
              Eigen::Ref<Eigen::VectorXd>, Eigen::Ref<Eigen::VectorXd>) const override {
    xl.setConstant(-kNoBound);
    xu.setConstant(kNoBound);
  }
  Eigen::VectorXd InitialGuess() const override { return Eigen::Vector2d(-1.2, 1.0); }
  double Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return 100.0 * std::pow(x(1) - x(0) * x(0), 2) + std::pow(1.0 - x(0), 2);
  }
  void Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> g) const override {
    g(0) = -400.0 * x(0) * (x(1) - x(0) * x(0)) - 2.0 * (1.0 - x(0));
    g(1) = 200.0 * (x(1) - x(0) * x(0));
  }
  void Constraints(const Eigen::Ref<const Eigen::VectorXd>&,
                   Eigen::Ref<Eigen::VectorXd>) const override {}
  NlpSparsity JacobianStructure() const override { return {}; }
  void JacobianValues(const Eigen::Ref<const Eigen::VectorXd>&,
                      Eigen::Ref<Eigen::VectorXd>) const override {}
  bool HasHessian() const override { return hessian_; }
  NlpSparsity HessianStructure() const override { return {{0, 1, 1}, {0, 0, 1}}; }
  void HessianValues(const Eigen::Ref<const Eigen::VectorXd>& x, double sigma,
                     const Eigen::Ref<const Eigen::VectorXd>&,
                     Eigen::Ref<Eigen::VectorXd> v) const override {
    v(0) = sigma * (1200.0 * x(0) * x(0) - 400.0 * x(1) + 2.0);
    v(1) = sigma * (-400.0 * x(0));
    v(2) = sigma * 200.0;
  }

 private:
  bool hessian_;
};

// Hock & Schittkowski problem 71, the example shipped with Ipopt:
// min x₁x₄(x₁ + x₂ + x₃) + x₃ s.t. x₁x₂x₃x₄ ≥ 25, Σxᵢ² = 40, 1 ≤ x ≤ 5, start
// (1, 5, 5, 1). Optimum f* = 17.0140173 at x* = (1, 4.74299963, 3.82114998,
// 1.37940829) with multipliers λ = (−0.552294, 0.161469) and z_L₁ = 1.087871
// (Ipopt's hs071 example output, in Ipopt's sign convention ∇f + Jᵀλ − z_L + z_U = 0).
class Hs071 : public NlpProblem {
 public:
  int num_variables() const override { return 4; }
  int num_constraints() const override { return 2; }
  void Bounds(Eigen::Ref<Eigen::VectorXd> xl, Eigen::Ref<Eigen::VectorXd> xu,
              Eigen::Ref<Eigen::VectorXd> gl,
              Eigen::Ref<Eigen::VectorXd> gu) const override {
    xl.setConstant(1.0);
    xu.setConstant(5.0);
    gl << 25.0, 40.0;
    gu << kQpInfinity, 40.0;
  }
  Eigen::VectorXd InitialGuess() const override {
    return Eigen::Vector4d(1.0, 5.0, 5.0, 1.0);
  }
  double Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return x(0) * x(3) * (x(0) + x(1) + x(2)) + x(2);
  }
  void Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> g) const override {
    g(0) = x(3) * (2.0 * x(0) + x(1) + x(2));
    g(1) = x(0) * x(3);
    g(2) = x(0) * x(3) + 1.0;
    g(3) = x(0) * (x(0) + x(1) + x(2));
  }
  void Constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::VectorXd> g) const override {
    g(0) = x(0) * x(1) * x(2) * x(3);
    g(1) = x.squaredNorm();
  }
  NlpSparsity JacobianStructure() const override {
    return {{0, 0, 0, 0, 1, 1, 1, 1}, {0, 1, 2, 3, 0, 1, 2, 3}};
  }
  void JacobianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> v) const override {
    v << x(1) * x(2) * x(3), x(0) * x(2) * x(3), x(0) * x(1) * x(3), x(0) * x(1) * x(2),
        2.0 * x(0), 2.0 * x(1), 2.0 * x(2), 2.0 * x(3);
  }
  bool HasHessian() const override { return true; }
  NlpSparsity HessianStructure() const override {
    NlpSparsity s;
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j <= i; ++j) {
        s.rows.push_back(i);
        s.cols.push_back(j);
      }
    }
    return s;
  }
  void HessianValues(const Eigen::Ref<const Eigen::VectorXd>& x, double sigma,
                     const Eigen::Ref<const Eigen::VectorXd>& l,
                     Eigen::Ref<Eigen::VectorXd> v) const override {
    // Order (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
    v << sigma * 2.0 * x(3) + 2.0 * l(1),                         //
        sigma * x(3) + l(0) * x(2) * x(3),                        //
        2.0 * l(1),                                               //
        sigma * x(3) + l(0) * x(1) * x(3),                        //
        l(0) * x(0) * x(3),                                       //
        2.0 * l(1),                                               //
        sigma * (2.0 * x(0) + x(1) + x(2)) + l(0) * x(1) * x(2),  //
        sigma * x(0) + l(0) * x(0) * x(2),                        //
        sigma * x(0) + l(0) * x(0) * x(1),                        //
        2.0 * l(1);
  }
};

// x₁² + x₂² ≤ 1 and x₁ + x₂ ≥ 3 cannot both hold (the disc reaches x₁ + x₂ = √2).
class InfeasibleNlp : public NlpProblem {
 public:
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 2; }
  void Bounds(Eigen::Ref<Eigen::VectorXd> xl, Eigen::Ref<Eigen::VectorXd> xu,
              Eigen::Ref<Eigen::VectorXd> gl,
              Eigen::Ref<Eigen::VectorXd> gu) const override {
    xl.setConstant(-kNoBound);
    xu.setConstant(kNoBound);
    gl << -kNoBound, 3.0;
    gu << 1.0, kNoBound;
  }
  Eigen::VectorXd InitialGuess() const override { return Eigen::Vector2d(0.1, 0.2); }
  double Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return (x - Eigen::Vector2d(2.0, -1.0)).squaredNorm();
  }
  void Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                Eigen::Ref<Eigen::VectorXd> g) const override {
    g = 2.0 * (x - Eigen::Vector2d(2.0, -1.0));
  }
  void Constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::VectorXd> g) const override {
    g << x.squaredNorm(), x.sum();
  }
  NlpSparsity JacobianStructure() const override { return {{0, 0, 1, 1}, {0, 1, 0, 1}}; }
  void JacobianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                      Eigen::Ref<Eigen::VectorXd> v) const override {
    v << 2.0 * x(0), 2.0 * x(1), 1.0, 1.0;
  }
};

// A problem whose Jacobian structure points outside the matrix.
class BadStructure : public InfeasibleNlp {
 public:
  NlpSparsity JacobianStructure() const override { return {{0, 2}, {0, 0}}; }
};

TEST(NlpSolverTest, RosenbrockWithExactHessian) {
  NlpSettings s;
  s.tolerance = 1e-10;
  const NlpResult r = MakeIpoptNlpSolver()->Solve(Rosenbrock(true), s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x(0), 1.0, 1e-6);
  EXPECT_NEAR(r.x(1), 1.0, 1e-6);
  EXPECT_LE(r.objective, 1e-12);
  EXPECT_GT(r.iterations, 5);  // From (−1.2, 1) Newton needs the curved valley.
  EXPECT_GE(r.solve_time_s, 0.0);
}

TEST(NlpSolverTest, RosenbrockWithQuasiNewton) {
  NlpSettings s;
  s.tolerance = 1e-9;
  const NlpResult exact = MakeIpoptNlpSolver()->Solve(Rosenbrock(true), s);
  s.quasi_newton = true;
  const NlpResult r = MakeIpoptNlpSolver()->Solve(Rosenbrock(true), s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.x(0), 1.0, 1e-4);
  EXPECT_NEAR(r.x(1), 1.0, 1e-4);
  // Without a Hessian at all, the same.
  const NlpResult none = MakeIpoptNlpSolver()->Solve(Rosenbrock(false), s);
  ASSERT_EQ(none.status, QpStatus::kSolved) << none.message;
  EXPECT_NEAR(none.x(0), 1.0, 1e-4);
  // L-BFGS needs more iterations than Newton here.
  EXPECT_GT(r.iterations, exact.iterations);
}

TEST(NlpSolverTest, Hs071MatchesThePublishedOptimum) {
  const Hs071 problem;
  NlpSettings s;
  const NlpResult r = MakeIpoptNlpSolver()->Solve(problem, s);
  ASSERT_EQ(r.status, QpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.objective, 17.0140173, 1e-6);
  const Eigen::Vector4d x_star(1.0, 4.74299963, 3.82114998, 1.37940829);
  EXPECT_LE((r.x - x_star).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(r.lambda(0), -0.552294, 1e-5);
  EXPECT_NEAR(r.lambda(1), 0.161469, 1e-5);
  EXPECT_NEAR(r.z(0), -1.087871, 1e-5);  // z = z_U − z_L, x₁ at its lower bound.
  EXPECT_LE(r.constraint_violation, 1e-8);
  // Stationarity in the documented sign convention: ∇f + Jᵀλ + z = 0.
  Eigen::VectorXd grad(4), jv(8);
  problem.Gradient(r.x, grad);
  problem.JacobianValues(r.x, jv);
  const NlpSparsity js = problem.JacobianStructure();
  Eigen::VectorXd stat = grad + r.z;
  for (int k = 0; k < js.nonzeros(); ++k)
    stat(js.cols[k]) += jv(k) * r.lambda(js.rows[k]);
  EXPECT_LE(stat.lpNorm<Eigen::Infinity>(), 1e-7);
  // The quasi-Newton path reaches the same optimum.
  s.quasi_newton = true;
  const NlpResult q = MakeIpoptNlpSolver()->Solve(problem, s);
  ASSERT_EQ(q.status, QpStatus::kSolved) << q.message;
  EXPECT_NEAR(q.objective, 17.0140173, 1e-6);
}

// One solver object, solved again and again (its IpoptApplication reused): the same
// answer every time; warm-started from the optimum (primal and dual) it converges in a
// few iterations where the cold start needs many, to the same point.
TEST(NlpSolverTest, APersistentSolverReSolvesAndWarmStarts) {
  const Hs071 problem;
  const NlpSettings s;
  std::unique_ptr<NlpSolver> solver = MakeIpoptNlpSolver();
  const NlpResult cold = solver->Solve(problem, s);
  ASSERT_EQ(cold.status, QpStatus::kSolved) << cold.message;
  const NlpResult again = solver->Solve(problem, s);
  ASSERT_EQ(again.status, QpStatus::kSolved);
  EXPECT_EQ(again.x, cold.x);
  EXPECT_EQ(again.iterations, cold.iterations);

  NlpWarmStart warm{cold.x, cold.lambda, cold.z};
  const NlpResult hot = solver->Solve(problem, s, warm);
  ASSERT_EQ(hot.status, QpStatus::kSolved) << hot.message;
  EXPECT_LE((hot.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(hot.objective, cold.objective, 1e-7);
  EXPECT_LE(hot.iterations, 3);
  EXPECT_GE(cold.iterations, 6);
  // A perturbed warm start (as a shifted MPC plan is) still lands on the optimum.
  warm.x += Eigen::Vector4d(0.01, -0.02, 0.01, 0.02);
  const NlpResult near = solver->Solve(problem, s, warm);
  ASSERT_EQ(near.status, QpStatus::kSolved) << near.message;
  EXPECT_LE((near.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-6);
  // After warm solves, a cold solve is the cold solve again (options reset).
  const NlpResult cold2 = solver->Solve(problem, s);
  EXPECT_EQ(cold2.iterations, cold.iterations);
  EXPECT_EQ(cold2.x, cold.x);
}

// The warm start's initial barrier parameter is a setting: from a slightly perturbed
// optimum, a smaller one reaches the same point in no more iterations.
TEST(NlpSolverTest, TheWarmStartBarrierIsASetting) {
  const Hs071 problem;
  NlpSettings s;
  std::unique_ptr<NlpSolver> solver = MakeIpoptNlpSolver();
  const NlpResult cold = solver->Solve(problem, s);
  ASSERT_EQ(cold.status, QpStatus::kSolved) << cold.message;
  NlpWarmStart warm{cold.x, cold.lambda, cold.z};
  warm.x += Eigen::Vector4d(0.01, -0.02, 0.01, 0.02);
  s.warm_start_mu_init = 1e-1;
  const NlpResult large = solver->Solve(problem, s, warm);
  s.warm_start_mu_init = 1e-6;
  const NlpResult small = solver->Solve(problem, s, warm);
  ASSERT_EQ(large.status, QpStatus::kSolved) << large.message;
  ASSERT_EQ(small.status, QpStatus::kSolved) << small.message;
  EXPECT_LE((small.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LE((large.x - cold.x).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LT(small.iterations, large.iterations);
}

TEST(NlpSolverTest, AWarmStartOfTheWrongSizeIsInvalidInput) {
  const Hs071 problem;
  NlpWarmStart warm{Eigen::VectorXd::Ones(4), Eigen::VectorXd::Zero(3),
                    Eigen::VectorXd::Zero(4)};
  NlpResult r = MakeIpoptNlpSolver()->Solve(problem, NlpSettings(), warm);
  EXPECT_EQ(r.status, QpStatus::kInvalidInput);
  EXPECT_NE(r.message.find("lambda has size 3, expected 2"), std::string::npos)
      << r.message;
  warm.lambda = Eigen::VectorXd::Zero(2);
  warm.x(1) = std::numeric_limits<double>::quiet_NaN();
  r = MakeIpoptNlpSolver()->Solve(problem, NlpSettings(), warm);
  EXPECT_EQ(r.status, QpStatus::kInvalidInput);
  EXPECT_NE(r.message.find("x has a NaN"), std::string::npos) << r.message;
}

TEST(NlpSolverTest, InfeasibleProblemIsReported) {
  const NlpResult r = MakeIpoptNlpSolver()->Solve(InfeasibleNlp(), NlpSettings());
  EXPECT_EQ(r.status, QpStatus::kPrimalInfeasible) << r.message;
  EXPECT_GT(r.constraint_violation, 0.1);
}

TEST(NlpSolverTest, LimitsAreReported) {
  NlpSettings s;
  s.max_iterations = 3;
  EXPECT_EQ(MakeIpoptNlpSolver()->Solve(Rosenbrock(true), s).status,
            QpStatus::kMaxIterations);
  s.max_iterations = 1000;
  s.time_limit_s = 1e-9;
  EXPECT_EQ(MakeIpoptNlpSolver()->Solve(Rosenbrock(true), s).status,
            QpStatus::kTimeLimit);
}

TEST(NlpSolverTest, InvalidProblemAndSettings) {
  const NlpResult r = MakeIpoptNlpSolver()->Solve(BadStructure(), NlpSettings());
  EXPECT_EQ(r.status, QpStatus::kInvalidInput);
  EXPECT_NE(r.message.find("outside the 2×2"), std::string::npos) << r.message;
  NlpSettings bad;
  bad.tolerance = 0.0;
  EXPECT_THROW(MakeIpoptNlpSolver()->Solve(Rosenbrock(true), bad), std::invalid_argument);
  bad = NlpSettings();
  bad.max_iterations = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
  bad = NlpSettings();
  bad.warm_start_mu_init = 0.0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
