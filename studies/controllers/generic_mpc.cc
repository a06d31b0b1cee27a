// The rows `mpc` and `ampc`: the offset-free linear MPC of AdaptiveMpcController (input
// disturbances as integrated white noise, time-varying Kalman filter) on the plant's
// linearization: at its equilibrium (mpc), or an LPV model of linearizations over a
// stepping parameter, interpolated at the measured value every sample (ampc).

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/common/limits.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/models/plants/plant_lpv.h"
#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"
#include "ampc/studies/controllers/generic_design.h"

namespace ampc {

namespace {

// The MPC in deviation variables around the nominal equilibrium: δy = y − y_eq, the
// reference r − y_eq, u = u_eq + δu. The LPV points' models all act in that frame; what
// a point's own equilibrium differs by is an input offset the disturbance estimate
// takes up.
class GenericMpc final : public SystemController {
 public:
  GenericMpc(std::string name, const LpvModel& model, AdaptiveMpcSettings settings,
             generic::LinearDesign design, int schedule_index, double fixed_rho)
      : name_(std::move(name)),
        mpc_(model, std::move(settings)),
        d_(std::move(design)),
        schedule_index_(schedule_index),
        fixed_rho_(fixed_rho),
        reference_(d_.y_eq.size(), 1) {
    Reset();
  }

  std::string_view name() const override { return name_; }

  const SystemControlOutput& Step(double /*t*/, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& scheduling) override {
    double rho = fixed_rho_;
    if (schedule_index_ >= 0) {
      if (schedule_index_ >= scheduling.size()) {
        throw std::invalid_argument(name_ + ": no scheduling value was given");
      }
      rho = scheduling(schedule_index_);
    }
    reference_.col(0) = r - d_.y_eq;
    const MpcStepReport& report = mpc_.Step(y - d_.y_eq, rho, reference_);
    out_.u = generic::Saturate(d_.u_eq + report.u, d_.u_min, d_.u_max);
    out_.has_qp = true;
    out_.qp_status = report.status;
    out_.qp_iterations = report.iterations;
    out_.qp_time_us = report.solve_time_s * 1e6;
    out_.cost = report.cost;
    out_.slack = report.slack;
    out_.fallback = report.fallback != MpcFallback::kNone;
    out_.schedule_clamped = report.rho_clamped;
    return out_;
  }

  void Reset() override {
    mpc_.Reset();
    out_ = SystemControlOutput{};
    out_.u = d_.u_eq;
  }

