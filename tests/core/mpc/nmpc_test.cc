// The multiple-shooting NMPC (core/mpc/nmpc.h), its AD dynamics and the EKF: derivatives
// against central finite differences, solutions by their KKT conditions, the fallback
// path, and the real-time iteration against the converged solution.

#include "ampc/core/mpc/nmpc.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "ampc/core/estimation/extended_kalman_filter.h"
#include "ampc/core/mpc/shooting_dynamics.h"
#include "support/nmpc_cart_pole.h"

namespace ampc {
namespace {

using CartPole = testing::NmpcCartPole;
using CartPoleDynamics = testing::NmpcCartPoleDynamics;

Eigen::VectorXd Params(double d = 0.0) { return testing::NmpcCartPoleParams(d); }

// The support header's settings, solved tightly.
NmpcSettings Settings(int horizon = 15) {
  NmpcSettings s = testing::NmpcCartPoleSettings(horizon);
  s.nlp.tolerance = 1e-9;
  s.nlp.constraint_tolerance = 1e-10;
  return s;
}

TEST(NmpcDynamicsTest, AutoDiffJacobianAndHessianMatchFiniteDifferences) {
  const CartPoleDynamics f(CartPole{}, 0.05, 2);
  const Eigen::Vector4d s(0.1, 0.4, -0.3, 0.8);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(1, 1.7);
  const Eigen::VectorXd p = Params(0.2);
  Eigen::VectorXd next;
  Eigen::MatrixXd jac;
  f.Evaluate(s, u, p, &next, &jac);
  Eigen::VectorXd plain;
  f.Evaluate(s, u, p, &plain, nullptr);
  EXPECT_LT((next - plain).norm(), 1e-14);
  const double h = 1e-6;
  Eigen::Matrix<double, 5, 1> z;
  z << s, u;
  const Eigen::Vector4d lambda(0.3, -1.2, 0.7, 2.0);
  Eigen::MatrixXd hess;
  f.WeightedHessian(s, u, p, lambda, &hess);
  for (int c = 0; c < 5; ++c) {
    Eigen::Matrix<double, 5, 1> zp = z, zm = z;
    zp(c) += h;
    zm(c) -= h;
    Eigen::VectorXd fp, fm;
    Eigen::MatrixXd jp, jm;
    f.Evaluate(zp.head(4), zp.tail(1), p, &fp, &jp);
    f.Evaluate(zm.head(4), zm.tail(1), p, &fm, &jm);
    const Eigen::VectorXd column = (fp - fm) / (2 * h);
    EXPECT_LT((jac.col(c) - column).lpNorm<Eigen::Infinity>(), 1e-7) << "column " << c;
    // Column c of ∇²(λᵀF) is the derivative of λᵀ∂F/∂z along z_c.
    const Eigen::VectorXd hcol = ((jp - jm).transpose() * lambda) / (2 * h);
    EXPECT_LT((hess.col(c) - hcol).lpNorm<Eigen::Infinity>(), 1e-6) << "column " << c;
  }
  EXPECT_LT((hess - hess.transpose()).norm(), 1e-12);
  EXPECT_GT(hess.norm(), 1e-2);  // the test has curvature to check
}

// The NLP's gradient, Jacobian and Lagrangian Hessian (all from its sparse callbacks)
// against central differences of its objective and constraints at a random point.
TEST(NmpcProblemTest, DerivativesMatchFiniteDifferences) {
  const CartPoleDynamics f(CartPole{}, 0.05, 1);
  MultipleShootingNlp nlp(f, Settings(6));
  nlp.SetData(Eigen::Vector4d(0.0, 0.2, 0.0, -0.1), Eigen::Vector4d(0.5, 0.0, 0.0, 0.0),
              Eigen::VectorXd::Constant(1, 0.5), Params(0.1));
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  ASSERT_EQ(n, 6 * 6 + 5);
  ASSERT_EQ(m, 4 + 6 * 4 + 2 * 7);
  std::srand(7);
  const Eigen::VectorXd x = 0.5 * Eigen::VectorXd::Random(n);
  const Eigen::VectorXd lambda = Eigen::VectorXd::Random(m);
  const double sigma = 0.7;
  Eigen::VectorXd grad(n);
  nlp.Gradient(x, grad);
  const NlpSparsity js = nlp.JacobianStructure();
  Eigen::VectorXd jv(js.nonzeros());
  nlp.JacobianValues(x, jv);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  for (int i = 0; i < js.nonzeros(); ++i) J(js.rows[i], js.cols[i]) += jv(i);
  const NlpSparsity hs = nlp.HessianStructure();
  Eigen::VectorXd hv(hs.nonzeros());
  nlp.HessianValues(x, sigma, lambda, hv);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < hs.nonzeros(); ++i) {
    ASSERT_GE(hs.rows[i], hs.cols[i]);
    H(hs.rows[i], hs.cols[i]) += hv(i);
    if (hs.rows[i] != hs.cols[i]) H(hs.cols[i], hs.rows[i]) += hv(i);
  }
  const auto lagrangian_gradient = [&](const Eigen::VectorXd& w) {
    Eigen::VectorXd gf(n), jw(js.nonzeros());
    nlp.Gradient(w, gf);
    nlp.JacobianValues(w, jw);
    Eigen::MatrixXd Jw = Eigen::MatrixXd::Zero(m, n);
    for (int i = 0; i < js.nonzeros(); ++i) Jw(js.rows[i], js.cols[i]) += jw(i);
    return Eigen::VectorXd(sigma * gf + Jw.transpose() * lambda);
  };
  const double h = 1e-6;
  double worst_grad = 0, worst_jac = 0, worst_hess = 0;
  for (int c = 0; c < n; ++c) {
    Eigen::VectorXd xp = x, xm = x;
    xp(c) += h;
    xm(c) -= h;
    worst_grad =
        std::max(worst_grad,
                 std::abs((nlp.Objective(xp) - nlp.Objective(xm)) / (2 * h) - grad(c)));
    Eigen::VectorXd gp(m), gm(m);
    nlp.Constraints(xp, gp);
    nlp.Constraints(xm, gm);
    worst_jac =
        std::max(worst_jac, ((gp - gm) / (2 * h) - J.col(c)).lpNorm<Eigen::Infinity>());
    worst_hess = std::max(
        worst_hess,
        ((lagrangian_gradient(xp) - lagrangian_gradient(xm)) / (2 * h) - H.col(c))
            .lpNorm<Eigen::Infinity>());
  }
  EXPECT_LT(worst_grad, 1e-6);
  EXPECT_LT(worst_jac, 1e-7);
  EXPECT_LT(worst_hess, 1e-5);
  EXPECT_GT(H.norm(), 1.0);
}

// Ipopt's solution satisfies the KKT conditions of the NLP (by the problem's own
// callbacks), the torque bound holds, and the dynamics are met.
TEST(NonlinearMpcTest, IpoptSolutionSatisfiesKktAndBounds) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.05, 1);
  NmpcSettings settings = Settings(20);
  settings.u_min(0) = -4.0;
  settings.u_max(0) = 4.0;
  NonlinearMpc mpc(f, settings, 0.05);
  const Eigen::Vector4d s0(0.0, 0.35, 0.0, 0.0);  // beyond the soft bound: slack used
  const NmpcStepReport& r =
      mpc.Step(s0, Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), Params());
  ASSERT_EQ(r.status, QpStatus::kSolved);
  EXPECT_EQ(r.fallback, MpcFallback::kNone);
  EXPECT_GT(r.slack, 1e-3);
  const MultipleShootingNlp& nlp = mpc.problem();
  const Eigen::VectorXd& w = mpc.plan();
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  Eigen::VectorXd g(m), xl(n), xu(n), gl(m), gu(m);
  nlp.Constraints(w, g);
  nlp.Bounds(xl, xu, gl, gu);
  for (int i = 0; i < m; ++i) {
    if (std::isfinite(gl(i))) {
      EXPECT_GE(g(i), gl(i) - 1e-8) << "row " << i;
    }
    if (std::isfinite(gu(i))) {
      EXPECT_LE(g(i), gu(i) + 1e-8) << "row " << i;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(xl(i))) {
      EXPECT_GE(w(i), xl(i) - 1e-9);
    }
    if (std::isfinite(xu(i))) {
      EXPECT_LE(w(i), xu(i) + 1e-9);
    }
  }
  EXPECT_NEAR(std::abs(r.u(0)), 4.0, 1e-6);  // a large tilt: full torque first
  // A cold Ipopt solve of the same problem from scratch finds the same move.
  std::unique_ptr<NlpSolver> solver = MakeIpoptNlpSolver();
  const NlpResult cold = solver->Solve(nlp, settings.nlp);
  ASSERT_EQ(cold.status, QpStatus::kSolved);
  EXPECT_NEAR(cold.objective, r.cost, 1e-6 * std::max(1.0, std::abs(r.cost)));
  // Stationarity ∇f + Jᵀλ + z = 0 with the returned multipliers.
  Eigen::VectorXd grad(n);
  nlp.Gradient(cold.x, grad);
  const NlpSparsity js = nlp.JacobianStructure();
  Eigen::VectorXd jv(js.nonzeros());
  nlp.JacobianValues(cold.x, jv);
  Eigen::VectorXd stat = grad + cold.z;
  for (int i = 0; i < js.nonzeros(); ++i)
    stat(js.cols[i]) += jv(i) * cold.lambda(js.rows[i]);
  EXPECT_LT(stat.lpNorm<Eigen::Infinity>(), 1e-6);
}

