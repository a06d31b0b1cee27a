#include "ampc/core/pid_cascade.h"

#include <algorithm>
#include <stdexcept>

namespace ampc {

namespace {

PidSettings WithLoopLimits(PidSettings s, double limit, double ts) {
  s.output_min = -limit;
  s.output_max = limit;
  s.ts = ts;
  return s;
}

}  // namespace

PidCascadeSettings PidCascadeSettings::Paper() {
  PidCascadeSettings s;
  s.inner.kp = -77.306;
  s.inner.ki = -8.721;
  s.inner.kd = -28.862;
  s.inner.derivative_filter_s = 0.01;
  s.outer.kp = 0.426;
  s.outer.ki = 0.02;
  s.outer.kd = 1.319;
  s.outer.derivative_filter_s = 0.01;
  return s;
}

void PidCascadeSettings::Validate() const {
  if (!(theta_ref_limit > 0.0)) {
    throw std::invalid_argument("PidCascadeSettings: theta_ref_limit must be > 0");
  }
  if (!(torque_limit > 0.0)) {
    throw std::invalid_argument("PidCascadeSettings: torque_limit must be > 0");
  }
  if (!(outer_output_scale > 0.0)) {
    throw std::invalid_argument("PidCascadeSettings: outer_output_scale must be > 0");
  }
  WithLoopLimits(inner, torque_limit, ts).Validate();
  WithLoopLimits(outer, theta_ref_limit / outer_output_scale, ts).Validate();
}

PidCascade::PidCascade(const PidCascadeSettings& settings)
    : settings_((settings.Validate(), settings)),
      outer_(WithLoopLimits(settings.outer,
                            settings.theta_ref_limit / settings.outer_output_scale,
                            settings.ts)),
      inner_(WithLoopLimits(settings.inner, settings.torque_limit, settings.ts)) {}

CascadeOutput PidCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = settings_.outer_output_scale * outer_.Step(m.x_ref, m.x);
  out.torque = inner_.Step(out.theta_ref, m.theta);
  return out;
}

void PidCascade::Reset() {
  outer_.Reset();
  inner_.Reset();
}

}  // namespace ampc
