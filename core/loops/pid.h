#pragma once

/// @file
/// A discrete PID controller with a filtered derivative and anti-windup, as the paper's
/// cascaded PID/PID scheme (§IV) uses on both loops.

#include <limits>

namespace ampc {

/// Gains and options of a PidController. Units follow the loop: for error e in E and
/// output in U, kp is U/E, ki is U/(E·s), kd is U·s/E.
struct PidSettings {
  double kp = 0.0;  ///< Proportional gain.
  double ki = 0.0;  ///< Integral gain.
  double kd = 0.0;  ///< Derivative gain.
  /// Time constant of the first-order derivative filter, s (≥ 0; 0 = unfiltered).
  double derivative_filter_s = 0.0;
  /// Output limits (applied to the controller's output); the integrator is protected
  /// from winding up against them by back-calculation.
  ///@{
  double output_min = -std::numeric_limits<double>::infinity();
  double output_max = std::numeric_limits<double>::infinity();
  ///@}
  /// Back-calculation gain, 1/s (≥ 0): the integrator state moves by
  /// ts·kt·(u_saturated − u_unsaturated) per step. 0 = use 1/ts·0.5 (fast unwinding).
  double anti_windup_gain = 0.0;
  /// Take the derivative of the measurement (−y) instead of the error, which avoids
  /// derivative kicks on reference steps.
  bool derivative_on_measurement = true;
  double ts = 0.01;  ///< Sample time, s (> 0).

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Discrete PID, backward-Euler integral and filtered derivative:
/// @f[ u_k = k_p e_k + I_k + D_k,\quad
///     D_k = \frac{T_f}{T_f + T_s} D_{k-1} + \frac{k_d}{T_f + T_s}(s_k - s_{k-1}) @f]
/// with s = e (or −y when the derivative is on the measurement), and
/// @f[ I_{k+1} = I_k + T_s\,(k_i e_k + k_t (\mathrm{sat}(u_k) - u_k)) @f].
class PidController {
 public:
  /// @throws std::invalid_argument for invalid settings.
  explicit PidController(const PidSettings& settings);

  /// One sample: reference r, measurement y; returns the saturated output.
  double Step(double reference, double measurement);

  /// The output before saturation at the last Step.
  double unsaturated_output() const { return unsaturated_; }

  /// Clears the integrator and the derivative filter.
  void Reset();

  const PidSettings& settings() const { return settings_; }  ///< As constructed.

 private:
  PidSettings settings_;
  double integral_ = 0.0;
  double derivative_ = 0.0;
  double previous_signal_ = 0.0;
  bool first_ = true;
  double unsaturated_ = 0.0;
};

}  // namespace ampc
