#include "ampc/studies/controllers/cascade_design.h"

#include <algorithm>
#include <cmath>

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
