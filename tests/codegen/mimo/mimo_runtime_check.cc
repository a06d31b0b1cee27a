// The C runtime (codegen/runtime/ampc_mpc.c) against AdaptiveMpcController on what the
// paper's cascade does not use: two manipulated inputs, two outputs, Δu bounds, explicit
// move blocks, per-stage weights and an input weight, a soft output bound with one slack
// for all stages (kPerOutput) and a hard one, on a seeded random discrete LPV model fed
// seeded random measurements, references and ρ (beyond the grid, clamped). Built with
// tests/codegen/mimo/ampc_config.h (ampc_codegen_mimo_tests).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "ampc/core/mpc/mpc_controller.h"
#include "codegen/mpc_runtime_data.h"

namespace ampc {
namespace {

// A stable random discrete model: A with spectral radius 0.95, inputs [u0, u1, d].
StateSpace RandomModel(std::mt19937* rng, double scale) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd A(3, 3), B(3, 3), C(2, 3);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      A(i, j) = normal(*rng);
      B(i, j) = scale * normal(*rng);
    }
    for (int j = 0; j < 2; ++j) C(j, i) = normal(*rng);
  }
  A *= 0.95 / A.eigenvalues().cwiseAbs().maxCoeff();
  StateSpace m = MakeStateSpace(A, B, C, Eigen::MatrixXd::Zero(2, 3));
  m.ts = 0.01;
  return m;
}

AdaptiveMpcSettings Settings() {
  AdaptiveMpcSettings s;
  s.ts = 0.01;
  MpcProblem& p = s.mpc;
  p.prediction_horizon = 8;
  p.move_blocks = {1, 2, 5};
  p.output_weight.resize(2, 8);
  for (int i = 0; i < 8; ++i) {
    p.output_weight(0, i) = 1.0 + 0.25 * i;
    p.output_weight(1, i) = 2.0 - 0.1 * i;
  }
  p.input_weight = Eigen::MatrixXd::Constant(2, 1, 0.05);
  p.input_rate_weight.resize(2, 8);
  p.input_rate_weight.row(0).setConstant(0.3);
  p.input_rate_weight.row(1).setLinSpaced(8, 0.2, 0.6);
  p.u_min = Eigen::Vector2d(-1.0, -0.5);
  p.u_max = Eigen::Vector2d(1.0, 2.0);
  p.du_min = Eigen::Vector2d(-0.3, -0.2);
  p.du_max = Eigen::Vector2d(0.3, 0.4);
  p.y_min = Eigen::Vector2d(-0.8, -std::numeric_limits<double>::infinity());
  p.y_max = Eigen::Vector2d(0.8, 1.5);
  p.y_min_soft = {true, false};
  p.y_max_soft = {true, false};
  p.slack_mode = MpcSlackMode::kPerOutput;
  p.slack_weight = 1e3;
  p.slack_linear_weight = 10.0;
  s.disturbance_inputs = {2};
  s.state_noise = 1e-3 * Eigen::MatrixXd::Identity(3, 3);
  s.disturbance_noise = Eigen::MatrixXd::Constant(1, 1, 1e-2);
  s.measurement_noise = Eigen::Vector2d(1e-3, 2e-3).asDiagonal();
  s.extrapolation = Extrapolation::kClamp;
  s.solver.qp.eps_abs = 1e-9;
  return s;
}

TEST(MimoRuntimeTest, FollowsAdaptiveMpcControllerOnARandomLpvModel) {
  std::mt19937 rng(7);
  const LpvModel model("rho", {{0.0, RandomModel(&rng, 0.5), {}, {}},
                               {1.0, RandomModel(&rng, 0.8), {}, {}}});
  AdaptiveMpcController toolkit(model, Settings());
  static ampc_mpc_data data;
  static ampc_mpc_state c;
  testing::FillMpcRuntimeData(toolkit, &data);
  ampc_mpc_init(&c, &data);

  std::normal_distribution<double> normal(0.0, 1.0);
  double max_du = 0.0;
  int mismatches = 0, other_paths = 0, fallbacks = 0, active = 0, clamped = 0,
      slacked = 0;
  int max_iterations = 0;
  for (int k = 0; k < 3000; ++k) {
    // Measurements and references that push on the bounds; ρ over −0.2 … 1.2.
    const Eigen::Vector2d y(0.6 * std::sin(0.01 * k) + 0.3 * normal(rng),
                            1.2 * std::cos(0.013 * k) + 0.3 * normal(rng));
    const Eigen::Vector2d ref(k % 400 < 200 ? 1.2 : -1.0, k % 300 < 150 ? 2.0 : 0.0);
    const double rho = -0.2 + 1.4 * (0.5 + 0.5 * std::sin(0.003 * k));
    const MpcStepReport& report = toolkit.Step(y, rho, ref);
    const ampc_real yc[2] = {y(0), y(1)};
    const ampc_real rc[2] = {ref(0), ref(1)};
    ampc_real u[2] = {0, 0};
    ASSERT_EQ(ampc_mpc_step(&c, yc, rc, rho, u), AMPC_MPC_OK);
    const ampc_mpc_diagnostics& d = *ampc_mpc_diag(&c);
    for (int j = 0; j < 2; ++j) max_du = std::max(max_du, std::abs(u[j] - report.u(j)));
    const int kind = report.fallback == MpcFallback::kNone ? AMPC_MPC_FALLBACK_NONE
                     : report.fallback == MpcFallback::kShiftedPlan
                         ? AMPC_MPC_FALLBACK_SHIFTED
                         : AMPC_MPC_FALLBACK_HOLD;
    mismatches += d.fallback != kind || d.rho_clamped != (report.rho_clamped ? 1 : 0);
    // The block-0 u and Δu rows share a normal: ties in the most-violated choice may go
    // the other way by rounding (another path, the same solution).
    other_paths += d.iterations != report.iterations;
    fallbacks += d.fallback != AMPC_MPC_FALLBACK_NONE;
    active += c.qp.nact > 0;
    clamped += d.rho_clamped;
    slacked += d.fallback == AMPC_MPC_FALLBACK_NONE && d.slack > 1e-9;
    max_iterations = std::max(max_iterations, d.iterations);
    if (d.fallback == AMPC_MPC_FALLBACK_NONE) {
      EXPECT_NEAR(d.slack, report.slack, 1e-9) << "sample " << k;
      EXPECT_NEAR(d.cost, report.cost, 1e-9 * std::max(1.0, std::abs(report.cost)));
    }
  }
  std::printf(
      "MIMO: 3000 samples, max |u_C - u_toolkit| = %.3g; samples with active constraints "
      "%d, with slack %d, fallbacks %d, rho clamped %d, max iterations %d; mismatches "
      "(fallback kind, clamping) %d; samples with other iteration counts %d\n",
      max_du, active, slacked, fallbacks, clamped, max_iterations, mismatches,
      other_paths);
  EXPECT_LE(max_du, 1e-9);
  EXPECT_EQ(mismatches, 0);
  EXPECT_LE(other_paths, 30);  // 1 %
  EXPECT_GT(active, 1000);
  EXPECT_GT(slacked, 0);
  EXPECT_GT(clamped, 0);
}

}  // namespace
}  // namespace ampc
