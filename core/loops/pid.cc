#include "ampc/core/loops/pid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ampc {

void PidSettings::Validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("PidSettings: " + what);
  };
  if (!std::isfinite(kp) || !std::isfinite(ki) || !std::isfinite(kd)) {
    fail("kp, ki and kd must be finite");
  }
  if (!(derivative_filter_s >= 0.0)) fail("derivative_filter_s must be >= 0");
  if (!(output_min < output_max)) fail("output_min must be < output_max");
  if (!(anti_windup_gain >= 0.0)) fail("anti_windup_gain must be >= 0");
  if (!(ts > 0.0) || !std::isfinite(ts)) fail("ts must be > 0");
}

PidController::PidController(const PidSettings& settings) : settings_(settings) {
  settings_.Validate();
}

double PidController::Step(double reference, double measurement) {
  const PidSettings& s = settings_;
  const double error = reference - measurement;
  const double signal = s.derivative_on_measurement ? -measurement : error;
  if (first_) {
    previous_signal_ = signal;
    first_ = false;
  }
  const double tf = s.derivative_filter_s;
  derivative_ =
      (tf / (tf + s.ts)) * derivative_ + s.kd / (tf + s.ts) * (signal - previous_signal_);
  previous_signal_ = signal;
  unsaturated_ = s.kp * error + integral_ + derivative_;
  const double output = std::clamp(unsaturated_, s.output_min, s.output_max);
  const double kt = s.anti_windup_gain > 0.0 ? s.anti_windup_gain : 0.5 / s.ts;
  integral_ += s.ts * (s.ki * error + kt * (output - unsaturated_));
  return output;
}

void PidController::Reset() {
  integral_ = 0.0;
  derivative_ = 0.0;
  previous_signal_ = 0.0;
  first_ = true;
  unsaturated_ = 0.0;
}

}  // namespace ampc