// Closed loop on the model itself: from a 20° tilt (15 s) the NMPC brings the pole
// upright and the cart to the reference, every solve warm-started and successful.
TEST(NonlinearMpcTest, StabilizesTheModelWarmStarted) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.05, 1);
  NmpcSettings settings = Settings(20);
  settings.nlp.tolerance = 1e-7;
  settings.state_weight(0) = 10.0;  // x: drive the cart within the run
  settings.state_weight(2) = 1.0;
  NonlinearMpc mpc(f, settings, 0.05);
  Eigen::VectorXd s = Eigen::Vector4d(0.0, 0.35, 0.0, 0.0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const Eigen::Vector4d ref(0.5, 0.0, 0.0, 0.0);
  int warm_iterations = 0;
  for (int k = 0; k < 300; ++k) {
    const NmpcStepReport& r = mpc.Step(s, ref, u, Params());
    ASSERT_EQ(r.fallback, MpcFallback::kNone) << "step " << k;
    if (k > 0) warm_iterations = std::max(warm_iterations, r.iterations);
    u = r.u;
    Eigen::VectorXd next;
    f->Evaluate(s, u, Params(), &next, nullptr);
    s = next;
  }
  EXPECT_NEAR(s(0), 0.5, 1e-3);
  EXPECT_NEAR(s(1), 0.0, 1e-3);
  EXPECT_EQ(mpc.status_count(QpStatus::kSolved), 300u);
  EXPECT_LT(warm_iterations, 30);
}

