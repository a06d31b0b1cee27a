// MpcSolver and AdaptiveMpcController: LQR limit, soft constraints, fallback,
// offset-free tracking, the time-varying Kalman filter against the steady-state one,
// and the adaptive controller on a synthetic LPV pendulum on a cart.

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/core/design/lqr.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "support/mpc_test_util.h"
#include "support/two_mass.h"

namespace ampc {
namespace {

using testing::MpcTestBackends;
using testing::RandomMatrix;
using testing::SolveEqualityQp;

bool BackendAvailable(const std::string& id) {
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.id == id) return info.available;
  }
  return false;
}

// Linearized inverted pendulum on a cart at upright (point mass m_p on a massless rod
// of length l, cart mass M, frictionless): from (M+m)ẍ + m l θ̈ = F and
// ẍ + l θ̈ − g θ = 0, ẍ = (F − m g θ)/M and θ̈ = ((M+m) g θ − F)/(M l).
// States [x, θ, ẋ, θ̇]; inputs [F (manipulated), d (input disturbance force)];
// output x (cart position, measured).
StateSpace PendulumCart(double m_p) {
  const double M = 1.0, l = 0.5, g = 9.81;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
  A(0, 2) = 1.0;
  A(1, 3) = 1.0;
  A(2, 1) = -m_p * g / M;
  A(3, 1) = (M + m_p) * g / (M * l);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(4, 2);
  B(2, 0) = B(2, 1) = 1.0 / M;
  B(3, 0) = B(3, 1) = -1.0 / (M * l);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(1, 4);
  C(0, 0) = 1.0;
  return MakeStateSpace(A, B, C);
}

LpvModel PendulumLpv() {
  std::vector<LpvPoint> points;
  for (double rho : {0.2, 0.3, 0.4}) points.push_back({rho, PendulumCart(rho), {}, {}});
  return LpvModel("rho", std::move(points));
}

// The two-mass spring–damper of support/two_mass.h with soft springs (k = 2 N/m, so
// the static gain is x2 = (u + d)/2), ρ = m1 ∈ {0.5, 1.0, 1.5} kg: an LPV model that a
// short output-feedback MPC can stabilize (the pendulum on a cart with the cart position
// as the only output is not stabilized by these horizons without a terminal cost).
constexpr double kSoftSpring = 2.0;

LpvModel TwoMassLpv() { return testing::TwoMassLpv({0.5, 1.0, 1.5}, kSoftSpring, "m1"); }

// ---------------------------------------------------------------------------------
// LQR limit: no constraints, m = p, long horizon → first move −K x0 (DARE gain).

