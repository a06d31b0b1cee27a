#pragma once

/// @file
/// The paper's PID/PID cascade (§IV): PID on the position error makes θ_ref, PID on the
/// lean error makes the wheel torque.

#include <numbers>

#include "ampc/core/loops/pid.h"
#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// Settings of PidCascade. The paper's gains (§IV) are the defaults; following the
/// spec's note on units, the inner loop works in rad and N·m and the outer loop's output
/// is read in degrees (θ_ref = outer_output_scale · PID_x output, scale π/180).
struct PidCascadeSettings {
  PidSettings inner;  ///< On e_θ = θ_ref − θ (rad) → torque (N·m).
  PidSettings outer;  ///< On e_x = x_ref − x (m) → θ_ref / outer_output_scale.
  double outer_output_scale = std::numbers::pi / 180.0;  ///< rad per outer-output unit.
  double theta_ref_limit = 0.35;                         ///< |θ_ref| bound, rad (> 0).
  double torque_limit = 15.0;                            ///< |torque| bound, N·m (> 0).
  double ts = 0.01;  ///< Sample time of both loops, s.

  /// The paper's gains: Kp1 = −77.306, Ki1 = −8.721, Kd1 = −28.862 (inner),
  /// Kp2 = 0.426, Ki2 = 0.02, Kd2 = 1.319 (outer), derivative filters 0.01 s.
  static PidCascadeSettings Paper();

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// PID/PID cascade controller.
class PidCascade final : public CascadeController {
 public:
  /// @throws std::invalid_argument for invalid settings.
  explicit PidCascade(const PidCascadeSettings& settings);

  std::string_view name() const override { return "pid_pid"; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;

  const PidCascadeSettings& settings() const { return settings_; }  ///< As constructed.
  const PidController& outer() const { return outer_; }  ///< Position loop (with limits).
  const PidController& inner() const { return inner_; }  ///< Lean loop (with limits).

 private:
  PidCascadeSettings settings_;
  PidController outer_;
  PidController inner_;
};

}  // namespace ampc