// A failed solve (iteration limit) applies the last plan shifted in time, and once the
// plan is used up holds the previous input; the counts record it.
TEST(NonlinearMpcTest, FailedSolvesFallBackToTheShiftedPlanThenHold) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.05, 1);
  NmpcSettings settings = Settings(4);
  NonlinearMpc mpc(f, settings, 0.05);
  const Eigen::Vector4d s0(0.0, 0.3, 0.0, 0.0);
  const NmpcStepReport first =
      mpc.Step(s0, Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), Params());
  ASSERT_EQ(first.status, QpStatus::kSolved);
  const Eigen::VectorXd plan = mpc.plan();
  NlpSettings starved = settings.nlp;
  starved.max_iterations = 1;
  mpc.set_nlp_settings(starved);
  // A far-off state: one iteration cannot solve it.
  const Eigen::Vector4d far(0.0, -0.5, 1.0, 2.0);
  for (int k = 1; k <= 5; ++k) {
    const NmpcStepReport& r = mpc.Step(far, Eigen::Vector4d::Zero(),
                                       Eigen::VectorXd::Constant(1, 0.25), Params());
    EXPECT_EQ(r.status, QpStatus::kMaxIterations) << "step " << k;
    if (k < 4) {
      EXPECT_EQ(r.fallback, MpcFallback::kShiftedPlan);
      EXPECT_DOUBLE_EQ(r.u(0), plan(mpc.problem().InputIndex(k)));
    } else {
      EXPECT_EQ(r.fallback, MpcFallback::kHoldInput);
      EXPECT_DOUBLE_EQ(r.u(0), 0.25);
    }
  }
  EXPECT_EQ(mpc.fallback_count(MpcFallback::kShiftedPlan), 3u);
  EXPECT_EQ(mpc.fallback_count(MpcFallback::kHoldInput), 2u);
  EXPECT_EQ(mpc.status_count(QpStatus::kMaxIterations), 5u);
  // A wall-time limit that cannot be met is a time-limit status with the same fallback.
  NlpSettings instant = settings.nlp;
  instant.time_limit_s = 1e-12;
  mpc.set_nlp_settings(instant);
  const NmpcStepReport& r = mpc.Step(far, Eigen::Vector4d::Zero(),
                                     Eigen::VectorXd::Constant(1, -0.5), Params());
  EXPECT_EQ(r.status, QpStatus::kTimeLimit);
  EXPECT_EQ(r.fallback, MpcFallback::kHoldInput);
  EXPECT_DOUBLE_EQ(r.u(0), -0.5);
}

