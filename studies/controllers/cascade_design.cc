#include "ampc/studies/controllers/cascade_design.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/core/systems/analysis.h"
#include "ampc/core/systems/lpv_file.h"

#include "ampc/models/cog.h"
#include "ampc/models/robot_linearization.h"

namespace ampc {

DesignModels MakeDesignModels(const PlantParameters& params) {
  const CenterOfGravity<double> cog = LockedArmCenterOfGravity(params);
  DesignModels d;
  d.pendulum.cart_mass = params.effective_base_mass();
  d.pendulum.mass = cog.mass;
  d.pendulum.length = cog.length;
  d.pendulum.wheel_radius = params.wheel_radius;
  d.pendulum.gravity = params.gravity;
  d.inner = LinearLeanModel(d.pendulum);
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0.0, 1.0, 0.0, 0.0;
  b << 0.0, params.gravity;
  c << 1.0, 0.0;
  d.outer = MakeStateSpace(a, b, c);
  return d;
}

DesignModels MakeDesignModels(const PlantParameters& params,
                              const std::string& lpv_file) {
  DesignModels d = MakeDesignModels(params);
  if (lpv_file.empty()) return d;
  d.pendulum = GreyBoxPendulumFromFile(lpv_file, params.rho(), params);
  d.inner = LinearLeanModel(d.pendulum);
  return d;
}

CartPendulumParameters GreyBoxPendulumFromFile(const std::string& path, double rho,
                                               const PlantParameters& params) {
  const LpvFile file = ReadLpvFile(path);
  if (file.parameter != "rho") {
    throw InputError(
        path, "parameter",
        "the design schedules on rho (mass of the last link + payload, kg); the file's "
        "parameter is '" +
            file.parameter + "'");
  }
  static const char* const kNames[] = {"total_mass", "mass_length", "inertia"};
  struct Identified {
    double rho;
    Eigen::Vector3d q;  // M_t, m l, J
  };
  std::vector<Identified> points;
  for (const LpvFilePoint& p : file.points) {
    Identified id{p.rho, Eigen::Vector3d::Zero()};
    bool all = true;
    for (int i = 0; i < 3; ++i) {
      const auto it = p.fit.find(kNames[i]);
      all = all && it != p.fit.end();
      if (it != p.fit.end()) id.q(i) = it->second;
    }
    if (all) points.push_back(id);
  }
  if (points.empty()) {
    throw InputError(path, "points[].fit",
                     "no grey-box parameters (total_mass, mass_length, inertia): this "
                     "cascade is designed on the virtual pendulum's physical parameters; "
                     "identify them with `ampc identify --model greybox` (the MPC "
                     "cascades take any LPV model)");
  }
  Eigen::Vector3d q = points.front().q;
  if (points.size() > 1) {
    if (rho < points.front().rho || rho > points.back().rho) {
      std::ostringstream m;
      m << "the nominal rho " << rho << " kg of the design plant is outside the grid ["
        << points.front().rho << ", " << points.back().rho
        << "] kg of the identified points";
      throw InputError(path, "grid", m.str());
    }
    std::size_t k = 1;
    while (k + 1 < points.size() && points[k].rho < rho) ++k;
    const Identified& a = points[k - 1];
    const Identified& b = points[k];
    const double w = (rho - a.rho) / (b.rho - a.rho);
    q = (1.0 - w) * a.q + w * b.q;
  }
  CartPendulumParameters p;
  p.wheel_radius = params.wheel_radius;
  p.gravity = params.gravity;
  if (q(1) > 0.0 && q(2) > 0.0) {
    p.length = q(2) / q(1);
    p.mass = q(1) / p.length;
    p.cart_mass = q(0) - p.mass;
  }
  if (!(p.length > 0.0 && p.mass > 0.0 && p.cart_mass > 0.0) || !q.allFinite()) {
    std::ostringstream m;
    m << "the identified parameters at rho = " << rho << " kg (M_t = " << q(0)
      << " kg, m l = " << q(1) << " kg*m, J = " << q(2)
      << " kg*m^2) are not a pendulum on a cart (need m l > 0, J > 0, M_t > (m l)^2/J)";
    throw InputError(path, "points[].fit", m.str());
  }
  return p;
}

SettingSpec GreyBoxFileSetting() {
  return TextSetting("lpv_file", "", {},
                     "grey-box LPV model file (ampc identify --model greybox) whose "
                     "identified pendulum the lean loop is designed on at the nominal "
                     "payload, instead of the analytic one (a relative path is taken "
                     "from the configuration file's folder)")
      .MayBeEmpty()
      .FilePath();
}

LpvModel MakeMpcPredictionModel(const PlantParameters& params,
                                const std::vector<double>& rho_grid) {
  const RobotLpvGrid grid = BuildLpvGrid(PlantFidelity::kPendulum, params, rho_grid);
  std::vector<LpvPoint> points;
  for (const LpvPoint& pt : grid.continuous.points()) {
    const StateSpace& c = pt.model;
    Eigen::MatrixXd b(c.nx(), 2);
    b << c.B, c.B;  // the unmeasured disturbance enters like the torque
    points.push_back(
        {pt.rho,
         MakeStateSpace(c.A, b, c.C.row(kThetaCogOutput), Eigen::MatrixXd::Zero(1, 2)),
         pt.x_op,
         {}});
  }
  return LpvModel(grid.continuous.parameter_name(), std::move(points));
}

namespace {

std::string Seconds(double v) { return SignificantText(v, 10) + " s"; }

}  // namespace

LpvModel MpcPredictionModelFromFile(const std::string& path, double ts) {
  const LpvFile file = ReadLpvFile(path);
  if (file.parameter != "rho") {
    throw InputError(path, "parameter",
                     "the controller schedules on rho (mass of the last link + payload, "
                     "kg); the file's "
                     "parameter is '" +
                         file.parameter + "'");
  }
  if (file.nu() != 1) {
    throw InputError(path, "inputs",
                     "the models have " + std::to_string(file.nu()) +
                         " inputs; the controller's model has one, the wheel torque");
  }
  if (!file.inputs.empty() && file.inputs[0] != "tau_w" && file.inputs[0] != "u") {
    throw InputError(path, "inputs",
                     "the input is '" + file.inputs[0] +
                         "'; the controller's is the wheel torque (tau_w or u)");
  }
  int row = -1;
  for (int i = 0; i < static_cast<int>(file.outputs.size()); ++i) {
    const std::string& name = file.outputs[static_cast<size_t>(i)];
    if (name == "theta_cog" || name == "theta_meas") row = i;
  }
  if (row < 0 && file.outputs.empty() && file.ny() == 1) row = 0;
  if (row < 0) {
    throw InputError(path, "outputs",
                     "no output named theta_cog (or theta_meas) among " +
                         std::to_string(file.ny()) +
                         " (the MPC predicts the lean angle θ_cog)");
  }
  const bool same_ts = std::abs(file.ts - ts) <= 1e-9 * ts;
  if (!(same_ts && file.HasDiscrete()) && !file.HasContinuous()) {
    throw InputError(path, "ts",
                     "the models are discrete at " + Seconds(file.ts) +
                         " and not all have a continuous form; the controller runs at " +
                         Seconds(ts));
  }
  const bool discrete = same_ts && file.HasDiscrete();
  std::vector<LpvPoint> points;
  for (size_t i = 0; i < file.points.size(); ++i) {
    const LpvFilePoint& p = file.points[i];
    const StateSpace& m = discrete ? *p.discrete : *p.continuous;
    if (m.D(row, 0) != 0.0) {
      throw InputError(
          path,
          "points[" + std::to_string(i) + (discrete ? "].discrete.D" : "].continuous.D"),
          "the torque feeds through to theta_cog; the MPC needs D = 0");
    }
    // What the controller needs of each model: every mode that is not stable reached
    // by the torque (its MPC), every growing one seen in theta_cog (its estimator). An
    // unstable point is fine (the robot's are).
    const std::string at = "points[" + std::to_string(i) + "]";
    const std::string rho_text = "the model at rho = " + SignificantText(p.rho, 6) + " ";
    if (!IsStabilizable(m.A, m.B, discrete)) {
      throw InputError(path, at,
                       rho_text +
                           "is not stabilizable: a mode that is not stable is not "
                           "reached by the torque, so no controller stabilizes it");
    }
    // A mode on the boundary theta_cog does not show (the position's double
    // integrator: the outer loop's) is not the MPC's; a growing one would leave its
    // state estimate growing unseen.
    if (!GrowingModesObservable(m.A, m.C.row(row), discrete)) {
      throw InputError(path, at,
                       rho_text +
                           "is not detectable: an unstable mode does not show in "
                           "theta_cog, so no estimator tracks it");
    }
    Eigen::MatrixXd b(m.nx(), 2);
    b << m.B, m.B;  // the unmeasured disturbance enters like the torque
    points.push_back(
        {p.rho,
         MakeStateSpace(m.A, b, m.C.row(row), Eigen::MatrixXd::Zero(1, 2), m.ts),
         p.x_op,
         {}});
  }
  return LpvModel("rho", std::move(points));
}

LpvModel FixedPointOf(const LpvModel& model, double rho, const std::string& path) {
  const std::vector<double> g = model.grid();
  if (g.size() > 1 && (rho < g.front() || rho > g.back())) {
    std::ostringstream m;
    m << "the nominal rho " << rho << " kg of the design plant is outside the grid ["
      << g.front() << ", " << g.back() << "] kg";
    throw InputError(path, "grid", m.str());
  }
  const LpvPoint& nearest = model.points().front();
  return LpvModel(model.parameter_name(),
                  {{rho, model.At(rho, Extrapolation::kClamp), nearest.x_op, {}}});
}

SettingSpec SearchDecades(SettingSpec spec, double decades) {
  std::vector<double> values = spec.kind == SettingKind::kNumbers
                                   ? spec.numbers
                                   : std::vector<double>{spec.number};
  const double lo = *std::min_element(values.begin(), values.end());
  const double hi = *std::max_element(values.begin(), values.end());
  const double f = std::pow(10.0, decades);
  if (lo > 0.0) return spec.Search(lo / f, hi * f, true);
  if (hi < 0.0) return spec.Search(lo * f, hi / f, true);
  return spec.Search(std::min(lo, 0.0), std::max(hi, 1.0));
}

void AddLqgLoopFields(const std::string& prefix, const LqgLoopSettings& d,
                      std::vector<SettingSpec>* fields) {
  const auto list = [](const Eigen::VectorXd& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  const std::string p = prefix + ".";
  fields->push_back(SearchDecades(
      NumbersSetting(p + "q", list(d.q), "state weights, one per design-model state")
          .NonNegative(),
      3));
  fields->push_back(SearchDecades(
      NumberSetting(p + "qi", d.qi, "weight of the integral of the tracking error")
          .NonNegative(),
      3));
  fields->push_back(
      SearchDecades(NumberSetting(p + "r", d.r, "input weight").Positive(), 3));
  fields->push_back(SearchDecades(
      NumbersSetting(p + "qn", list(d.qn), "Kalman process-noise variances, per state")
          .NonNegative(),
      3));
  fields->push_back(SearchDecades(
      NumberSetting(p + "rn", d.rn, "Kalman measurement-noise variance").Positive(), 3));
}

LqgLoopSettings LqgLoopFrom(const ControllerSettings& s, const std::string& prefix,
                            double limit) {
  const std::string p = prefix + ".";
  LqgLoopSettings l;
  l.q = s.Vector(p + "q");
  l.qi = s.Number(p + "qi");
  l.r = s.Number(p + "r");
  l.qn = s.Vector(p + "qn");
  l.rn = s.Number(p + "rn");
  l.output_limit = limit;
  return l;
}

}  // namespace ampc
