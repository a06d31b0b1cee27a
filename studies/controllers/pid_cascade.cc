#include "ampc/studies/controllers/pid_cascade.h"

#include <memory>
#include <numbers>
#include <string>
#include <tuple>

#include "ampc/studies/controllers/builtin_controllers_internal.h"
#include "ampc/studies/controllers/cascade_design.h"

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

// The row of pid_pid. The paper's gains (PidCascadeSettings::Paper) balance the full
// plant but settle only the first position step, and after the payload step the robot
// runs 12 m off before it returns; the defaults are stiffer gains that settle every step
// and recover from the payload step (studies/paper_study.yaml says both).
ControllerDefinition PidPidController() {
  ControllerDefinition d;
  d.name = "pid_pid";
  d.label = "PID/PID";
  d.description =
      "PID on the position error makes θ_ref, PID on the lean error the torque";
  for (const auto& [loop, kp, ki, kd, unit] :
       {std::tuple{"inner", -200.0, -300.0, -20.0, "N·m/rad"},
        std::tuple{"outer", 3.0, 0.3, 6.0, "deg/m"}}) {
    const std::string p = std::string(loop) + ".";
    d.settings.push_back(SearchDecades(
        NumberSetting(p + "kp", kp, std::string("proportional gain, ") + unit), 1));
    d.settings.push_back(SearchDecades(NumberSetting(p + "ki", ki, "integral gain"), 1));
    d.settings.push_back(
        SearchDecades(NumberSetting(p + "kd", kd, "derivative gain"), 1));
    d.settings.push_back(NumberSetting(p + "derivative_filter_s", 0.01,
                                       "derivative filter time constant, s")
                             .NonNegative());
    d.settings.push_back(NumberSetting(p + "anti_windup_gain", 0.0,
                                       "back-calculation gain, 1/s (0: 0.5/ts)")
                             .NonNegative());
    d.settings.push_back(FlagSetting(p + "derivative_on_measurement", true,
                                     "differentiate the measurement, not the error"));
  }
  d.settings.push_back(NumberSetting("outer_output_scale", std::numbers::pi / 180.0,
                                     "rad per outer-loop output unit (π/180: degrees)")
                           .Positive());
  d.settings.push_back(
      NumberSetting("theta_ref_limit", 0.35, "|θ_ref| bound, rad").Positive());
  d.build = [](const ControllerSettings& s, const ControllerContext& c) {
    PidCascadeSettings p;
    for (PidSettings* loop : {&p.inner, &p.outer}) {
      const std::string k = loop == &p.inner ? "inner." : "outer.";
      loop->kp = s.Number(k + "kp");
      loop->ki = s.Number(k + "ki");
      loop->kd = s.Number(k + "kd");
      loop->derivative_filter_s = s.Number(k + "derivative_filter_s");
      loop->anti_windup_gain = s.Number(k + "anti_windup_gain");
      loop->derivative_on_measurement = s.Flag(k + "derivative_on_measurement");
    }
    p.outer_output_scale = s.Number("outer_output_scale");
    p.theta_ref_limit = s.Number("theta_ref_limit");
    p.ts = c.ts;
    p.torque_limit = c.torque_limit;
    return std::unique_ptr<CascadeController>(std::make_unique<PidCascade>(p));
  };
  return d;
}

}  // namespace ampc