TEST(MpcLqrLimit, FirstMoveConvergesToDlqrGain) {
  std::mt19937 rng(3);
  const int nx = 3;
  MpcStageModel s = testing::RandomStage(&rng, nx, 1, 0, nx, 1.1);  // open-loop unstable
  s.C = Eigen::MatrixXd::Identity(nx, nx);
  s.Dv = Eigen::MatrixXd::Zero(nx, 0);
  const Eigen::Vector3d q(1.0, 2.0, 0.5);
  const double r = 0.3;
  const LqrResult lqr =
      Dlqr(s.A, s.Bu, q.asDiagonal(), Eigen::MatrixXd::Constant(1, 1, r));
  const Eigen::Vector3d x0(1.0, -0.5, 0.8);
  const double u_lqr = -(lqr.K * x0)(0);
  double last_error = 1e9;
  std::vector<double> errors;
  for (int p : {2, 4, 8, 16, 32, 64}) {
    MpcProblem pr;
    pr.nx = nx;
    pr.nu = 1;
    pr.ny = nx;
    pr.prediction_horizon = p;
    pr.control_horizon = p;
    pr.output_weight = q.cwiseSqrt();
    pr.input_weight = Eigen::MatrixXd::Constant(1, 1, std::sqrt(r));
    MpcStepData d;
    d.models = {s};
    d.x0 = x0;
    d.u_prev = Eigen::VectorXd::Constant(1, 0.7);  // irrelevant without a Δu weight
    d.y_ref = Eigen::MatrixXd::Zero(nx, 1);
    for (MpcFormulation f : testing::AllFormulations()) {
      std::unique_ptr<MpcQpBuilder> b = MakeMpcQpBuilder(f);
      b->Setup(pr, d);
      MpcPlan plan;
      b->ExtractPlan(SolveEqualityQp(b->qp()), &plan);
      const double err = std::abs(plan.u(0, 0) - u_lqr);
      if (f == MpcFormulation::kCondensed) errors.push_back(err);
      if (p <= 16) {
        EXPECT_LT(err, last_error) << "p " << p;
      }
    }
    last_error = errors.back();
  }
  for (std::size_t k = 0; k < errors.size(); ++k) {
    ::testing::Test::RecordProperty("lqr_error_p" + std::to_string(2 << k),
                                    std::to_string(errors[k]));
  }
  EXPECT_LT(errors.back(), 1e-8) << "p = 64";
  EXPECT_GT(errors.front(), 1e-3) << "p = 2 should differ visibly from LQR";
  // The same through MpcSolver on a backend (unconstrained QP, p = 64).
  MpcProblem pr;
  pr.nx = nx;
  pr.nu = 1;
  pr.ny = nx;
  pr.prediction_horizon = 32;
  pr.control_horizon = 32;
  pr.output_weight = q.cwiseSqrt();
  pr.input_weight = Eigen::MatrixXd::Constant(1, 1, std::sqrt(r));
  MpcStepData d;
  d.models = {s};
  d.x0 = x0;
  d.u_prev = Eigen::VectorXd::Zero(1);
  d.y_ref = Eigen::MatrixXd::Zero(nx, 1);
  MpcSolverSettings ss;
  ss.qp = QpSettings::HighAccuracy();
  MpcSolver solver(pr, ss);
  const MpcStepReport& rep = solver.Solve(d);
  ASSERT_EQ(rep.status, QpStatus::kSolved) << to_string(rep.status);
  EXPECT_NEAR(rep.u(0), u_lqr, errors[4] + 1e-7) << "p = 32";
}

// ---------------------------------------------------------------------------------
// Soft output constraints.

// x+ = x + u, y = x with |u| ≤ 1: from x0 = 5 the output cannot reach y ≤ 3 at the
// first stage (y_1 ≥ 4), so the hard problem is infeasible.
struct ScalarCase {
  MpcProblem problem;
  MpcStepData data;
};

ScalarCase Integrator(double x0, double y_max, bool soft) {
  ScalarCase c;
  MpcProblem& pr = c.problem;
  pr.nx = pr.nu = pr.ny = 1;
  pr.prediction_horizon = 5;
  pr.control_horizon = 2;
  pr.output_weight = Eigen::MatrixXd::Constant(1, 1, 1.0);
  pr.input_rate_weight = Eigen::MatrixXd::Constant(1, 1, 0.1);
  pr.u_min = Eigen::VectorXd::Constant(1, -1.0);
  pr.u_max = Eigen::VectorXd::Constant(1, 1.0);
  pr.y_max = Eigen::VectorXd::Constant(1, y_max);
  pr.y_max_soft = {soft};
  MpcStageModel m;
  m.A = m.Bu = m.C = Eigen::MatrixXd::Ones(1, 1);
  m.Bv = Eigen::MatrixXd::Zero(1, 0);
  m.Dv = Eigen::MatrixXd::Zero(1, 0);
  c.data.models = {m};
  c.data.x0 = Eigen::VectorXd::Constant(1, x0);
  c.data.u_prev = Eigen::VectorXd::Zero(1);
  c.data.y_ref = Eigen::MatrixXd::Constant(1, 1, 10.0);  // pulls y up against y_max
  return c;
}

class MpcSoftConstraints : public ::testing::TestWithParam<const char*> {};

