#include "ampc/studies/controllers/mpc_cascade.h"

#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/models/cog.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"

#include <algorithm>

namespace ampc {

namespace {

AdaptiveMpcSettings WithTorqueLimit(AdaptiveMpcSettings s, double limit, double ts) {
  s.ts = ts;
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -limit);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, limit);
  return s;
}

}  // namespace

MpcCascade::MpcCascade(const MpcCascadeSettings& settings)
    : name_(settings.name),
      torque_limit_(settings.torque_limit),
      fixed_rho_(settings.schedule
                     ? std::optional<double>()
                     : std::optional<double>(settings.model.points().front().rho)),
      mpc_(std::make_unique<AdaptiveMpcController>(
          settings.model,
          WithTorqueLimit(settings.mpc, settings.torque_limit, settings.ts))),
      estimator_(settings.estimator ? std::optional<PayloadEstimator>(*settings.estimator)
                                    : std::nullopt),
      outer_(settings.outer_model, settings.ts, settings.outer),
      y_(Eigen::VectorXd::Zero(1)),
      reference_(Eigen::MatrixXd::Zero(1, 1)) {}

CascadeOutput MpcCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  y_(0) = m.theta;
  reference_(0, 0) = out.theta_ref;
  double rho = fixed_rho_.value_or(m.rho);
  if (estimator_) {
    rho = estimator_->Update(m.x, m.theta, last_torque_);
    out.rho_hat = rho;
  }
  const MpcStepReport& report = mpc_->Step(y_, rho, reference_);
  out.torque = std::clamp(report.u(0), -torque_limit_, torque_limit_);
  last_torque_ = out.torque;
  out.has_qp = true;
  out.qp_status = report.status;
  out.qp_iterations = report.iterations;
  out.qp_time_us = report.solve_time_s * 1e6;
  out.cost = report.cost;
  out.slack = report.slack;
  out.fallback = report.fallback != MpcFallback::kNone;
  out.rho_clamped = report.rho_clamped;
  return out;
}

const QpProblem* MpcCascade::last_qp() const {
  const QpProblem& qp = mpc_->mpc().qp_solver().problem();
  return qp.n() > 0 ? &qp : nullptr;
}

void MpcCascade::Reset() {
  mpc_->Reset();
  outer_.Reset();
  if (estimator_) estimator_->Reset();
  last_torque_ = 0.0;
}

PayloadEstimatorSettings MakePayloadEstimatorSettings(const PlantParameters& plant,
                                                      double rho_lo, double rho_hi,
                                                      double ts) {
  PayloadEstimatorSettings e;
  e.ts = ts;
  e.base_mass = plant.effective_base_mass();
  e.wheel_radius = plant.wheel_radius;
  constexpr int kTablePoints = 17;  // m·l(ρ) is near affine: 17 points are exact to 1e-6
  for (int i = 0; i < kTablePoints; ++i) {
    PlantParameters p = plant;
    const double rho = rho_lo + (rho_hi - rho_lo) * i / (kTablePoints - 1);
    p.payload = p.PayloadFor(rho);  // may be < 0 below m_{n-1}: arithmetic
    const CenterOfGravity<double> cog = LockedArmCenterOfGravity(p);
    e.rho.push_back(rho);
    e.mass.push_back(cog.mass);
    e.moment.push_back(cog.mass * cog.length);
    e.angle.push_back(cog.angle);
  }
  e.initial_rho = std::clamp(plant.rho(), rho_lo, rho_hi);
  return e;
}

