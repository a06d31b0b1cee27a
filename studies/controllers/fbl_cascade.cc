#include "ampc/studies/controllers/fbl_cascade.h"

#include <memory>

#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ampc/core/systems/discretize.h"

namespace ampc {

void CartPendulumParameters::Validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("CartPendulumParameters: ") + name +
                                  " must be > 0");
    }
  };
  positive(cart_mass, "cart_mass");
  positive(mass, "mass");
  positive(length, "length");
  positive(wheel_radius, "wheel_radius");
  positive(gravity, "gravity");
}

LeanDynamics EvaluateLeanDynamics(const CartPendulumParameters& p, double theta,
                                  double theta_dot) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double total = p.cart_mass + p.mass;
  const double d = p.length * (p.mass * c * c - total) / c;
  LeanDynamics out;
  out.f =
      (-total * p.gravity * s / c + p.mass * p.length * s * theta_dot * theta_dot) / d;
  out.b = 1.0 / (p.wheel_radius * d);
  return out;
}

StateSpace LinearLeanModel(const CartPendulumParameters& p) {
  p.Validate();
  // θ̈ = ((M_e + m) g θ − τ / R) / (M_e l) at upright.
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0.0, 1.0, (p.cart_mass + p.mass) * p.gravity / (p.cart_mass * p.length), 0.0;
  b << 0.0, -1.0 / (p.cart_mass * p.length * p.wheel_radius);
  c << 1.0, 0.0;
  return MakeStateSpace(a, b, c);
}

void FblCascadeSettings::Validate() const {
  pendulum.Validate();
  if (!(k > 0.0)) throw std::invalid_argument("FblCascadeSettings: k must be > 0");
  if (!(alpha > 0.0))
    throw std::invalid_argument("FblCascadeSettings: alpha must be > 0");
  if (qn.size() != 1 && qn.size() != 2) {
    throw std::invalid_argument("FblCascadeSettings: qn must have 1 or 2 entries");
  }
  if ((qn.array() < 0.0).any()) throw std::invalid_argument("FblCascadeSettings: qn < 0");
  if (!(rn > 0.0)) throw std::invalid_argument("FblCascadeSettings: rn must be > 0");
  if (!(torque_limit > 0.0)) {
    throw std::invalid_argument("FblCascadeSettings: torque_limit must be > 0");
  }
  if (!(ts > 0.0)) throw std::invalid_argument("FblCascadeSettings: ts must be > 0");
}

namespace {

SteadyStateKalmanFilter MakeLeanFilter(const FblCascadeSettings& s) {
  s.Validate();
  const StateSpace model = DiscretizeZoh(LinearLeanModel(s.pendulum), s.ts);
  const Eigen::MatrixXd qn =
      s.qn.size() == 1 ? Eigen::MatrixXd(Eigen::MatrixXd::Identity(2, 2) * s.qn(0))
                       : Eigen::MatrixXd(s.qn.asDiagonal());
  return SteadyStateKalmanFilter(model, Eigen::MatrixXd::Identity(2, 2), qn,
                                 Eigen::MatrixXd::Constant(1, 1, s.rn));
}

}  // namespace

FblCascade::FblCascade(const FblCascadeSettings& settings)
    : settings_(settings),
      filter_(MakeLeanFilter(settings)),
      outer_(settings.outer_model, settings.ts, settings.outer),
      u_(Eigen::VectorXd::Zero(1)),
      y_(Eigen::VectorXd::Zero(1)) {}

CascadeOutput FblCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  y_(0) = m.theta;
  const Eigen::VectorXd& x = filter_.Correct(y_);
  // Keep the model evaluation inside its domain (cos θ > 0).
  const double theta = std::clamp(x(0), -1.2, 1.2);
  const double theta_dot = x(1);
  const double e = theta - out.theta_ref;
  const double v = -settings_.alpha * theta_dot - settings_.k * e;
  const LeanDynamics lean = EvaluateLeanDynamics(settings_.pendulum, theta, theta_dot);
  const double limit = settings_.torque_limit;
  out.torque = std::clamp((v - lean.f) / lean.b, -limit, limit);
  u_(0) = out.torque;
  filter_.Predict(u_);
  return out;
}

void FblCascade::Reset() {
  filter_.Reset(Eigen::VectorXd::Zero(2));
  outer_.Reset();
}

// The row of fbl_lqg. The paper's Table 5 gains (k = 10, α = 0.1: damping ratio 0.016)
// make the full plant fall at t ≈ 6 s; the defaults are a critically damped error at
// 10 rad/s (k = 100, α = 20), a Kalman filter with the sensor's variance, and the LQG
// position loop of lqg_lqg.
ControllerDefinition FblLqgController() {
  ControllerDefinition d;
  d.name = "fbl_lqg";
  d.label = "FBL/LQG";
  d.description = "feedback linearization of the lean dynamics, LQG position loop";
  d.settings.push_back(
      SearchDecades(NumberSetting("k", 100.0, "error stiffness, 1/s²").Positive(), 2));
  d.settings.push_back(
      SearchDecades(NumberSetting("alpha", 20.0, "error damping, 1/s").Positive(), 2));
  d.settings.push_back(SearchDecades(
      NumbersSetting("qn", {1.0, 100.0}, "lean filter process-noise variances (θ, θ̇)")
          .NonNegative(),
      3));
  d.settings.push_back(SearchDecades(
      NumberSetting("rn", 1e-6, "lean filter measurement-noise variance, rad²")
          .Positive(),
      3));
  AddLqgLoopFields("outer", DefaultLqgPositionLoop(), &d.settings);
  d.settings.push_back(
      NumberSetting("theta_ref_limit", 0.35, "|θ_ref| bound, rad").Positive());
  d.settings.push_back(GreyBoxFileSetting());
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    const DesignModels design = MakeDesignModels(c.plant, s.Text("lpv_file"));
    FblCascadeSettings f;
    f.pendulum = design.pendulum;
    f.k = s.Number("k");
    f.alpha = s.Number("alpha");
    f.qn = s.Vector("qn");
    f.rn = s.Number("rn");
    f.outer_model = design.outer;
    f.outer = LqgLoopFrom(s, "outer", s.Number("theta_ref_limit"));
    f.torque_limit = c.torque_limit;
    f.ts = c.ts;
    return std::unique_ptr<CascadeController>(std::make_unique<FblCascade>(f));
  };
  return d;
}

}  // namespace ampc