TEST_P(MpcSoftConstraints, InfeasibleHardBoundsSolveWithPositiveSlack) {
  const std::string id = GetParam();
  ASSERT_TRUE(BackendAvailable(id)) << "backend '" << id << "' not available";
  for (MpcFormulation f : testing::AllFormulations()) {
    MpcSolverSettings ss;
    ss.backend = id;
    ss.formulation = f;
    ss.qp = QpSettings::HighAccuracy();
    ScalarCase hard = Integrator(5.0, 3.0, false);
    MpcSolver hard_solver(hard.problem, ss);
    const MpcStepReport& hr = hard_solver.Solve(hard.data);
    EXPECT_EQ(hr.status, QpStatus::kPrimalInfeasible) << id << " " << to_string(f);
    EXPECT_NE(hr.fallback, MpcFallback::kNone);
    ScalarCase soft = Integrator(5.0, 3.0, true);
    MpcSolver soft_solver(soft.problem, ss);
    const MpcStepReport& sr = soft_solver.Solve(soft.data);
    ASSERT_EQ(sr.status, QpStatus::kSolved) << id << " " << to_string(f);
    // The best is u_0 = −1 (y_1 = 4): ε_1 ≥ 1 at stage 1.
    EXPECT_GT(sr.slack, 0.99);
    EXPECT_NEAR(soft_solver.plan().u(0, 0), -1.0, 1e-6);
    EXPECT_EQ(soft_solver.builder().num_slacks(), 5) << "one slack per stage";
  }
}

TEST_P(MpcSoftConstraints, SlackIsZeroWhenHardProblemIsFeasible) {
  const std::string id = GetParam();
  ASSERT_TRUE(BackendAvailable(id)) << "backend '" << id << "' not available";
  for (MpcFormulation f : testing::AllFormulations()) {
    MpcSolverSettings ss;
    ss.backend = id;
    ss.formulation = f;
    ss.qp = QpSettings::HighAccuracy();
    // x0 = 2, y_max = 3 is feasible and active (the reference 10 pulls y up).
    ScalarCase hard = Integrator(2.0, 3.0, false);
    MpcSolver hard_solver(hard.problem, ss);
    ASSERT_EQ(hard_solver.Solve(hard.data).status, QpStatus::kSolved);
    const Eigen::MatrixXd u_hard = hard_solver.plan().u;
    EXPECT_NEAR(hard_solver.plan().y.maxCoeff(), 3.0, 1e-7) << "bound active";
    // Exact (linear) penalty above the hard multiplier: ε = 0 and the hard plan.
    ScalarCase soft = Integrator(2.0, 3.0, true);
    soft.problem.slack_linear_weight = 1e3;
    MpcSolver soft_solver(soft.problem, ss);
    const MpcStepReport& sr = soft_solver.Solve(soft.data);
    ASSERT_EQ(sr.status, QpStatus::kSolved);
    EXPECT_LT(sr.slack, 1e-8) << id << " " << to_string(f);
    EXPECT_LT((soft_solver.plan().u - u_hard).cwiseAbs().maxCoeff(), 1e-6);
    // Quadratic penalty only (eq. 23): ε ≤ λ/(2ρ_ε), shrinking as ρ_ε grows.
    double last = 1e9;
    for (double rho : {1e2, 1e3, 1e4}) {
      ScalarCase q = Integrator(2.0, 3.0, true);
      q.problem.slack_weight = rho;
      MpcSolver qs(q.problem, ss);
      const MpcStepReport& qr = qs.Solve(q.data);
      ASSERT_EQ(qr.status, QpStatus::kSolved);
      EXPECT_LT(qr.slack, last) << "rho " << rho;
      EXPECT_LT(qr.slack, 100.0 / rho) << "rho " << rho;
      last = qr.slack;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, MpcSoftConstraints,
                         ::testing::ValuesIn(MpcTestBackends()),
                         [](const auto& info) { return std::string(info.param); });

TEST(MpcSlackModes, CountsPerConstraintPerOutputSingle) {
  ScalarCase c = Integrator(5.0, 3.0, true);
  c.problem.y_min = Eigen::VectorXd::Constant(1, -3.0);
  c.problem.y_min_soft = {true};
  for (auto [mode, count] :
       {std::pair{MpcSlackMode::kPerConstraint, 5},
        std::pair{MpcSlackMode::kPerOutput, 1}, std::pair{MpcSlackMode::kSingle, 1}}) {
    c.problem.slack_mode = mode;
    for (MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse}) {
      std::unique_ptr<MpcQpBuilder> b = MakeMpcQpBuilder(f);
      b->Setup(c.problem, c.data);
      EXPECT_EQ(b->num_slacks(), count);
    }
  }
}

// ---------------------------------------------------------------------------------
// Fallback on solver failure.

TEST(MpcFallbackTest, ShiftedPlanThenHoldNeverThrows) {
  ScalarCase c = Integrator(0.0, 3.0, false);
  MpcSolverSettings ss;
  MpcSolver solver(c.problem, ss);
  const MpcStepReport& ok = solver.Solve(c.data);
  ASSERT_EQ(ok.status, QpStatus::kSolved);
  ASSERT_EQ(ok.fallback, MpcFallback::kNone);
  const Eigen::MatrixXd plan = solver.plan().u;
  // Make the hard output bound infeasible: x0 = 5.
  MpcStepData bad = c.data;
  bad.x0(0) = 5.0;
  const int p = c.problem.prediction_horizon;
  for (int k = 1; k < p; ++k) {
    const MpcStepReport& r = solver.Solve(bad);
    EXPECT_EQ(r.status, QpStatus::kPrimalInfeasible);
    EXPECT_EQ(r.fallback, MpcFallback::kShiftedPlan) << "step " << k;
    EXPECT_EQ(r.u(0), plan(0, k));
    EXPECT_EQ(r.fallback_count, k);
    EXPECT_TRUE(std::isnan(r.cost));
  }
  bad.u_prev(0) = 0.25;
  const MpcStepReport& hold = solver.Solve(bad);
  EXPECT_EQ(hold.fallback, MpcFallback::kHoldInput);
  EXPECT_EQ(hold.u(0), 0.25);
  EXPECT_EQ(hold.fallback_count, p);
  // Non-finite data: a failure, not an exception.
  bad.x0(0) = std::numeric_limits<double>::quiet_NaN();
  const MpcStepReport& nan = solver.Solve(bad);
  EXPECT_EQ(nan.status, QpStatus::kInvalidInput);
  EXPECT_EQ(nan.fallback, MpcFallback::kHoldInput);
  // Recovery.
  const MpcStepReport& back = solver.Solve(c.data);
  EXPECT_EQ(back.status, QpStatus::kSolved);
  EXPECT_EQ(back.fallback, MpcFallback::kNone);
  EXPECT_EQ(back.fallback_count, p + 1);
  // Misuse is an exception.
  MpcStepData wrong = c.data;
  wrong.x0 = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(solver.Solve(wrong), std::invalid_argument);
}

// ---------------------------------------------------------------------------------
// Offset-free tracking and the Kalman filter.

AdaptiveMpcSettings TwoMassSettings() {
  AdaptiveMpcSettings s;
  s.ts = 0.1;
  s.mpc.prediction_horizon = 20;
  s.mpc.control_horizon = 3;
  s.mpc.output_weight = Eigen::MatrixXd::Ones(1, 1);
  s.mpc.input_rate_weight = Eigen::MatrixXd::Constant(1, 1, 0.1);
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -5.0);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, 5.0);
  s.disturbance_inputs = {1};
  // State noise 0.1 I makes the estimator robust to the 30 % gain mismatch below.
  s.state_noise = 0.1 * Eigen::MatrixXd::Identity(4, 4);
  s.measurement_noise = Eigen::MatrixXd::Constant(1, 1, 1e-2);
  return s;
}

