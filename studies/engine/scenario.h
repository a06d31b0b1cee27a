#pragma once

/// @file
/// A closed-loop scenario (the study configuration's `scenario:` section): duration,
/// sample time, plant fidelity, initial posture, position reference and payload
/// schedules (held between breakpoints), sensor noise, torque limit.

#include <cstdint>
#include <string>
#include <vector>

#include "ampc/common/held_schedule.h"
#include "ampc/models/plant_simulator.h"

namespace ampc {

/// The scenario a study runs each controller on.
struct Scenario {
  double duration = 200.0;     ///< s, > 0.
  double ts = 0.01;            ///< Control sample time, s, > 0, divides duration.
  std::string plant = "full";  ///< "full" or "rigid".
  /// Initial joint angles θ₀…θ_{n−1}, degrees: one per link of the plant (the arm's
  /// servos then drive it to the plant's set points).
  std::vector<double> initial_deg = {-10.0, 10.0, 10.0, 10.0};
  HeldSchedule reference{{{0, 0}, {10, 1}, {50, 0}, {120, 1}, {160, 0}}};  ///< x_ref, m.
  HeldSchedule payload{{{0, 0}, {100, 0.2}}};  ///< Payload mass, kg.
  SensorNoise noise;                           ///< Seeded sensor noise on x and θ_cog.
  double torque_limit = 15.0;                  ///< |τ_w| limit, N·m, > 0.

  /// Number of control samples N = duration / ts.
  std::size_t samples() const;

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;

  bool operator==(const Scenario&) const = default;  ///< Field by field.
};

/// The `paper` scenario: 200 s, two 1 m position steps, payload 0 → 0.2 kg at 100 s.
Scenario PaperScenario();

}  // namespace ampc
