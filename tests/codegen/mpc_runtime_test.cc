// The C runtime of the adaptive MPC (codegen/runtime/ampc_mpc.c) against the toolkit's
// AdaptiveMpcController in the AMPC/LQG cascade, fed the same sequence: the paper
// scenario runs in the toolkit's closed loop with ampc_lqg, and at every sample the C
// runtime gets the inner MPC's inputs (θ measured, the outer loop's θ_ref, ρ) and its
// move is compared with the toolkit's. Compiled twice: in double (moves within 1e-9
// N·m at every sample) and with AMPC_REAL=float (the largest difference is reported).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "ampc/studies/controllers/mpc_cascade.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "mpc_runtime_data.h"

namespace ampc {
namespace {

constexpr bool kFloat = sizeof(ampc_real) == sizeof(float);

struct Comparison {
  int samples = 0;
  double max_du = 0.0;  // max |u_C − u_toolkit|, N·m
  int max_du_sample = -1;
  int status_mismatches = 0, fallback_mismatches = 0, iteration_mismatches = 0;
  int fallbacks = 0, clamped = 0;
  int active_samples = 0;  // samples whose final working set is not empty
  double max_slack = 0.0;
  double max_slack_diff = 0.0, max_cost_rel_diff = 0.0;
  int total_iterations_c = 0, max_iterations_c = 0;
};

// The toolkit's cascade, with the C runtime stepped beside its inner MPC.
class ShadowCascade final : public CascadeController {
 public:
  ShadowCascade(std::unique_ptr<CascadeController> inner, Comparison* out)
      : inner_(std::move(inner)), cascade_(dynamic_cast<MpcCascade&>(*inner_)), out_(out) {
    testing::FillMpcRuntimeData(cascade_.mpc(), &data_);
    if constexpr (kFloat) data_.qp_eps_abs = 1e-4f;  // float rounding of |Pz + q + Aᵀy|
    ampc_mpc_init(&c_, &data_);
  }
  std::string_view name() const override { return inner_->name(); }
  void Reset() override {
    inner_->Reset();
    ampc_mpc_reset(&c_);
  }
  CascadeOutput Step(const CascadeMeasurement& m) override {
    const CascadeOutput out = inner_->Step(m);
    const MpcStepReport& report = cascade_.mpc().mpc().report();
    const ampc_real y = static_cast<ampc_real>(m.theta);
    const ampc_real r = static_cast<ampc_real>(out.theta_ref);
    ampc_real u = 0;
    EXPECT_EQ(ampc_mpc_step(&c_, &y, &r, static_cast<ampc_real>(m.rho), &u), AMPC_MPC_OK);
    const ampc_mpc_diagnostics& d = *ampc_mpc_diag(&c_);
    Comparison& o = *out_;
    const double du = std::abs(static_cast<double>(u) - report.u(0));
    if (du > o.max_du) {
      o.max_du = du;
      o.max_du_sample = o.samples;
    }
    const bool toolkit_ok = report.fallback == MpcFallback::kNone;
    o.fallback_mismatches += (d.fallback == AMPC_MPC_FALLBACK_NONE) != toolkit_ok;
    o.status_mismatches += (d.qp_status == AMPC_QP_SOLVED) != (report.status == QpStatus::kSolved);
    o.iteration_mismatches += d.iterations != report.iterations;
    o.fallbacks += d.fallback != AMPC_MPC_FALLBACK_NONE;
    o.clamped += d.rho_clamped;
    if (toolkit_ok && d.fallback == AMPC_MPC_FALLBACK_NONE) {
      o.max_slack_diff =
          std::max(o.max_slack_diff, std::abs(static_cast<double>(d.slack) - report.slack));
      o.max_cost_rel_diff =
          std::max(o.max_cost_rel_diff, std::abs(static_cast<double>(d.cost) - report.cost) /
                                            std::max(1.0, std::abs(report.cost)));
    }
    o.active_samples += c_.qp.nact > 0;
    if (d.fallback == AMPC_MPC_FALLBACK_NONE) {
      o.max_slack = std::max(o.max_slack, static_cast<double>(d.slack));
    }
    o.total_iterations_c += d.iterations;
    o.max_iterations_c = std::max(o.max_iterations_c, d.iterations);
    ++o.samples;
    return out;
  }