class MpcOffsetFree : public ::testing::TestWithParam<std::tuple<const char*, double>> {};

TEST_P(MpcOffsetFree, ConstantInputDisturbanceGivesZeroSteadyStateError) {
  const auto [id, gain] = GetParam();
  ASSERT_TRUE(BackendAvailable(id)) << "backend '" << id << "' not available";
  for (MpcFormulation f : testing::AllFormulations()) {
    // ipopt takes ~20 s a formulation for these 600 steps: stagewise is left to the
    // faster backends here (MpcBackendAgreement runs it through ipopt).
    if (f == MpcFormulation::kStagewise && std::string(id) == "ipopt") continue;
    AdaptiveMpcSettings s = TwoMassSettings();
    s.solver.backend = id;
    s.solver.formulation = f;
    s.solver.qp = QpSettings::HighAccuracy();
    // Plain MPC: a one-point LPV model. The plant's manipulated gain may differ.
    AdaptiveMpcController mpc(
        LpvModel("rho", {{0.0, testing::TwoMass(1.0, kSoftSpring), {}, {}}}), s);
    const StateSpace plant =
        DiscretizeZoh(testing::TwoMass(1.0, kSoftSpring, gain), s.ts);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
    const double d = 0.7, ref = 1.0;
    const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, ref);
    double y = 0.0;
    for (int k = 0; k < 600; ++k) {
      y = (plant.C * x)(0);
      const MpcStepReport& rep = mpc.Step(Eigen::VectorXd::Constant(1, y), 0.0, r);
      ASSERT_EQ(rep.fallback, MpcFallback::kNone) << "step " << k;
      x = plant.A * x + plant.B * Eigen::Vector2d(rep.u(0), d);
    }
    EXPECT_NEAR(y, ref, 1e-6) << id << " " << to_string(f) << " gain " << gain;
    // The input cancels the disturbance (static balance on mass 1 and 2 with y = ref).
    const double u_ss = mpc.mpc().report().u(0);
    const Eigen::VectorXd x_ss = x;
    EXPECT_NEAR(plant.C.row(0) * x_ss, ref, 1e-6);
    EXPECT_TRUE(std::isfinite(u_ss));
  }
}

