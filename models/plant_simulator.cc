#include "ampc/models/plant_simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace ampc {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;

Dopri5Settings DopriFor(const SimulatorSettings& s) {
  Dopri5Settings d = s.dopri;
  d.max_step = s.dt;
  return d;
}

}  // namespace

const char* ToString(IntegratorKind kind) {
  return kind == IntegratorKind::kRk4 ? "rk4" : "rk45";
}

IntegratorKind ParseIntegratorKind(const std::string& name) {
  if (name == "rk4") return IntegratorKind::kRk4;
  if (name == "rk45") return IntegratorKind::kRk45;
  throw std::invalid_argument("unknown integrator '" + name + "' (expected rk4 or rk45)");
}

void SensorNoise::Validate() const {
  if (!(std::isfinite(sigma_x) && sigma_x >= 0.0)) {
    throw std::invalid_argument("sigma_x: must be finite and >= 0");
  }
  if (!(std::isfinite(sigma_theta) && sigma_theta >= 0.0)) {
    throw std::invalid_argument("sigma_theta: must be finite and >= 0");
  }
}

void SimulatorSettings::Validate() const {
  if (!(std::isfinite(ts) && ts > 0.0)) throw std::invalid_argument("ts: must be > 0");
  if (!(std::isfinite(dt) && dt > 0.0 && dt <= ts * (1.0 + 1e-12))) {
    throw std::invalid_argument("dt: must be in (0, ts]");
  }
  if (!(fallen_angle > 0.0)) throw std::invalid_argument("fallen_angle: must be > 0");
  dopri.Validate();
  noise.Validate();
}

PlantSimulator::PlantSimulator(const PlantParameters& params,
                               const SimulatorSettings& settings,
                               const JointState& initial, const HeldSchedule& payload)
    : params_(params),
      settings_(settings),
      schedule_(payload),
      dopri_((settings.Validate(), DopriFor(settings))),
      noise_stream_(settings.noise.seed),
      fell_at_(std::numeric_limits<double>::quiet_NaN()) {
  schedule_.Validate("payload");
  for (const auto& [t, kg] : schedule_.points) {
    if (kg < 0.0) throw std::invalid_argument("payload: a mass is negative");
  }
  params_.payload = schedule_.At(0.0);
  params_.Validate();
  switch (settings_.plant) {
    case PlantFidelity::kFull:
      x_ = FullModel::FromJoints(initial, params_);
      break;
    case PlantFidelity::kRigid:
      x_ = RigidModel::FromJoints(initial, params_);
      break;
    case PlantFidelity::kPendulum:
      x_ = PendulumModel::FromJoints(initial, params_);
      break;
  }
  if (!x_.allFinite()) throw std::invalid_argument("initial: state must be finite");
  if (std::abs(ThetaCog()) > settings_.fallen_angle) {
    fallen_ = true;
    fell_at_ = 0.0;
  }
}

double PlantSimulator::Saturate(double u) const {
  return std::clamp(u, -params_.torque_limit, params_.torque_limit);
}

template <typename Model>
void PlantSimulator::Advance(double t0, double t1, double u) {
  const PlantParameters& p = params_;
  const auto f = [&p, u](double t, const ModelVector<double>& x) {
    return Model::template Derivative<double>(t, x, u, p);
  };
  if (settings_.integrator == IntegratorKind::kRk4) {
    steps_ += IntegrateRk4(f, t0, t1, &x_, settings_.dt);
  } else {
    const long before = dopri_.stats().accepted;
    dopri_.Integrate(f, t0, t1, &x_);
    steps_ += dopri_.stats().accepted - before;
  }
}

void PlantSimulator::Step(double torque_command) {
  Step(torque_command, 0.0, torque_command);
}

void PlantSimulator::Step(double held_torque, double switch_offset,
                          double torque_command) {
  if (fallen_) throw std::logic_error("PlantSimulator::Step: the robot has fallen");
  const double held = Saturate(held_torque);
  const double u_new = Saturate(torque_command);
  const double t_end = static_cast<double>(sample_index_ + 1) * settings_.ts;
  double t = t_;
  // The switch instant, when it falls strictly inside the sample.
  const double t_switch = t_ + switch_offset;
  const bool splits = switch_offset > 0.0 && t_switch < t_end;
  const bool held_all = switch_offset > 0.0 && !splits;
  // Split at every payload change inside (t, t_end], and at the switch.
  while (t < t_end) {
    double next = t_end;
    for (std::size_t i = 1; i < schedule_.points.size(); ++i) {
      const double tc = schedule_.points[i].first;
      if (tc > t && tc < next) next = tc;
    }
    if (splits && t_switch > t && t_switch < next) next = t_switch;
    const double u = held_all || (splits && next <= t_switch) ? held : u_new;
    switch (settings_.plant) {
      case PlantFidelity::kFull:
        Advance<FullModel>(t, next, u);
        break;
      case PlantFidelity::kRigid:
        Advance<RigidModel>(t, next, u);
        break;
      case PlantFidelity::kPendulum:
        Advance<PendulumModel>(t, next, u);
        break;
    }
    t = next;
    const double m = schedule_.At(t);
    if (m != params_.payload) {
      params_.payload = m;
      dopri_.Reset();  // A discontinuity in f: start the step control afresh.
    } else if (splits && t == t_switch && held != u_new) {
      dopri_.Reset();  // The torque steps here: the same.
    }
  }
  ++sample_index_;
  t_ = t_end;
  if (!x_.allFinite())
    throw std::runtime_error("PlantSimulator: the state became non-finite");
  if (std::abs(ThetaCog()) > settings_.fallen_angle) {
    fallen_ = true;
    fell_at_ = t_;
  }
}

double PlantSimulator::ThetaCog() const {
  switch (settings_.plant) {
    case PlantFidelity::kFull:
      return FullModel::ThetaCog<double>(x_, params_);
    case PlantFidelity::kRigid:
      return RigidModel::ThetaCog<double>(x_, params_);
    case PlantFidelity::kPendulum:
      return PendulumModel::ThetaCog<double>(x_, params_);
  }
  return 0.0;
}

PlantMeasurement PlantSimulator::Measure() {
  const std::uint64_t a = noise_stream_();
  const std::uint64_t b = noise_stream_();
  const double u1 = (static_cast<double>(a >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  PlantMeasurement m;
  m.t = t_;
  m.x = x_(0) + settings_.noise.sigma_x * r * std::cos(kTwoPi * u2);
  m.theta_cog = ThetaCog() + settings_.noise.sigma_theta * r * std::sin(kTwoPi * u2);
  return m;
}

PlantSample PlantSimulator::Sample() const {
  PlantSample s;
  s.t = t_;
  s.theta_cog = ThetaCog();
  s.payload = params_.payload;
  switch (settings_.plant) {
    case PlantFidelity::kFull:
      s.joints = FullModel::ToJoints(x_, params_);
      break;
    case PlantFidelity::kRigid:
      s.joints = RigidModel::ToJoints(x_, params_);
      break;
    case PlantFidelity::kPendulum:
      s.joints = PendulumModel::ToJoints(x_, params_);
      break;
  }
  return s;
}

}  // namespace ampc