 private:
  std::unique_ptr<CascadeController> inner_;
  MpcCascade& cascade_;
  Comparison* out_;
  ampc_mpc_data data_{};
  ampc_mpc c_{};
};

Comparison RunShadow(const StudyConfig& config, const Scenario& scenario) {
  ControllerContext context;
  context.plant = config.plant;
  context.ts = scenario.ts;
  context.torque_limit = scenario.torque_limit;
  Comparison cmp;
  ShadowCascade shadow(config.Settings("ampc_lqg").Build(context), &cmp);
  const ClosedLoopResult r = RunClosedLoop(config.plant, scenario, shadow, config.integration);
  EXPECT_FALSE(r.metrics.fell);
  EXPECT_EQ(static_cast<std::size_t>(cmp.samples), scenario.samples());
  return cmp;
}

void Print(const char* what, const Comparison& c) {
  std::printf(
      "%s (%s): %d samples, max |u_C - u_toolkit| = %.3g N·m (sample %d), max slack diff "
      "%.3g, max rel cost diff %.3g, fallbacks %d, rho clamped %d, QP status mismatches %d, "
      "iteration-count mismatches %d, C iterations: total %d, max %d; samples with active "
      "constraints %d, max slack %.3g\n",
      what, kFloat ? "float" : "double", c.samples, c.max_du, c.max_du_sample,
      c.max_slack_diff, c.max_cost_rel_diff, c.fallbacks, c.clamped, c.status_mismatches,
      c.iteration_mismatches, c.total_iterations_c, c.max_iterations_c, c.active_samples,
      c.max_slack);
}

TEST(MpcRuntimeTest, SizesOfTheExportedPaperController) {
  StudyConfig config;
  ControllerContext context;
  context.plant = config.plant;
  const std::unique_ptr<CascadeController> c = config.Settings("ampc_lqg").Build(context);
  const auto& mpc = dynamic_cast<const MpcCascade&>(*c).mpc();
  EXPECT_TRUE(testing::MpcRuntimeSizesOf(mpc) == testing::CompiledMpcRuntimeSizes());
  std::printf(
      "sizeof (%s): ampc_mpc_data %zu B (constant), ampc_mpc %zu B (state + workspace, of "
      "which ampc_qp %zu B)\n",
      kFloat ? "float" : "double", sizeof(ampc_mpc_data), sizeof(ampc_mpc), sizeof(ampc_qp));
  EXPECT_LE(sizeof(ampc_mpc_data) + sizeof(ampc_mpc), 16u * 1024u);
}

// The paper scenario (200 s, full plant, payload step at 100 s) as the study runs it.
TEST(MpcRuntimeTest, FollowsTheToolkitMpcOverThePaperScenario) {
  const StudyConfig config;
  const Comparison c = RunShadow(config, config.scenario);
  Print("paper scenario", c);
  if constexpr (kFloat) {
    EXPECT_LE(c.max_du, 0.05);  // float: stated, bounded loosely
  } else {
    EXPECT_LE(c.max_du, 1e-9);
    EXPECT_EQ(c.fallback_mismatches, 0);
    EXPECT_EQ(c.status_mismatches, 0);
  }
}

// Active constraints: position steps with a low torque limit (5 N·m) and a tight soft θ
// bound (0.03 rad) that the steps violate, over 20 s on the rigid plant with a payload
// step: torque bounds and slacks in the working set.
TEST(MpcRuntimeTest, FollowsTheToolkitMpcWithActiveConstraints) {
  StudyConfig config;
  Scenario s = config.scenario;
  s.duration = 20.0;
  s.plant = "rigid";
  s.torque_limit = 5.0;
  s.reference.points = {{0, 0}, {1, 1}, {8, -0.5}, {14, 0}};
  s.payload.points = {{0, 0}, {5, 0.2}};
  ampc::ControllerSettings settings = config.Settings("ampc_lqg");
  settings.SetNumber("theta_bound", 0.03);
  config.sections.insert_or_assign("ampc_lqg", settings);
  const Comparison c = RunShadow(config, s);
  Print("active constraints", c);
  if constexpr (kFloat) {
    EXPECT_LE(c.max_du, 0.05);
  } else {
    EXPECT_LE(c.max_du, 1e-9);
    EXPECT_EQ(c.fallback_mismatches, 0);
  }
}

}  // namespace
}  // namespace ampc