INSTANTIATE_TEST_SUITE_P(Registry, MpcOffsetFree,
                         ::testing::Combine(::testing::ValuesIn(MpcTestBackends()),
                                            ::testing::Values(1.0, 1.3)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param)) +
                                  (std::get<1>(info.param) == 1.0 ? "_exact_model"
                                                                  : "_gain_mismatch");
                         });

TEST(MpcKalman, TimeVaryingEqualsSteadyStateForFixedModel) {
  AdaptiveMpcSettings s = TwoMassSettings();
  s.state_noise = 1e-3 * Eigen::MatrixXd::Identity(4, 4);
  AdaptiveMpcController mpc(
      LpvModel("rho", {{0.0, testing::TwoMass(1.0, kSoftSpring), {}, {}}}), s);
  const StateSpace plant = DiscretizeZoh(testing::TwoMass(1.0, kSoftSpring), s.ts);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, 0.5);
  for (int k = 0; k < 400; ++k) {
    const MpcStepReport& rep = mpc.Step(plant.C * x, 0.0, r);
    x = plant.A * x + plant.B * Eigen::Vector2d(rep.u(0), 0.2);
  }
  const StateSpace& aug = mpc.current_model();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(5, 5);
  Q.topLeftCorner(4, 4) = s.state_noise;
  Q(4, 4) = 1.0;
  const KalmanGainResult ss =
      Dlqe(aug.A, Eigen::MatrixXd::Identity(5, 5), aug.C, Q, s.measurement_noise);
  EXPECT_LT((mpc.filter().M() - ss.M).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((mpc.filter().L() - ss.L).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((mpc.filter().P() - ss.P).cwiseAbs().maxCoeff(), 1e-8 * ss.P.norm());
  // The estimate of the plant state and the disturbance is exact in steady state.
  EXPECT_LT((mpc.state_estimate().head(4) - x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NEAR(mpc.state_estimate()(4), 0.2, 1e-6);
}

TEST(MpcKalman, TracksModelSwitchWithoutDivergence) {
  AdaptiveMpcSettings s = TwoMassSettings();
  s.state_noise = 1e-3 * Eigen::MatrixXd::Identity(4, 4);
  AdaptiveMpcController mpc(TwoMassLpv(), s);
  const LpvModel lpv = TwoMassLpv();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, 0.5);
  double max_error_after = 0.0;
  for (int k = 0; k < 600; ++k) {
    const double rho = k < 200 ? 0.5 : 1.5;  // m1 triples at k = 200
    const StateSpace plant = DiscretizeZoh(lpv.At(rho), s.ts);
    const MpcStepReport& rep = mpc.Step(plant.C * x, rho, r);
    ASSERT_EQ(rep.fallback, MpcFallback::kNone) << "step " << k;
    if (k > 400) {
      max_error_after = std::max(
          max_error_after, (mpc.state_estimate().head(4) - x).cwiseAbs().maxCoeff());
    }
    x = plant.A * x + plant.B * Eigen::Vector2d(rep.u(0), 0.3);
    ASSERT_TRUE(mpc.filter().P().allFinite());
    ASSERT_LT(mpc.filter().P().norm(), 1e2) << "step " << k;
  }
  EXPECT_LT(max_error_after, 1e-6);
  EXPECT_NEAR(mpc.state_estimate()(4), 0.3, 1e-6) << "disturbance estimate";
  // The gain has converged to the steady-state gain of the new model.
  const StateSpace& aug = mpc.current_model();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(5, 5);
  Q.topLeftCorner(4, 4) = s.state_noise;
  Q(4, 4) = 1.0;
  const KalmanGainResult ss =
      Dlqe(aug.A, Eigen::MatrixXd::Identity(5, 5), aug.C, Q, s.measurement_noise);
  EXPECT_LT((mpc.filter().M() - ss.M).cwiseAbs().maxCoeff(), 1e-8 * ss.M.norm());
  EXPECT_NEAR(x(1), 0.5, 1e-6) << "tracking after the switch";
}

// ---------------------------------------------------------------------------------
// The adaptive controller on an LPV model (ρ interpolated at every sample).

TEST(AdaptiveMpc, TracksReferenceWhileMassChanges) {
  AdaptiveMpcSettings s = TwoMassSettings();
  s.state_noise = 1e-3 * Eigen::MatrixXd::Identity(4, 4);
  s.mpc.y_max = Eigen::VectorXd::Constant(1, 0.52);
  s.mpc.y_max_soft = {true};
  AdaptiveMpcController mpc(TwoMassLpv(), s);
  EXPECT_EQ(mpc.augmented_model().nx(), 5);
  EXPECT_EQ(mpc.augmented_model().nu(), 1);
  const LpvModel lpv = TwoMassLpv();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, 0.5);
  int changed = 0;
  double max_cost_late = 0.0;
  // |y − r| while ρ ramps (steps 300 … 399) and 50 steps after: the plant rests at the
  // reference when the ramp starts, and re-freezing the model a hundred times must not
  // move it (a mismatch between the filter's and the plan's model would).
  double max_error_ramp = 0.0;
  for (int k = 0; k < 800; ++k) {
    const double rho = 0.5 + std::min(1.0, std::max(0.0, (k - 300) / 100.0));
    const StateSpace plant = DiscretizeZoh(lpv.At(rho), s.ts);
    const Eigen::VectorXd y = plant.C * x;
    if (k >= 300 && k < 450)
      max_error_ramp = std::max(max_error_ramp, std::abs(y(0) - 0.5));
    const MpcStepReport& rep = mpc.Step(y, rho, r);
    ASSERT_EQ(rep.fallback, MpcFallback::kNone) << "step " << k;
    ASSERT_EQ(rep.status, QpStatus::kSolved) << "step " << k;
    EXPECT_GE(rep.slack, 0.0);
    changed += rep.model_changed;
    if (k > 700) max_cost_late = std::max(max_cost_late, rep.cost);
    x = plant.A * x + plant.B * Eigen::Vector2d(rep.u(0), 0.3);  // constant force
  }
  EXPECT_GE(changed, 100) << "the model is re-frozen while ρ ramps";
  EXPECT_LE(changed, 102) << "and kept while ρ is constant";
  EXPECT_NEAR(x(1), 0.5, 1e-6) << "offset-free despite the disturbance force";
  EXPECT_LT(max_error_ramp, 1e-9) << "tracking kept while the mass changes";
  EXPECT_LT(max_cost_late, 1e-9) << "cost converges to zero (paper Figure 24)";
}

// A non-finite measurement, ρ or reference is refused before anything changes: the next
// good sample gives what a controller that never saw it gives (a NaN y would otherwise
// enter the estimate for good and every later move).
TEST(AdaptiveMpc, NonFiniteMeasurementIsRefusedAndLeavesTheStateAsItWas) {
  const AdaptiveMpcSettings s = TwoMassSettings();
  AdaptiveMpcController fresh(TwoMassLpv(), s);
  AdaptiveMpcController tested(TwoMassLpv(), s);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 0.1);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, 0.5);
  fresh.Step(y, 0.5, r);
  tested.Step(y, 0.5, r);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(tested.Step(Eigen::VectorXd::Constant(1, nan), 0.5, r),
               std::invalid_argument);
  EXPECT_THROW(tested.Step(Eigen::VectorXd::Constant(1, inf), 0.5, r),
               std::invalid_argument);
  EXPECT_THROW(tested.Step(y, nan, r), std::invalid_argument);
  EXPECT_THROW(tested.Step(y, 0.5, Eigen::MatrixXd::Constant(1, 1, nan)),
               std::invalid_argument);
  const Eigen::VectorXd expected = fresh.Step(y, 0.5, r).u;
  EXPECT_EQ(tested.Step(y, 0.5, r).u, expected);
  EXPECT_EQ(tested.state_estimate(), fresh.state_estimate());
}

