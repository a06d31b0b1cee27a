// The C runtime of the adaptive MPC (codegen/runtime/ampc_mpc.c) against the toolkit's
// AdaptiveMpcController in the AMPC/LQG cascade, fed the same sequence: the paper
// scenario runs in the toolkit's closed loop with ampc_lqg, and at every sample the C
// runtime gets the inner MPC's inputs (θ measured, the outer loop's θ_ref, ρ) and its
// move is compared with the toolkit's. Compiled three times: in double (moves within
// 1e-9 N·m at every sample) and with AMPC_REAL=float (the largest difference reported)
// for ampc_lqg, and in double for mpc_lqg (a one-point grid: the fixed MPC).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include <dlfcn.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/mpc_cascade.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "mpc_runtime_data.h"
#include "run_command.h"

namespace ampc {
namespace {

constexpr bool kFloat = sizeof(ampc_real) == sizeof(float);
// The controller of the configuration compiled in: one grid point is the fixed MPC.
constexpr bool kAdaptive = AMPC_MPC_NGRID > 1;
constexpr const char* kController = kAdaptive ? "ampc_lqg" : "mpc_lqg";

// The inner MPC's inputs at one sample.
struct MpcInput {
  double y = 0.0, reference = 0.0, rho = 0.0;
};

struct RuntimeComparison {
  std::vector<MpcInput> inputs;  // what the toolkit's MPC was fed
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
  // With `drive`, the C runtime's move (clamped to the torque limit) is applied instead
  // of the toolkit's: the closed loop runs on the exported controller.
  ShadowCascade(std::unique_ptr<CascadeController> inner, RuntimeComparison* out,
                bool drive, double torque_limit)
      : inner_(std::move(inner)),
        cascade_(dynamic_cast<MpcCascade&>(*inner_)),
        out_(out),
        drive_(drive),
        torque_limit_(torque_limit) {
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
    out_->inputs.push_back({m.theta, out.theta_ref, m.rho});
    const ampc_real y = static_cast<ampc_real>(m.theta);
    const ampc_real r = static_cast<ampc_real>(out.theta_ref);
    ampc_real u = 0;
    EXPECT_EQ(ampc_mpc_step(&c_, &y, &r, static_cast<ampc_real>(m.rho), &u), AMPC_MPC_OK);
    const ampc_mpc_diagnostics& d = *ampc_mpc_diag(&c_);
    RuntimeComparison& o = *out_;
    const double du = std::abs(static_cast<double>(u) - report.u(0));
    if (du > o.max_du) {
      o.max_du = du;
      o.max_du_sample = o.samples;
    }
    const bool toolkit_ok = report.fallback == MpcFallback::kNone;
    o.fallback_mismatches += (d.fallback == AMPC_MPC_FALLBACK_NONE) != toolkit_ok;
    o.status_mismatches +=
        (d.qp_status == AMPC_QP_SOLVED) != (report.status == QpStatus::kSolved);
    o.iteration_mismatches += d.iterations != report.iterations;
    o.fallbacks += d.fallback != AMPC_MPC_FALLBACK_NONE;
    o.clamped += d.rho_clamped;
    if (toolkit_ok && d.fallback == AMPC_MPC_FALLBACK_NONE) {
      o.max_slack_diff = std::max(o.max_slack_diff,
                                  std::abs(static_cast<double>(d.slack) - report.slack));
      o.max_cost_rel_diff = std::max(o.max_cost_rel_diff,
                                     std::abs(static_cast<double>(d.cost) - report.cost) /
                                         std::max(1.0, std::abs(report.cost)));
    }
    o.active_samples += c_.qp.nact > 0;
    if (d.fallback == AMPC_MPC_FALLBACK_NONE) {
      o.max_slack = std::max(o.max_slack, static_cast<double>(d.slack));
    }
    o.total_iterations_c += d.iterations;
    o.max_iterations_c = std::max(o.max_iterations_c, d.iterations);
    ++o.samples;
    if (!drive_) return out;
    CascadeOutput driven = out;
    driven.torque = std::clamp(static_cast<double>(u), -torque_limit_, torque_limit_);
    return driven;
  }

