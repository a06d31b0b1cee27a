#include "ampc/solvers/qp/stage_qp.h"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {
namespace {

// A random stage QP with convex stage costs, sizes varying by stage, bounds on some
// stages and general rows on others.
StageQp RandomStageQp(int horizon, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  const auto rnd = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = d(gen);
    return m;
  };
  StageQp qp;
  qp.stages.resize(horizon + 1);
  std::vector<int> nx(horizon + 1), nu(horizon + 1);
  for (int k = 0; k <= horizon; ++k) {
    nx[k] = 2 + (k % 2);
    nu[k] = k == horizon ? 0 : 1 + (k % 3 == 1);
  }
  for (int k = 0; k <= horizon; ++k) {
    StageQpStage& s = qp.stages[k];
    const Eigen::MatrixXd L = rnd(nx[k] + nu[k], nx[k] + nu[k]);
    const Eigen::MatrixXd H =
        L * L.transpose() + 0.1 * Eigen::MatrixXd::Identity(nx[k] + nu[k], nx[k] + nu[k]);
    s.Q = H.topLeftCorner(nx[k], nx[k]);
    s.S = H.bottomLeftCorner(nu[k], nx[k]);
    s.R = H.bottomRightCorner(nu[k], nu[k]);
    s.q = rnd(nx[k], 1);
    s.r = rnd(nu[k], 1);
    if (k < horizon) {
      s.A = rnd(nx[k + 1], nx[k]);
      s.B = rnd(nx[k + 1], nu[k]);
      s.b = rnd(nx[k + 1], 1);
    }
    if (k % 2 == 0) {
      s.u_min = -Eigen::VectorXd::Ones(nu[k]);
      s.u_max = Eigen::VectorXd::Ones(nu[k]);
    }
    if (k % 3 == 0) {
      s.x_min = -2.0 * Eigen::VectorXd::Ones(nx[k]);
      s.x_max = Eigen::VectorXd::Constant(nx[k], kQpInfinity);
    }
    const int ng = k % 2 == 1 ? 1 : 0;
    s.C = rnd(ng, nx[k]);
    s.D = rnd(ng, nu[k]);
    s.g_min = Eigen::VectorXd::Constant(ng, -0.5);
    s.g_max = Eigen::VectorXd::Constant(ng, 0.5);
  }
  qp.x0 = rnd(nx[0], 1);
  qp.c = 0.25;
  return qp;
}

// The stage cost of (x_0, u) with the states simulated from the dynamics.
double StageCost(const StageQp& qp, const std::vector<Eigen::VectorXd>& u,
                 std::vector<Eigen::VectorXd>* x) {
  x->assign(1, qp.x0);
  double cost = qp.c;
  for (int k = 0; k <= qp.horizon(); ++k) {
    const StageQpStage& s = qp.stages[k];
    const Eigen::VectorXd& xk = (*x)[k];
    const Eigen::VectorXd uk = k < qp.horizon() ? u[k] : Eigen::VectorXd();
    cost += 0.5 * xk.dot(s.Q * xk) + s.q.dot(xk);
    if (k < qp.horizon()) {
      cost += 0.5 * uk.dot(s.R * uk) + uk.dot(s.S * xk) + s.r.dot(uk);
      x->push_back(s.A * xk + s.B * uk + s.b);
    }
  }
  return cost;
}