// The fast path of a model change (values-only update at the seam, active_set
// refactored in place) against the set-up from scratch it replaces: the same steps with
// the backend set up afresh on every sample's QP (then warm-started the same way) give
// the same moves to 1e-9, with ρ moving every sample and bounds active.
TEST(AdaptiveMpc, InPlaceModelUpdateEqualsFreshSetUpEverySample) {
  for (MpcFormulation f : testing::AllFormulations()) {
    AdaptiveMpcSettings s = TwoMassSettings();
    s.solver.formulation = f;
    s.solver.qp.eps_abs = 1e-9;
    s.mpc.du_min = Eigen::VectorXd::Constant(1, -0.5);
    s.mpc.du_max = Eigen::VectorXd::Constant(1, 0.5);
    AdaptiveMpcController mpc(TwoMassLpv(), s);
    // The reference: the controller's pieces, the backend set up on every QP.
    const LpvModel& augmented = mpc.augmented_model();
    TimeVaryingKalmanFilter filter = mpc.filter();
    std::unique_ptr<MpcQpBuilder> builder = MakeMpcQpBuilder(f);
    std::unique_ptr<QpSolver> solver = MakeQpSolver("active_set");
    StateSpace m;
    MpcStepData data;
    data.models.resize(1);
    data.u_prev = Eigen::VectorXd::Zero(1);
    Eigen::VectorXd z_prev, y_prev, z_warm, y_warm;
    MpcPlan plan;
    const LpvModel lpv = TwoMassLpv();
    Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
    Eigen::MatrixXd r(1, 1);
    double worst = 0.0;
    int active = 0;
    for (int k = 0; k < 300; ++k) {
      const double rho = 1.0 + 0.5 * std::sin(0.05 * k);
      r(0, 0) = (k / 60) % 2 == 0 ? 0.5 : -0.5;
      const StateSpace plant = DiscretizeZoh(lpv.At(rho), s.ts);
      const Eigen::VectorXd y = plant.C * x;
      const MpcStepReport& rep = mpc.Step(y, rho, r);
      ASSERT_EQ(rep.status, QpStatus::kSolved) << to_string(f) << " step " << k;
      ASSERT_TRUE(k == 0 || rep.model_changed) << "ρ moves every sample";

      augmented.AtInto(rho, &m);
      data.models[0] = {m.A, m.B, Eigen::MatrixXd(m.nx(), 0), m.C,
                        Eigen::MatrixXd(m.ny(), 0)};
      data.x0 = filter.Correct(m, y);
      data.y_ref = r;
      if (k == 0) {
        builder->Setup(mpc.mpc().problem(), data);
      } else {
        builder->Update(data);
      }
      solver->Setup(builder->qp(), s.solver.qp);
      if (k > 0) {
        builder->ShiftSolution(z_prev, y_prev, &z_warm, &y_warm);
        solver->WarmStart(z_warm, y_warm);
      }
      const QpResult& res = solver->Solve();
      ASSERT_EQ(res.status, QpStatus::kSolved) << to_string(f) << " step " << k;
      builder->ExtractPlan(res.x, &plan);
      z_prev = res.x;
      y_prev = res.y;
      data.u_prev = plan.u.col(0);
      filter.Predict(m, data.u_prev);

      worst = std::max(worst, std::abs(rep.u(0) - plan.u(0, 0)));
      active += std::abs(mpc.mpc().plan().du(0, 0)) > 0.5 - 1e-7 ||
                std::abs(rep.u(0)) > 5.0 - 1e-7;
      x = plant.A * x + plant.B * Eigen::Vector2d(rep.u(0), 0.1);
    }
    EXPECT_LE(worst, 1e-9) << to_string(f);
    EXPECT_GT(active, 5) << to_string(f) << ": bounds active part of the time";
  }
}