 private:
  std::unique_ptr<CascadeController> inner_;
  MpcCascade& cascade_;
  RuntimeComparison* out_;
  bool drive_;
  double torque_limit_;
  ampc_mpc_data data_{};
  ampc_mpc_state c_{};
};

RuntimeComparison RunShadow(const StudyConfig& config, const Scenario& scenario,
                            bool drive = false, ClosedLoopResult* result = nullptr) {
  ControllerContext context;
  context.plant = config.plant;
  context.ts = scenario.ts;
  context.torque_limit = scenario.torque_limit;
  RuntimeComparison cmp;
  ShadowCascade shadow(config.Settings(kController).Build(context), &cmp, drive,
                       scenario.torque_limit);
  ClosedLoopResult r = RunClosedLoop(config.plant, scenario, shadow, config.integration);
  EXPECT_FALSE(r.metrics.fell);
  EXPECT_EQ(static_cast<std::size_t>(cmp.samples), scenario.samples());
  if (result != nullptr) *result = std::move(r);
  return cmp;
}

void Print(const char* what, const RuntimeComparison& c) {
  std::printf(
      "%s %s (%s): %d samples, max |u_C - u_toolkit| = %.3g N·m (sample %d), max slack "
      "diff "
      "%.3g, max rel cost diff %.3g, fallbacks %d, rho clamped %d, QP status mismatches "
      "%d, "
      "iteration-count mismatches %d, C iterations: total %d, max %d; samples with "
      "active "
      "constraints %d, max slack %.3g\n",
      kController, what, kFloat ? "float" : "double", c.samples, c.max_du,
      c.max_du_sample, c.max_slack_diff, c.max_cost_rel_diff, c.fallbacks, c.clamped,
      c.status_mismatches, c.iteration_mismatches, c.total_iterations_c,
      c.max_iterations_c, c.active_samples, c.max_slack);
}

TEST(MpcRuntimeTest, SizesOfTheExportedPaperController) {
  StudyConfig config;
  ControllerContext context;
  context.plant = config.plant;
  const std::unique_ptr<CascadeController> c =
      config.Settings(kController).Build(context);
  const auto& mpc = dynamic_cast<const MpcCascade&>(*c).mpc();
  EXPECT_TRUE(testing::MpcRuntimeSizesOf(mpc) == testing::CompiledMpcRuntimeSizes());
  std::printf(
      "%s sizeof (%s): ampc_mpc_data %zu B (constant), ampc_mpc_state %zu B (state + "
      "workspace, "
      "of "
      "which ampc_qp %zu B)\n",
      kController, kFloat ? "float" : "double", sizeof(ampc_mpc_data),
      sizeof(ampc_mpc_state), sizeof(ampc_qp));
  EXPECT_LE(sizeof(ampc_mpc_data) + sizeof(ampc_mpc_state), 16u * 1024u);
}

// The paper scenario (200 s, full plant, payload step at 100 s) as the study runs it.
TEST(MpcRuntimeTest, FollowsTheToolkitMpcOverThePaperScenario) {
  const StudyConfig config;
  const RuntimeComparison c = RunShadow(config, config.scenario);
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
  ampc::ControllerSettings settings = config.Settings(kController);
  settings.SetNumber("theta_bound", 0.03);
  config.sections.insert_or_assign(kController, settings);
  const RuntimeComparison c = RunShadow(config, s);
  Print("active constraints", c);
  if constexpr (kFloat) {
    EXPECT_LE(c.max_du, 0.05);
  } else {
    EXPECT_LE(c.max_du, 1e-9);
    EXPECT_EQ(c.fallback_mismatches, 0);
  }
}

// The closed loop run on the C runtime's moves (the toolkit's cascade supplies only the
// outer loop's θ_ref): against the toolkit's own run, torques at every sample and the
// metrics, to 1e-9 in double and within 1 % in float.
TEST(MpcRuntimeTest, DrivesThePaperScenario) {
  const StudyConfig config;
  ClosedLoopResult toolkit, exported;
  RunShadow(config, config.scenario, false, &toolkit);
  RunShadow(config, config.scenario, true, &exported);
  ASSERT_FALSE(exported.metrics.fell);
  ASSERT_EQ(exported.rows.size(), toolkit.rows.size());
  double max_du = 0.0;
  for (std::size_t k = 0; k < toolkit.rows.size(); ++k) {
    max_du = std::max(max_du, std::abs(exported.rows[k].u - toolkit.rows[k].u));
  }
  const RunMetrics& a = toolkit.metrics;
  const RunMetrics& b = exported.metrics;
  const auto rel = [](double x, double y) { return std::abs(x - y) / std::abs(y); };
  const double worst =
      std::max({rel(b.iae_x, a.iae_x), rel(b.ise_x, a.ise_x),
                rel(b.iae_theta, a.iae_theta), rel(b.ise_theta, a.ise_theta),
                rel(b.isci, a.isci), rel(b.payload_iae_x, a.payload_iae_x)});
  std::printf(
      "%s closed loop on the runtime (%s): max |tau_C - tau_toolkit| = %.3g N·m over %zu "
      "samples; IAE_x %.9g vs %.9g, ISE_x %.9g vs %.9g, IAE_theta %.9g vs %.9g, ISCI "
      "%.9g vs %.9g; largest relative metric difference %.3g\n",
      kController, kFloat ? "float" : "double", max_du, toolkit.rows.size(), b.iae_x,
      a.iae_x, b.ise_x, a.ise_x, b.iae_theta, a.iae_theta, b.isci, a.isci, worst);
  if constexpr (kFloat) {
    EXPECT_LE(worst, 0.01);
  } else {
    EXPECT_LE(max_du, 1e-9);
    EXPECT_LE(worst, 1e-9);
  }
}

// A recorded input sequence fed to a fresh AdaptiveMpcController and to the runtime, with
// what the closed loop never exercises: ρ swept beyond both ends of the grid (clamped), a
// QP iteration bound of 2 (failed solves: the shifted plan, then the held input), and a
// reset half-way.
TEST(MpcRuntimeTest, ReplaysWithClampingFallbacksAndReset) {
  StudyConfig config;
  Scenario s = config.scenario;
  s.duration = 20.0;
  s.plant = "rigid";
  s.torque_limit = 5.0;
  s.reference.points = {{0, 0}, {1, 1}, {8, -0.5}, {14, 0}};
  ampc::ControllerSettings settings = config.Settings(kController);
  settings.SetNumber("theta_bound", 0.03);
  if (kAdaptive) settings.SetText("outside_grid", "clamp");
  config.sections.insert_or_assign(kController, settings);
  const std::vector<MpcInput> inputs = RunShadow(config, s).inputs;

  ControllerContext context;
  context.plant = config.plant;
  context.ts = s.ts;
  context.torque_limit = s.torque_limit;
  const std::unique_ptr<CascadeController> built = settings.Build(context);
  AdaptiveMpcSettings st = dynamic_cast<const MpcCascade&>(*built).mpc().settings();
  st.solver.qp.max_iterations = 2;
  AdaptiveMpcController toolkit(
      MakeMpcPredictionModel(config.plant, kAdaptive
                                               ? settings.Numbers("rho_grid")
                                               : std::vector<double>{config.plant.rho()}),
      st);
  static ampc_mpc_data data;
  static ampc_mpc_state c;
  testing::FillMpcRuntimeData(toolkit, &data);
  ASSERT_EQ(data.clamp, kAdaptive ? 1 : 0);
  ASSERT_EQ(data.qp_max_iterations, 2);
  if constexpr (kFloat) data.qp_eps_abs = 1e-4f;
  ampc_mpc_init(&c, &data);
  toolkit.Reset();

  double max_du = 0.0;
  int fallbacks = 0, shifted = 0, held = 0, clamped = 0, mismatched_fallbacks = 0;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    if (k == inputs.size() / 2) {
      toolkit.Reset();
      ampc_mpc_reset(&c);
    }
    // ρ swept over 0.1 … 0.5 (a one-point model is used at its own ρ, as mpc_lqg does).
    const double rho =
        kAdaptive ? 0.1 + 0.4 * static_cast<double>(k % 400) / 400.0 : config.plant.rho();
    const MpcStepReport& report =
        toolkit.Step(Eigen::VectorXd::Constant(1, inputs[k].y), rho,
                     Eigen::MatrixXd::Constant(1, 1, inputs[k].reference));
    const ampc_real y = static_cast<ampc_real>(inputs[k].y);
    const ampc_real r = static_cast<ampc_real>(inputs[k].reference);
    ampc_real u = 0;
    EXPECT_EQ(ampc_mpc_step(&c, &y, &r, static_cast<ampc_real>(rho), &u), AMPC_MPC_OK);
    const ampc_mpc_diagnostics& d = *ampc_mpc_diag(&c);
    max_du = std::max(max_du, std::abs(static_cast<double>(u) - report.u(0)));
    const int expected = report.fallback == MpcFallback::kNone ? AMPC_MPC_FALLBACK_NONE
                         : report.fallback == MpcFallback::kShiftedPlan
                             ? AMPC_MPC_FALLBACK_SHIFTED
                             : AMPC_MPC_FALLBACK_HOLD;
    mismatched_fallbacks += d.fallback != expected;
    EXPECT_EQ(d.rho_clamped, report.rho_clamped ? 1 : 0) << "sample " << k;
    EXPECT_EQ(d.fallback_count, report.fallback_count) << "sample " << k;
    EXPECT_EQ(d.rho_clamped_count, report.rho_clamped_count) << "sample " << k;
    fallbacks += d.fallback != AMPC_MPC_FALLBACK_NONE;
    shifted += d.fallback == AMPC_MPC_FALLBACK_SHIFTED;
    held += d.fallback == AMPC_MPC_FALLBACK_HOLD;
    clamped += d.rho_clamped;
  }
  std::printf(
      "%s replay (%s): %zu samples, max |u_C - u_toolkit| = %.3g N·m; fallbacks %d "
      "(shifted "
      "plan %d, held input %d), fallback kind mismatches %d, rho clamped %d\n",
      kController, kFloat ? "float" : "double", inputs.size(), max_du, fallbacks, shifted,
      held, mismatched_fallbacks, clamped);
  EXPECT_GT(shifted, 0);
  EXPECT_GT(held, 0);
  EXPECT_EQ(clamped > 0, kAdaptive);
  if constexpr (!kFloat) {
    EXPECT_LE(max_du, 1e-9);
    EXPECT_EQ(mismatched_fallbacks, 0);
  }
}

#if !defined(AMPC_RUNTIME_FLOAT)  // the layout this test writes is double's
// What an exporter writes (MpcRuntimeSourcesOf: the config header and the data as a C
// initializer) compiles with the runtime as strict C99 into a shared library, holds the
// same bytes as the data filled in memory, and its runtime (dlopen) gives the same moves
// as the one linked here on the recorded paper-scenario sequence.
TEST(MpcRuntimeTest, GeneratedSourcesCompileAndRunAsTheFilledData) {
  namespace fs = std::filesystem;
  const StudyConfig config;
  ControllerContext context;
  context.plant = config.plant;
  const std::unique_ptr<CascadeController> built =
      config.Settings(kController).Build(context);
  const AdaptiveMpcController& mpc = dynamic_cast<const MpcCascade&>(*built).mpc();
  const testing::MpcRuntimeSources src =
      testing::MpcRuntimeSourcesOf(mpc, "ampc_generated");
  const fs::path dir =
      fs::temp_directory_path() / ("ampc_generated_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "ampc_config.h") << src.config_h;
  std::ofstream(dir / "ampc_mpc_data.c") << src.data_c;
  const fs::path runtime = fs::path(AMPC_TEST_DATA_DIR) / ".." / "codegen" / "runtime";
  std::string log;
  for (const char* precision : {"", " -DAMPC_REAL=float"}) {
    const std::string cc =
        "cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -fPIC -shared" +
        std::string(precision) + " -I" + dir.string() + " -I" + runtime.string() + " " +
        (dir / "ampc_mpc_data.c").string() + " " + (runtime / "ampc_mpc.c").string() +
        " " + (runtime / "ampc_qp_dense.c").string() + " -lm -o " +
        (dir / (*precision ? "libfloat.so" : "libdouble.so")).string();
    ASSERT_EQ(testing::RunCommand(cc, &log), 0) << cc << "\n" << log;
    EXPECT_EQ(log, "") << cc;
  }
  void* lib = dlopen((dir / "libdouble.so").c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  const auto* generated = static_cast<const ampc_mpc_data*>(dlsym(lib, "ampc_generated"));
  const auto init = reinterpret_cast<void (*)(ampc_mpc_state*, const ampc_mpc_data*)>(
      dlsym(lib, "ampc_mpc_init"));
  const auto step =
      reinterpret_cast<int (*)(ampc_mpc_state*, const ampc_real*, const ampc_real*,
                               ampc_real, ampc_real*)>(dlsym(lib, "ampc_mpc_step"));
  ASSERT_TRUE(generated != nullptr && init != nullptr && step != nullptr);
  static ampc_mpc_data filled;  // static: zeroed padding, as the compiled constant's
  testing::FillMpcRuntimeData(mpc, &filled);
  EXPECT_EQ(std::memcmp(generated, &filled, sizeof filled), 0);

  const std::vector<MpcInput> inputs = RunShadow(config, config.scenario).inputs;
  static ampc_mpc_state from_library, linked;
  init(&from_library, generated);
  ampc_mpc_init(&linked, &filled);
  double max_du = 0.0;
  for (const MpcInput& in : inputs) {
    const ampc_real y = static_cast<ampc_real>(in.y);
    const ampc_real r = static_cast<ampc_real>(in.reference);
    const ampc_real rho = static_cast<ampc_real>(in.rho);
    ampc_real u1 = 0, u2 = 0;
    step(&from_library, &y, &r, rho, &u1);
    ampc_mpc_step(&linked, &y, &r, rho, &u2);
    max_du = std::max(max_du, static_cast<double>(std::abs(u1 - u2)));
  }
  std::printf(
      "%s generated sources: %zu samples, max |u_library - u_linked| = %.3g N·m\n",
      kController, inputs.size(), max_du);
  EXPECT_LE(max_du, 1e-12);
  dlclose(lib);
  fs::remove_all(dir);
}
#endif  // !AMPC_RUNTIME_FLOAT

}  // namespace
}  // namespace ampc