namespace {

// The fields of the MPC cascades (paper Table 8 horizons, weights chosen for this plant:
// MATLAB's defaults w_y = 1, w_Δu = 0.1 let the robot fall at t ≈ 1 s, w_y = 100
// balances it, w_y ≥ 1000 chatters on the sensor noise).
ControllerDefinition MpcRow(bool adaptive, bool estimate = false) {
  ControllerDefinition d;
  auto& f = d.settings;
  f.push_back(IntegerSetting("prediction_horizon", 10, "p, samples")
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Search(4, 20));
  f.push_back(IntegerSetting("control_horizon", 2, "m, samples")
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Search(1, 5));
  f.push_back(SearchDecades(
      NumberSetting("output_weight", 100.0, "w^y on θ (rad)").NonNegative(), 3));
  f.push_back(SearchDecades(
      NumberSetting("input_weight", 0.0, "w^u on τ (N·m)").NonNegative(), 1));
  f.push_back(SearchDecades(
      NumberSetting("input_rate_weight", 0.1, "w^Δu on Δτ (N·m)").NonNegative(), 3));
  f.push_back(
      NumberSetting("theta_bound", 0.5, "soft output bound |θ| ≤ theta_bound, rad")
          .Positive());
  f.push_back(SearchDecades(
      NumberSetting("slack_weight", 1e5, "ρ_ε, weight of the output slack").Positive(),
      3));
  f.push_back(
      SearchDecades(NumberSetting("state_noise", 1e-4,
                                  "TVKF: variance of the noise on each plant state")
                        .Positive(),
                    3));
  f.push_back(SearchDecades(NumberSetting("disturbance_noise", 1e-2,
                                          "TVKF: variance of the disturbance increments")
                                .Positive(),
                            3));
  f.push_back(SearchDecades(NumberSetting("measurement_noise", 1e-6,
                                          "TVKF: variance of the θ measurement, rad²")
                                .Positive(),
                            3));
  std::vector<std::string> backends;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.available) backends.push_back(info.id);
  }
  f.push_back(
      TextSetting("backend", "active_set", backends, "QP backend (ampc solvers)"));
  f.push_back(TextSetting("formulation", "condensed",
                          {"condensed", "sparse", "stagewise"}, "MPC formulation"));
  f.push_back(
      NumberSetting("qp_tolerance", 1e-9,
                    "absolute QP tolerance (moves agree across backends to 1e-6 N·m)")
          .Positive());
  f.push_back(TextSetting("lpv_file", "", {},
                          "LPV model file (ampc linearize or ampc identify) the MPC "
                          "predicts with, instead of the analytic pendulum (a relative "
                          "path is taken from the configuration file's folder; rho_grid "
                          "is then the file's)")
                  .MayBeEmpty()
                  .FilePath());
  if (adaptive) {
    f.push_back(NumbersSetting("rho_grid", {0.2, 0.3, 0.4}, "LPV grid of ρ, kg")
                    .NonNegative()
                    .AnyLength());
    f.push_back(TextSetting("outside_grid", "error", {"error", "clamp"},
                            "ρ outside the grid: stop with an error, or use the nearest "
                            "end point's model (each such sample is counted)"));
    f.push_back(TextSetting("discretization", "interpolate", {"interpolate", "exact"},
                            "model at ρ(k): the grid's ZOH-discretized models "
                            "interpolated (no matrix exponential per sample), or the "
                            "interpolated continuous model discretized exactly every "
                            "sample (docs/performance.md: the difference)"));
  }
  if (estimate) {
    f.push_back(SearchDecades(NumberSetting("estimator.memory", 10.0,
                                            "ρ estimator: forgetting time constant, s")
                                  .Positive(),
                              1));
    f.push_back(NumberSetting("estimator.prior_weight", 1e-6,
                              "ρ estimator: weight of the prior ρ̂ = nominal ρ, "
                              "(kg·m/kg)²·samples")
                    .Positive());
    f.push_back(NumberSetting("estimator.sigma_x", 1e-4,
                              "ρ estimator: standard deviation of the x measurement, m")
                    .NonNegative());
    f.push_back(
        NumberSetting("estimator.sigma_theta", 1e-3,
                      "ρ estimator: standard deviation of the θ_cog measurement, rad")
            .NonNegative());
    f.push_back(NumberSetting("estimator.max_std", 0.05,
                              "ρ estimator: ρ̂ moves only while its standard deviation "
                              "is at most this, kg")
                    .Positive());
    f.push_back(NumberSetting("estimator.jump_threshold", 0.015,
                              "ρ estimator: a θ_cog sample this far off the line through "
                              "the two before is a jump of the mass distribution, rad")
                    .Positive());
    f.push_back(NumberSetting("estimator.jump_model_std", 0.02,
                              "ρ estimator: standard deviation added to the estimate a "
                              "jump's size gives (what the locked-arm table misses), kg")
                    .NonNegative());
  }
  AddLqgLoopFields("outer", DefaultLqgPositionLoop(), &f);
  f.push_back(NumberSetting("theta_ref_limit", 0.35, "|θ_ref| bound, rad").Positive());
  d.validate = [adaptive, estimate](const ControllerSettings& s) {
    if (s.Integer("control_horizon") > s.Integer("prediction_horizon")) {
      throw InputError("", "control_horizon", "must not exceed prediction_horizon");
    }
    if (!adaptive) return;
    const std::vector<double>& g = s.Numbers("rho_grid");
    for (std::size_t i = 1; i < g.size(); ++i) {
      if (!(g[i] > g[i - 1])) throw InputError("", "rho_grid", "must be increasing");
    }
    if (estimate && g.size() < 2 && s.Text("lpv_file").empty()) {
      throw InputError("", "rho_grid",
                       "needs at least two points: the estimate is kept within the grid");
    }
  };
  d.build = [adaptive, estimate](const ControllerSettings& s,
                                 const ControllerContext& c) {
    const DesignModels design = MakeDesignModels(c.plant);
    MpcCascadeSettings m;
    m.name = s.name();
    const std::string& path = s.Text("lpv_file");
    if (path.empty()) {
      m.model = MakeMpcPredictionModel(
          c.plant, adaptive ? s.Numbers("rho_grid") : std::vector<double>{c.plant.rho()});
    } else {
      m.model = MpcPredictionModelFromFile(path, c.ts);
      if (!adaptive) m.model = FixedPointOf(m.model, c.plant.rho(), path);
    }
    // A one-point model (e.g. identified from a log whose payload never changed) is
    // not scheduled: it is used whatever ρ.
    m.schedule = adaptive && m.model.points().size() > 1;
    AdaptiveMpcSettings& a = m.mpc;
    a = AdaptiveMpcSettings::PaperTable8();
    a.mpc.prediction_horizon = s.Integer("prediction_horizon");
    a.mpc.control_horizon = s.Integer("control_horizon");
    a.mpc.output_weight = Eigen::MatrixXd::Constant(1, 1, s.Number("output_weight"));
    a.mpc.input_weight = Eigen::MatrixXd::Constant(1, 1, s.Number("input_weight"));
    a.mpc.input_rate_weight =
        Eigen::MatrixXd::Constant(1, 1, s.Number("input_rate_weight"));
    a.mpc.y_min = Eigen::VectorXd::Constant(1, -s.Number("theta_bound"));
    a.mpc.y_max = Eigen::VectorXd::Constant(1, s.Number("theta_bound"));
    a.mpc.y_min_soft = {true};
    a.mpc.y_max_soft = {true};
    a.mpc.slack_weight = s.Number("slack_weight");
    a.disturbance_inputs = {1};
    a.state_noise =
        Eigen::MatrixXd::Identity(m.model.nx(), m.model.nx()) * s.Number("state_noise");
    a.disturbance_noise = Eigen::MatrixXd::Constant(1, 1, s.Number("disturbance_noise"));
    a.measurement_noise = Eigen::MatrixXd::Constant(1, 1, s.Number("measurement_noise"));
    a.extrapolation = adaptive && s.Text("outside_grid") == "clamp"
                          ? Extrapolation::kClamp
                          : Extrapolation::kError;
    a.discretization = adaptive && s.Text("discretization") == "exact"
                           ? LpvDiscretization::kExact
                           : LpvDiscretization::kInterpolateDiscrete;
    a.solver.backend = s.Text("backend");
    a.solver.qp.eps_abs = s.Number("qp_tolerance");
    ParseMpcFormulation(s.Text("formulation"), &a.solver.formulation);
    m.outer_model = design.outer;
    m.outer = LqgLoopFrom(s, "outer", s.Number("theta_ref_limit"));
    m.torque_limit = c.torque_limit;
    m.ts = c.ts;
    if (estimate) {
      const std::vector<LpvPoint>& points = m.model.points();
      if (points.size() < 2) {
        throw InputError("", "lpv_file",
                         "the estimated payload needs a model of at least two grid "
                         "points (the estimate is kept within the grid)");
      }
      PayloadEstimatorSettings e = MakePayloadEstimatorSettings(
          c.plant, points.front().rho, points.back().rho, c.ts);
      e.memory = s.Number("estimator.memory");
      e.prior_weight = s.Number("estimator.prior_weight");
      e.sigma_x = s.Number("estimator.sigma_x");
      e.sigma_theta = s.Number("estimator.sigma_theta");
      e.jump_threshold = s.Number("estimator.jump_threshold");
      e.max_std = s.Number("estimator.max_std");
      e.jump_model_std = s.Number("estimator.jump_model_std");
      m.estimator = e;
    }
    return std::unique_ptr<CascadeController>(std::make_unique<MpcCascade>(m));
  };
  return d;
}

}  // namespace