// The exact discretization option: on the grid points it equals the interpolated
// discrete models; between them the two differ by a small amount (O(Δρ²·Ts)), which
// reaches the moves at the level measured in docs/performance.md.
TEST(AdaptiveMpc, ExactDiscretizationMatchesOnGridAndIsCloseBetween) {
  AdaptiveMpcSettings s = TwoMassSettings();
  AdaptiveMpcSettings e = s;
  e.discretization = LpvDiscretization::kExact;
  EXPECT_EQ(to_string(e.discretization), "exact");
  EXPECT_EQ(to_string(s.discretization), "interpolate");
  AdaptiveMpcController interpolated(TwoMassLpv(), s), exact(TwoMassLpv(), e);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 0.01);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Constant(1, 1, 0.5);
  for (double rho : {0.5, 1.0, 1.5}) {
    interpolated.Step(y, rho, r);
    exact.Step(y, rho, r);
    EXPECT_LE((interpolated.current_model().A - exact.current_model().A).norm(), 1e-12);
    EXPECT_LE((interpolated.current_model().B - exact.current_model().B).norm(), 1e-12);
  }
  double gap = 0.0;
  for (double rho : {0.6, 0.75, 1.25}) {
    interpolated.Step(y, rho, r);
    exact.Step(y, rho, r);
    const Eigen::MatrixXd direct =
        DiscretizeZoh(TwoMassLpv().At(rho), s.ts).A;  // the plant part, exactly
    EXPECT_LE((exact.current_model().A.topLeftCorner(4, 4) - direct).norm(), 1e-12);
    gap =
        std::max(gap, (interpolated.current_model().A - exact.current_model().A).norm());
  }
  EXPECT_GT(gap, 0.0) << "interpolating A_d is not the exact discretization";
  EXPECT_LT(gap, 1e-2) << "but close to it at Ts = 0.1 s";
}

