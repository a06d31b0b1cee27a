#pragma once

/// @file
/// A closed-loop scenario (spec/paper-study.md, "Scenario paper"; spec/interfaces.md,
/// "Study configuration"): duration, sample time, plant fidelity, initial posture,
/// position reference and payload schedules (held between breakpoints), sensor noise,
/// torque limit.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace ampc {

/// A piecewise-constant schedule: value_i holds from t_i until t_{i+1}.
struct HeldSchedule {
  std::vector<std::pair<double, double>> points;  ///< (t s, value), t increasing.

  /// The value at time t (the first point's value before the first breakpoint).
  double At(double t) const;

  /// @throws std::invalid_argument naming `what` when empty or not increasing in t.
  void Validate(const std::string& what) const;
};

/// Sensor noise of the scenario (plant.md, Sensors).
struct ScenarioNoise {
  std::uint64_t seed = 1;     ///< Seed of the noise generator.
  double sigma_x = 1e-4;      ///< Standard deviation of the position measurement, m.
  double sigma_theta = 1e-3;  ///< Standard deviation of the θ_cog measurement, rad.
};

/// The scenario a study runs each controller on.
struct Scenario {
  double duration = 200.0;     ///< s, > 0.
  double ts = 0.01;            ///< Control sample time, s, > 0, divides duration.
  std::string plant = "full";  ///< "full" or "rigid".
  std::array<double, 4> initial_deg = {-10.0, 10.0, 10.0, 10.0};  ///< θ₀…θ₃, degrees.
  HeldSchedule reference{{{0, 0}, {10, 1}, {50, 0}, {120, 1}, {160, 0}}};  ///< x_ref, m.
  HeldSchedule payload{{{0, 0}, {100, 0.2}}};  ///< Payload mass, kg.
  ScenarioNoise noise;
  double torque_limit = 15.0;  ///< |τ_w| limit, N·m, > 0.

  /// Number of control samples N = duration / ts.
  std::size_t samples() const;

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// The `paper` scenario: 200 s, two 1 m position steps, payload 0 → 0.2 kg at 100 s.
Scenario PaperScenario();

}  // namespace ampc