// The row of ampc_lqg: the MPC on the LPV model of the pendulum over rho_grid,
// interpolated at every sample with the measured ρ.
ControllerDefinition AmpcLqgController() {
  ControllerDefinition d = MpcRow(true);
  d.name = "ampc_lqg";
  d.label = "AMPC/LQG";
  d.description = "adaptive MPC on the LPV lean model scheduled on ρ, LQG position loop";
  return d;
}

// The row of ampc_est_lqg: ampc_lqg scheduled on its own estimate of ρ (the payload
// estimator of payload_estimator.h) instead of the told value.
ControllerDefinition AmpcEstLqgController() {
  ControllerDefinition d = MpcRow(true, true);
  d.name = "ampc_est_lqg";
  d.label = "AMPC/LQG (estimated ρ)";
  d.description =
      "adaptive MPC on the LPV lean model scheduled on an estimate of ρ from the "
      "momentum balance (bias-compensated RLS), LQG position loop";
  return d;
}

// The row of mpc_lqg: the same MPC on the single local model at the design plant's
// nominal ρ, not adapted (what adaptation buys).
ControllerDefinition MpcLqgController() {
  ControllerDefinition d = MpcRow(false);
  d.name = "mpc_lqg";
  d.label = "MPC/LQG (fixed model)";
  d.description = "MPC on the lean model at the nominal ρ, LQG position loop";
  return d;
}

}  // namespace ampc
