#pragma once

/// @file
/// A scenario for any plant of the plant table (the `scenario:` section of an
/// `ampc study run` file): duration and sample time, references per output (steps held
/// between breakpoints, or piecewise linear: ramps), parameter events (any stepping
/// parameter, at a time), sensor noise per output, the initial state (the equilibrium
/// with any state replaced), and additive input disturbances. The paper scenario is one
/// instance on the robot's row.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ampc/models/plants/plant.h"
#include "ampc/studies/engine/closed_loop.h"

namespace ampc {

/// What SystemScenario::Validate throws: a std::invalid_argument whose what() reads
/// "FIELD: PROBLEM", with the field ("scenario.references.h3") and the problem apart so
/// that a file reader can report InputError(file, field, problem).
class ScenarioFieldError : public std::invalid_argument {
 public:
  /// @param field the field in the file's terms; @param problem what is wrong.
  ScenarioFieldError(const std::string& field, const std::string& problem)
      : std::invalid_argument(field + ": " + problem), field_(field), problem_(problem) {}
  const std::string& field() const { return field_; }      ///< The field.
  const std::string& problem() const { return problem_; }  ///< What is wrong.

 private:
  std::string field_;
  std::string problem_;
};

/// A signal of time given by breakpoints (t, value): held between them (steps) or
/// interpolated linearly (ramps, piecewise linear); the first value holds before the
/// first point and the last after the last.
struct SignalSchedule {
  std::vector<std::pair<double, double>> points;  ///< (t s, value), t increasing.
  bool linear = false;  ///< Interpolate between the points (else held).

  /// The value at t.
  double At(double t) const;
  /// @throws std::invalid_argument naming `what` when empty, not finite or the times
  ///         do not increase.
  void Validate(const std::string& what) const;
  bool operator==(const SignalSchedule&) const = default;  ///< Same points and kind.
};

/// A parameter of the plant set to `value` at time t (exact: the integration stops
/// there).
struct ParameterEvent {
  double t = 0.0;         ///< s.
  std::string parameter;  ///< A stepping parameter of the plant.
  double value = 0.0;     ///< Its new value.
  bool operator==(const ParameterEvent&) const = default;  ///< Field by field.
};

/// The scenario of a run on any plant. Names refer to the plant's outputs, parameters,
/// states and inputs; Validate(plant) checks them.
struct SystemScenario {
  double duration = 10.0;  ///< s, > 0.
  double ts = 0.01;        ///< Control sample time, s, > 0, divides duration.
  /// Reference per output; an output not named keeps its equilibrium value.
  std::vector<std::pair<std::string, SignalSchedule>> references;
  std::vector<ParameterEvent> events;  ///< In time order.
  /// Standard deviation of white sensor noise per output (seeded); others noise-free.
  std::vector<std::pair<std::string, double>> noise;
  std::uint64_t seed = 1;  ///< Noise seed.
  /// Initial value per state; a state not named starts at the equilibrium.
  std::vector<std::pair<std::string, double>> initial;
  /// Additive disturbance per input (u_plant = sat(u) + d(t)).
  std::vector<std::pair<std::string, SignalSchedule>> disturbances;
  PlantIntegration integration;  ///< How the plant is integrated.

  /// Number of control samples N = duration / ts.
  std::size_t samples() const;
  /// @throws std::invalid_argument naming the first bad field or unknown name.
  void Validate(const Plant& plant) const;
  bool operator==(const SystemScenario&) const = default;  ///< Field by field.
};

}  // namespace ampc
