// The row `nmpc`: the multiple-shooting NMPC (core/mpc/nmpc.h) on the plant row's own
// dynamics (Plant::Shooting), with an extended Kalman filter that estimates the state
// and a constant input disturbance (offset-free: the disturbance estimate is subtracted
// from the planned input).

#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/core/estimation/extended_kalman_filter.h"
#include "ampc/core/mpc/nmpc.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/generic_design.h"

namespace ampc {

namespace {

// Per sample: EKF update with y (outputs taken as linear about the equilibrium,
// y ≈ y_eq + C (x − x_eq): exact for outputs that are states), the state reference
// x_eq + δx_s of the steady-state target, the NMPC from x̂ at the measured parameters,
// u = sat(v − d̂) with v the NMPC's input and d̂ the disturbance estimate, EKF predict.
class GenericNmpc final : public SystemController {
 public:
  GenericNmpc(SystemContext context, generic::LinearDesign design,
              std::shared_ptr<const ShootingDynamics> prediction,
              std::shared_ptr<const ShootingDynamics> sample, const NmpcSettings& nmpc,
              const EkfSettings& ekf)
      : c_(std::move(context)),
        d_(std::move(design)),
        nmpc_(std::move(prediction), nmpc, c_.ts),
        ekf_(std::move(sample), ekf),
        y_offset_(d_.y_eq - d_.continuous.C * d_.x_eq) {
    Reset();
  }

  std::string_view name() const override { return "nmpc"; }

  const SystemControlOutput& Step(double /*t*/, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& scheduling) override {
    const Eigen::VectorXd p = generic::ScheduledParameters(c_, scheduling);
    const Eigen::VectorXd y_lin = y - y_offset_;
    if (!started_) {
      const Eigen::MatrixXd& C = d_.continuous.C;
      const Eigen::VectorXd s0 =
          d_.x_eq + C.completeOrthogonalDecomposition().solve(y_lin - C * d_.x_eq);
      ekf_.Initialize(s0);
      started_ = true;
    }
    ekf_.Update(y_lin);
    const Eigen::VectorXd target = d_.target * (r - d_.y_eq);
    const Eigen::VectorXd s_ref = d_.x_eq + target.head(d_.x_eq.size());
    const NmpcStepReport& report = nmpc_.Step(ekf_.state(), s_ref, v_prev_, p);
    v_prev_ = report.u;
    out_.u = generic::Saturate(report.u - ekf_.disturbance(), d_.u_min, d_.u_max);
    ekf_.Predict(out_.u, p);
    out_.has_qp = true;
    out_.qp_status = report.status;
    out_.qp_iterations = report.iterations;
    out_.qp_time_us = report.solve_time_s * 1e6;
    out_.cost = report.cost;
    out_.slack = report.slack;
    out_.fallback = report.fallback != MpcFallback::kNone;
    return out_;
  }

  void Reset() override {
    nmpc_.Reset();
    started_ = false;
    v_prev_ = d_.u_eq;
    out_ = SystemControlOutput{};
    out_.u = d_.u_eq;
  }

