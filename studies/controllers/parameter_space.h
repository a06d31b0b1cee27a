#pragma once

/// @file
/// The tunable numbers of a controller: each with its name (the key path in the
/// controller's configuration section), default, search bounds and scale. What the
/// autotuner searches, and how a vector of numbers becomes a controller.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace ampc {

/// One tunable number.
struct Parameter {
  /// Key path in the controller's section: "inner.kp", "inner.q.0" (list entries by
  /// index, as sweep files address them).
  std::string name;
  double default_value = 0.0;  ///< The hand-tuned value.
  double lower = 0.0;          ///< Search bound, ≤ default_value.
  double upper = 0.0;          ///< Search bound, ≥ default_value.
  bool log_scale = false;  ///< Searched on log|x| (both bounds of one sign, neither 0).
  bool integer = false;    ///< An integer (horizons): values are rounded when set.

  bool operator==(const Parameter&) const = default;  ///< Field by field.
};

/// The tunable numbers of a controller, in a fixed order (the order of its section).
class ParameterSpace {
 public:
  ParameterSpace() = default;
  /// @throws std::invalid_argument for a duplicate name, bounds that do not hold the
  ///         default, or a log scale over bounds of both signs (or 0).
  explicit ParameterSpace(std::vector<Parameter> parameters);

  const std::vector<Parameter>& parameters() const { return parameters_; }  ///< In order.
  std::size_t size() const { return parameters_.size(); }  ///< Number of parameters.

  /// The defaults as a vector, in order.
  Eigen::VectorXd Defaults() const;

  /// Position of `name`, if it is in the space.
  std::optional<std::size_t> IndexOf(std::string_view name) const;

  /// The space of the named parameters only, in the order given.
  /// @throws std::invalid_argument naming a parameter that is not in the space.
  ParameterSpace Subset(const std::vector<std::string>& names) const;

  /// Maps values to [0, 1] per parameter (linear, or linear in log|x|), the coordinates
  /// a derivative-free search works in; values outside the bounds map outside [0, 1].
  Eigen::VectorXd ToUnit(const Eigen::VectorXd& values) const;
  /// The inverse of ToUnit (integers rounded).
  Eigen::VectorXd FromUnit(const Eigen::VectorXd& unit) const;

 private:
  std::vector<Parameter> parameters_;
};

}  // namespace ampc