// Real-time iterations repeated at a fixed sample (no shift to speak of) are the SQP
// method: they converge to Ipopt's solution of the same NLP.
TEST(NonlinearMpcTest, RepeatedRealTimeIterationsConvergeToTheIpoptSolution) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.05, 1);
  NmpcSettings settings = Settings(15);
  settings.u_min(0) = -6.0;
  settings.u_max(0) = 6.0;
  settings.qp = QpSettings::HighAccuracy();
  const Eigen::Vector4d s0(0.0, 0.25, 0.0, 0.0);
  NonlinearMpc ipopt(f, settings, 0.05);
  const NmpcStepReport exact =
      ipopt.Step(s0, Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), Params());
  ASSERT_EQ(exact.status, QpStatus::kSolved);
  settings.mode = NmpcMode::kRealTimeIteration;
  NonlinearMpc rti(f, settings, 1e-12);
  double first_gap = 0.0, gap = 0.0;
  for (int i = 0; i < 12; ++i) {
    const NmpcStepReport& r =
        rti.Step(s0, Eigen::Vector4d::Zero(), Eigen::VectorXd::Zero(1), Params());
    ASSERT_EQ(r.fallback, MpcFallback::kNone) << "iteration " << i;
    gap = (rti.plan() - ipopt.plan()).lpNorm<Eigen::Infinity>();
    if (i == 0) first_gap = gap;
  }
  EXPECT_GT(first_gap, 1e-3);  // one step from the crude guess is not the solution
  EXPECT_LT(gap, 1e-6);
}

TEST(NonlinearMpcTest, InvalidSettingsThrow) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.05, 1);
  NmpcSettings s = Settings();
  s.state_weight = Eigen::VectorXd::Ones(3);
  EXPECT_THROW(NonlinearMpc(f, s, 0.05), std::invalid_argument);
  s = Settings();
  s.horizon = 0;
  EXPECT_THROW(NonlinearMpc(f, s, 0.05), std::invalid_argument);
  s = Settings();
  s.mode = NmpcMode::kRealTimeIteration;
  s.qp_backend = "no_such_backend";
  EXPECT_THROW(NonlinearMpc(f, s, 0.05), std::invalid_argument);
  EXPECT_THROW(CartPoleDynamics(CartPole{}, 0.0, 1), std::invalid_argument);
}

// The EKF on noise-free measurements of (x, θ) of the model driven with an unknown
// constant input disturbance recovers the disturbance and the rates.
TEST(InputDisturbanceEkfTest, RecoversAConstantInputDisturbance) {
  auto f = std::make_shared<CartPoleDynamics>(CartPole{}, 0.01, 1);
  EkfSettings e;
  e.C = Eigen::MatrixXd::Zero(2, 4);
  e.C(0, 0) = e.C(1, 1) = 1.0;
  e.state_noise = Eigen::VectorXd::Constant(4, 1e-10);
  e.disturbance_noise = Eigen::VectorXd::Constant(1, 1e-4);
  e.measurement_noise = Eigen::Vector2d(1e-8, 1e-8);
  e.initial_variance = Eigen::VectorXd::Constant(5, 1.0);
  InputDisturbanceEkf ekf(f, e);
  Eigen::VectorXd s = Eigen::Vector4d(0.0, 0.05, 0.0, 0.0);
  ekf.Initialize(Eigen::Vector4d(0.0, 0.05, 0.0, 0.0));
  const double d = 0.3;
  for (int k = 0; k < 300; ++k) {
    ekf.Update(e.C * s);
    // A stabilizing feedback on the estimate keeps the pole near upright.
    const Eigen::VectorXd est = ekf.state();
    const double u =
        30.0 * est(1) + 8.0 * est(3) + 1.0 * est(0) + 2.0 * est(2) - ekf.disturbance()(0);
    const Eigen::VectorXd uv = Eigen::VectorXd::Constant(1, u);
    Eigen::VectorXd next;
    f->Evaluate(s, uv, Params(d), &next, nullptr);
    s = next;
    ekf.Predict(uv, Params());
  }
  EXPECT_NEAR(ekf.disturbance()(0), d, 1e-3);
  EXPECT_LT((ekf.state() - s).lpNorm<Eigen::Infinity>(), 1e-3);
  EXPECT_LT(std::abs(s(1)), 0.05);
  EkfSettings bad = e;
  bad.measurement_noise = Eigen::Vector2d(0.0, 1.0);
  EXPECT_THROW(InputDisturbanceEkf(f, bad), std::invalid_argument);
}

}  // namespace
}  // namespace ampc