 private:
  SystemContext c_;
  generic::LinearDesign d_;
  NonlinearMpc nmpc_;
  InputDisturbanceEkf ekf_;
  Eigen::VectorXd y_offset_;
  Eigen::VectorXd v_prev_;
  bool started_ = false;
  SystemControlOutput out_;
};

}  // namespace

ControllerDefinition GenericNmpcController() {
  ControllerDefinition d;
  d.name = "nmpc";
  d.label = "NMPC";
  d.description =
      "nonlinear MPC by multiple shooting on the plant's own dynamics, EKF with input "
      "disturbance (any plant with a shooting model)";
  auto& f = d.settings;
  f.push_back(IntegerSetting("horizon", 40, "N, shooting intervals of one sample each")
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Search(10, 80));
  f.push_back(IntegerSetting("substeps", 2, "RK4 steps per interval")
                  .AtLeast(1)
                  .AtMost(kMaxSubsteps));
  f.push_back(SearchDecades(NumbersSetting("output_weight", {10.0},
                                           "weight per output (Q = diag(Cᵀ W_y C) + "
                                           "state_weight); one entry for all")
                                .NonNegative()
                                .AnyLength(),
                            2));
  f.push_back(SearchDecades(
      NumberSetting("state_weight", 1e-2, "weight added on every state").NonNegative(),
      2));
  f.push_back(
      NumberSetting("terminal_factor", 10.0, "Q_N = terminal_factor · Q").NonNegative());
  f.push_back(SearchDecades(NumbersSetting("input_weight", {0.0},
                                           "R per input, on the absolute input (not "
                                           "u − u_eq); one entry for all")
                                .NonNegative()
                                .AnyLength(),
                            1));
  f.push_back(SearchDecades(
      NumbersSetting("input_rate_weight", {0.1}, "R_Δ per input; one entry for all")
          .NonNegative()
          .AnyLength(),
      2));
  f.push_back(TextSetting("mode", "rti", {"ipopt", "rti"},
                          "ipopt: the NLP solved to convergence every sample; rti: one "
                          "Gauss–Newton SQP step per sample on a QP backend"));
  f.push_back(TextSetting("backend", "active_set", generic::AvailableQpBackends(),
                          "QP backend of the real-time iteration"));
  f.push_back(NumberSetting("tolerance", 1e-6, "Ipopt tolerance (tol)").Positive());
  f.push_back(IntegerSetting("max_iterations", 100, "Ipopt iterations per sample")
                  .AtLeast(1)
                  .AtMost(kMaxSolverIterations));
  f.push_back(
      NumberSetting("time_limit", 1.0, "wall-time limit per solve, s").Positive());
  f.push_back(SearchDecades(
      NumberSetting("ekf.state_noise", 1e-6, "EKF: variance of each state's noise")
          .Positive(),
      2));
  f.push_back(SearchDecades(NumberSetting("ekf.disturbance_noise", 1e-4,
                                          "EKF: variance of the input-disturbance "
                                          "increments")
                                .Positive(),
                            2));
  f.push_back(
      NumberSetting("ekf.measurement_noise", 1e-4, "EKF: variance of each output's noise")
          .Positive());
  d.build_system = [](const ControllerSettings& s, const SystemContext& c) {
    generic::LinearDesign design = generic::MakeLinearDesign(c);
    const Plant& plant = *c.plant;
    const int nx = plant.nx(), nu = plant.nu(), ny = plant.ny();
    const int substeps = s.Integer("substeps");
    std::shared_ptr<const ShootingDynamics> shooting;
    try {
      shooting = plant.Shooting(c.ts, substeps);
    } catch (const std::invalid_argument& e) {
      throw InputError(
          "", "controller nmpc",
          "plant " + plant.name() + " offers no shooting model: " + e.what());
    }
    const Eigen::VectorXd wy = generic::Expand(s, "output_weight", ny, "output");
    const Eigen::MatrixXd& C = design.continuous.C;
    NmpcSettings n;
    n.horizon = s.Integer("horizon");
    n.state_weight = (C.transpose() * wy.asDiagonal() * C).diagonal().array() +
                     s.Number("state_weight");
    n.terminal_weight = s.Number("terminal_factor") * n.state_weight;
    n.input_weight = generic::Expand(s, "input_weight", nu, "input");
    n.input_rate_weight = generic::Expand(s, "input_rate_weight", nu, "input");
    n.u_min = design.u_min;
    n.u_max = design.u_max;
    n.mode = s.Text("mode") == "ipopt" ? NmpcMode::kIpopt : NmpcMode::kRealTimeIteration;
    n.nlp.tolerance = s.Number("tolerance");
    n.nlp.max_iterations = s.Integer("max_iterations");
    n.nlp.time_limit_s = s.Number("time_limit");
    n.qp_backend = s.Text("backend");
    EkfSettings e;
    e.C = C;
    e.state_noise = Eigen::VectorXd::Constant(nx, s.Number("ekf.state_noise"));
    e.disturbance_noise =
        Eigen::VectorXd::Constant(nu, s.Number("ekf.disturbance_noise"));
    e.measurement_noise =
        Eigen::VectorXd::Constant(ny, s.Number("ekf.measurement_noise"));
    e.initial_variance = Eigen::VectorXd::Constant(nx + nu, 1e-2);
    return std::unique_ptr<SystemController>(
        std::make_unique<GenericNmpc>(c, std::move(design), shooting, shooting, n, e));
  };
  return d;
}

}  // namespace ampc