 private:
  std::string name_;
  AdaptiveMpcController mpc_;
  generic::LinearDesign d_;
  int schedule_index_;
  double fixed_rho_;
  Eigen::MatrixXd reference_;
  SystemControlOutput out_;
};

// The grid of the scheduling parameter `spec` at nominal value `v`: `offsets` scaled by
// |v| (1 for v = 0) and added to v, or the values themselves (`absolute`), clipped into
// the parameter's valid range, sorted, repeats dropped.
std::vector<double> ScheduleGrid(const PlantParameterSpec& spec, double v,
                                 const std::vector<double>& values, bool absolute) {
  const double scale = v != 0.0 ? std::abs(v) : 1.0;
  double lo = spec.min;
  if (spec.min_exclusive) lo = spec.min + 1e-6 * std::max(1.0, std::abs(spec.min));
  std::vector<double> grid;
  for (double g : values) {
    double x = absolute ? g : v + g * scale;
    x = std::clamp(x, lo, spec.max);
    grid.push_back(x);
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(
      std::unique(
          grid.begin(), grid.end(),
          [](double a, double b) {
            return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
          }),
      grid.end());
  return grid;
}

// Points of `model` with B = [B_u, B_u(:, 0 … nd−1)]: the first nd inputs also enter as
// unmeasured input disturbances (nd = min(nu, ny), so that the augmented model stays
// observable).
LpvModel WithInputDisturbances(const LpvModel& model, int nd) {
  std::vector<LpvPoint> points = model.points();
  for (LpvPoint& p : points) {
    const int nu = p.model.nu();
    Eigen::MatrixXd B(p.model.nx(), nu + nd);
    B << p.model.B, p.model.B.leftCols(nd);
    p.model.B = B;
    p.model.D = Eigen::MatrixXd::Zero(p.model.ny(), nu + nd);
  }
  return LpvModel(model.parameter_name(), std::move(points));
}

ControllerDefinition GenericMpcRow(bool adaptive) {
  ControllerDefinition d;
  auto& f = d.settings;
  f.push_back(IntegerSetting("prediction_horizon", 40, "p, samples")
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Search(10, 80));
  f.push_back(IntegerSetting("control_horizon", 10, "m, samples")
                  .AtLeast(1)
                  .AtMost(kMaxHorizon)
                  .Search(2, 20));
  f.push_back(SearchDecades(
      NumbersSetting("output_weight", {10.0}, "w^y per output; one entry for all")
          .NonNegative()
          .AnyLength(),
      2));
  f.push_back(SearchDecades(NumbersSetting("input_weight", {0.0},
                                           "w^u per input on u − u_eq; one entry for all")
                                .NonNegative()
                                .AnyLength(),
                            1));
  f.push_back(SearchDecades(
      NumbersSetting("input_rate_weight", {0.1}, "w^Δu per input; one entry for all")
          .NonNegative()
          .AnyLength(),
      2));
  f.push_back(SearchDecades(
      NumberSetting("state_noise", 1e-4, "Kalman: variance of the noise on each state")
          .Positive(),
      2));
  f.push_back(
      SearchDecades(NumberSetting("disturbance_noise", 1e-3,
                                  "Kalman: variance of the input-disturbance increments")
                        .Positive(),
                    2));
  f.push_back(SearchDecades(
      NumberSetting("measurement_noise", 1e-4, "Kalman: variance of each output's noise")
          .Positive(),
      2));
  f.push_back(TextSetting("backend", "active_set", generic::AvailableQpBackends(),
                          "QP backend (ampc solvers)"));
  f.push_back(TextSetting("formulation", "condensed",
                          {"condensed", "sparse", "stagewise"}, "MPC formulation"));
  f.push_back(NumberSetting("qp_tolerance", 1e-9, "absolute QP tolerance").Positive());
  if (adaptive) {
    f.push_back(TextSetting("schedule", "", {},
                            "the stepping parameter of the plant the model is scheduled "
                            "on (empty: the plant's first stepping parameter)")
                    .MayBeEmpty());
    f.push_back(NumbersSetting("grid", {-0.5, -0.25, 0.0, 0.5, 1.0},
                               "LPV grid: offsets from the nominal value in units of "
                               "|nominal| (1 for a nominal 0), clipped into the "
                               "parameter's valid range (grid_absolute: the values)")
                    .AnyLength());
    f.push_back(FlagSetting("grid_absolute", false,
                            "grid lists the parameter's values themselves"));
    f.push_back(TextSetting("outside_grid", "clamp", {"error", "clamp"},
                            "a scheduling value outside the grid: stop with an error, or "
                            "use the nearest end point's model (counted)"));
  }
  d.validate = [](const ControllerSettings& s) {
    if (s.Integer("control_horizon") > s.Integer("prediction_horizon")) {
      throw InputError("", "control_horizon", "must not exceed prediction_horizon");
    }
  };
  d.build_system = [adaptive](const ControllerSettings& s, const SystemContext& c) {
    generic::LinearDesign design = generic::MakeLinearDesign(c);
    const Plant& plant = *c.plant;
    const int nu = plant.nu(), ny = plant.ny(), nx = plant.nx();
    LpvModel model;
    int schedule_index = -1;
    if (adaptive) {
      std::string name = s.Text("schedule");
      const auto& specs = plant.parameters();
      std::vector<std::string> stepping;
      for (const PlantParameterSpec& p : specs) {
        if (p.steps) stepping.push_back(p.name);
      }
      if (stepping.empty()) {
        throw InputError("", "schedule",
                         "plant " + plant.name() + " has no stepping parameter");
      }
      if (name.empty()) name = stepping.front();
      if (generic::IndexOf(stepping, name) < 0) {
        std::string list;
        for (const std::string& n : stepping) list += (list.empty() ? "" : ", ") + n;
        throw InputError("", "schedule",
                         "'" + name + "' is not a stepping parameter of plant " +
                             plant.name() + " (stepping: " + list + ")");
      }
      schedule_index = generic::IndexOf(c.scheduling_names, name);
      if (schedule_index < 0) {
        throw InputError("", "schedule",
                         "'" + name + "' is not among the loop's scheduling values");
      }
      int pi = 0;
      for (std::size_t i = 0; i < specs.size(); ++i) {
        if (specs[i].name == name) pi = static_cast<int>(i);
      }
      std::vector<double> grid =
          ScheduleGrid(specs[static_cast<std::size_t>(pi)], c.parameters(pi),
                       s.Numbers("grid"), s.Flag("grid_absolute"));
      if (!s.Flag("grid_absolute")) {
        // The relative grid keeps only values at which the plant has an equilibrium
        // (a payload beyond the thrust a quadrotor has cannot hover).
        std::vector<double> kept;
        for (double v : grid) {
          Eigen::VectorXd q = c.parameters;
          q(pi) = v;
          try {
            (void)plant.Equilibrium(q);
            kept.push_back(v);
          } catch (const std::invalid_argument&) {
          }
        }
        grid = kept;
      }
      try {
        model = LinearizeOverParameter(plant, c.parameters, name, grid);
      } catch (const std::invalid_argument& e) {
        throw InputError("", "grid", e.what());
      }
    } else {
      model = LpvModel("nominal", {LinearizeAtEquilibrium(plant, c.parameters, 0.0)});
    }
    const int nd = std::min(nu, ny);
    model = WithInputDisturbances(model, nd);
    AdaptiveMpcSettings a;
    a.ts = c.ts;
    a.mpc.prediction_horizon = s.Integer("prediction_horizon");
    a.mpc.control_horizon = s.Integer("control_horizon");
    a.mpc.output_weight = generic::Expand(s, "output_weight", ny, "output");
    a.mpc.input_weight = generic::Expand(s, "input_weight", nu, "input");
    a.mpc.input_rate_weight = generic::Expand(s, "input_rate_weight", nu, "input");
    a.mpc.u_min = design.u_min - design.u_eq;
    a.mpc.u_max = design.u_max - design.u_eq;
    a.disturbance_inputs.clear();
    for (int i = 0; i < nd; ++i) a.disturbance_inputs.push_back(nu + i);
    a.state_noise = s.Number("state_noise") * Eigen::MatrixXd::Identity(nx, nx);
    a.disturbance_noise =
        s.Number("disturbance_noise") * Eigen::MatrixXd::Identity(nd, nd);
    a.measurement_noise =
        s.Number("measurement_noise") * Eigen::MatrixXd::Identity(ny, ny);
    a.extrapolation = adaptive && s.Text("outside_grid") == "error"
                          ? Extrapolation::kError
                          : Extrapolation::kClamp;
    a.solver.backend = s.Text("backend");
    a.solver.qp.eps_abs = s.Number("qp_tolerance");
    ParseMpcFormulation(s.Text("formulation"), &a.solver.formulation);
    return std::unique_ptr<SystemController>(std::make_unique<GenericMpc>(
        s.name(), model, std::move(a), std::move(design), schedule_index, 0.0));
  };
  return d;
}

}  // namespace

ControllerDefinition GenericMpcController() {
  ControllerDefinition d = GenericMpcRow(false);
  d.name = "mpc";
  d.label = "MPC";
  d.description =
      "offset-free linear MPC on the plant's linearization at its equilibrium (any "
      "plant)";
  return d;
}

ControllerDefinition GenericAmpcController() {
  ControllerDefinition d = GenericMpcRow(true);
  d.name = "ampc";
  d.label = "AMPC";
  d.description =
      "offset-free adaptive MPC on the LPV model of the plant's linearizations over a "
      "stepping parameter, scheduled on its measured value (any plant)";
  return d;
}

}  // namespace ampc