TEST(AdaptiveMpc, PaperTable8PresetAndValidation) {
  const AdaptiveMpcSettings s = AdaptiveMpcSettings::PaperTable8();
  EXPECT_EQ(s.ts, 0.01);
  EXPECT_EQ(s.mpc.prediction_horizon, 10);
  EXPECT_EQ(s.mpc.control_horizon, 2);
  AdaptiveMpcController mpc(PendulumLpv(), s);
  EXPECT_EQ(mpc.augmented_model().nx(), 5);  // 4 states + 1 disturbance state
  EXPECT_EQ(mpc.mpc().problem().nu, 1);
  EXPECT_EQ(mpc.mpc().problem().ny, 1);
  AdaptiveMpcSettings bad = s;
  bad.initial_covariance = 0.0;
  EXPECT_THROW(AdaptiveMpcController(PendulumLpv(), bad), std::invalid_argument);
  bad = s;
  bad.disturbance_inputs = {2};
  EXPECT_THROW(AdaptiveMpcController(PendulumLpv(), bad), std::invalid_argument);
  bad = s;
  bad.solver.backend = "nope";
  EXPECT_THROW(AdaptiveMpcController(PendulumLpv(), bad), std::invalid_argument);
  bad = s;
  bad.measurement_noise = Eigen::MatrixXd::Identity(2, 2);
  EXPECT_THROW(AdaptiveMpcController(PendulumLpv(), bad), std::invalid_argument);
  // A discrete LPV model at another sample time is rejected.
  LpvModel other("rho", {{0.2, DiscretizeZoh(PendulumCart(0.2), 0.02), {}, {}}});
  EXPECT_THROW(AdaptiveMpcController(other, s), std::invalid_argument);
}

}  // namespace
}  // namespace ampc

namespace ampc {
namespace {

// The configuration names of the formulations (controller sections' `formulation`).
TEST(MpcFormulationNames, RoundTripAndUnknownName) {
  for (MpcFormulation f : testing::AllFormulations()) {
    MpcFormulation parsed = MpcFormulation::kCondensed;
    EXPECT_TRUE(ParseMpcFormulation(to_string(f), &parsed));
    EXPECT_EQ(parsed, f);
    EXPECT_EQ(MakeMpcQpBuilder(f)->formulation(), f);
  }
  EXPECT_EQ(to_string(MpcFormulation::kStagewise), "stagewise");
  MpcFormulation untouched = MpcFormulation::kSparse;
  EXPECT_FALSE(ParseMpcFormulation("stagewize", &untouched));
  EXPECT_EQ(untouched, MpcFormulation::kSparse);
}

}  // namespace
}  // namespace ampc