TEST(StageQpTest, FlattenedObjectiveAndRowsAreThoseOfTheStages) {
  const StageQp sqp = RandomStageQp(5, 3);
  const QpProblem qp = sqp.ToQpProblem();
  ASSERT_TRUE(qp.stages);
  EXPECT_EQ(ValidateQpData(qp), "");
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  std::vector<Eigen::VectorXd> u;
  for (int k = 0; k < sqp.horizon(); ++k) {
    u.push_back(Eigen::VectorXd::NullaryExpr(sqp.stages[k].nu(), [&] { return d(gen); }));
  }
  std::vector<Eigen::VectorXd> x;
  const double cost = StageCost(sqp, u, &x);
  const QpStageStructure& st = *qp.stages;
  Eigen::VectorXd z(qp.n());
  for (int k = 0; k <= sqp.horizon(); ++k) {
    z.segment(st.x_offset[k], st.nx[k]) = x[k].head(st.nx[k]);
    if (k < sqp.horizon()) z.segment(st.u_offset[k], st.nu[k]) = u[k];
  }
  EXPECT_NEAR(qp.Objective(z), cost, 1e-12 * std::max(1.0, std::abs(cost)));

  Eigen::VectorXd az = Eigen::VectorXd::Zero(qp.m());
  qp.A.MultiplyAdd(z, 1.0, &az);
  for (int k = 0; k < sqp.horizon(); ++k) {  // the dynamics hold exactly
    const int nx1 = st.nx[k + 1];
    EXPECT_LT(
        (az.segment(st.dynamics_row[k], nx1) - qp.l.segment(st.dynamics_row[k], nx1))
            .cwiseAbs()
            .maxCoeff(),
        1e-12);
    EXPECT_EQ(qp.l.segment(st.dynamics_row[k], nx1),
              qp.u.segment(st.dynamics_row[k], nx1));
  }
  for (int k = 0; k <= sqp.horizon();
       ++k) {  // general rows read C x + D u (shifted at 0)
    const StageQpStage& s = sqp.stages[k];
    for (int r = 0; r < s.ng(); ++r) {
      const double g =
          s.C.row(r).dot(x[k]) + (k < sqp.horizon() ? s.D.row(r).dot(u[k]) : 0.0);
      const double shift = k == 0 ? s.C.row(r).dot(sqp.x0) : 0.0;
      EXPECT_NEAR(az(st.general_row[k] + r), g - shift, 1e-12);
      EXPECT_DOUBLE_EQ(qp.l(st.general_row[k] + r), s.g_min(r) - shift);
    }
  }
  std::vector<Eigen::VectorXd> xs, us;
  sqp.SplitSolution(qp, z, &xs, &us);
  ASSERT_EQ(xs.size(), x.size());
  for (size_t k = 0; k < x.size(); ++k) EXPECT_EQ(xs[k], x[k]);
  for (size_t k = 0; k < u.size(); ++k) EXPECT_EQ(us[k], u[k]);
}

TEST(StageQpTest, WriteValuesEqualsAFreshFlattening) {
  StageQp sqp = RandomStageQp(4, 11);
  QpProblem qp = sqp.ToQpProblem();
  EXPECT_FALSE(sqp.WriteValues(&qp));  // same data: no matrix value changed

  StageQp other = RandomStageQp(4, 12);  // same sizes, other values
  EXPECT_TRUE(other.WriteValues(&qp));
  const QpProblem fresh = other.ToQpProblem();
  EXPECT_EQ(qp.P.ToDense(), fresh.P.ToDense());
  EXPECT_EQ(qp.A.ToDense(), fresh.A.ToDense());
  EXPECT_EQ(qp.q, fresh.q);
  EXPECT_EQ(qp.l, fresh.l);
  EXPECT_EQ(qp.u, fresh.u);
  EXPECT_EQ(qp.r, fresh.r);
  EXPECT_EQ(qp.P.sparse().nonZeros(), fresh.P.sparse().nonZeros());

  other.x0.setZero();  // vectors only: the matrices are unchanged
  EXPECT_FALSE(other.WriteValues(&qp));
  EXPECT_EQ(qp.l, other.ToQpProblem().l);
}

TEST(StageQpTest, BadSizesAreNamed) {
  StageQp sqp = RandomStageQp(3, 5);
  sqp.stages[2].B.resize(1, 1);
  try {
    (void)sqp.ToQpProblem();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stage 2: B"), std::string::npos) << e.what();
  }
  StageQp sqp2 = RandomStageQp(3, 5);
  QpProblem qp = sqp2.ToQpProblem();
  sqp2.stages[1].R.resize(3, 3);
  sqp2.stages[1].r.resize(3);
  EXPECT_THROW(sqp2.WriteValues(&qp), std::invalid_argument);
}

TEST(StageQpTest, EveryBackendSolvesTheFlattenedQpAlike) {
  const QpProblem qp = RandomStageQp(6, 21).ToQpProblem();
  Eigen::VectorXd reference;
  for (const std::string id : {"active_set", "ipopt", "ipm"}) {
    auto solver = MakeQpSolver(id);
    const QpResult result = solver->Solve(qp, QpSettings::HighAccuracy());
    ASSERT_EQ(result.status, QpStatus::kSolved) << id << ": " << result.message;
    if (reference.size() == 0) {
      reference = result.x;
    } else {
      EXPECT_LT((result.x - reference).cwiseAbs().maxCoeff(), 1e-5) << id;
    }
  }
}

}  // namespace
}  // namespace ampc
