#pragma once

/// @file
/// The settings of a controller (registry.h): the values of one configuration section,
/// the row's defaults with fields replaced, each value checked against its setting spec
/// as it is set; the tunable numbers read and written as a vector; and the controller
/// built from them.

#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ampc/common/input_error.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/controllers/setting_spec.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc {

/// A cascade whose design failed for the settings it was given (a Riccati equation
/// without a stabilizing solution, a Kalman design that does not converge, ...): bad
/// input of a study (exit 2), a failed candidate of a tuning run. what() reads
/// "controller NAME: design failed: REASON (parameters: p = v, ...)".
class DesignError : public InputError {
 public:
  /// @param controller the registered name; @param reason what the design said;
  /// @param parameters the tunable parameters as "name = value, ...".
  DesignError(const std::string& controller, const std::string& reason,
              const std::string& parameters)
      : InputError("", "controller " + controller,
                   "design failed: " + reason + " (parameters: " + parameters + ")"),
        reason_(reason),
        parameters_(parameters) {}
  const std::string& reason() const { return reason_; }          ///< What failed.
  const std::string& parameters() const { return parameters_; }  ///< With what.

 private:
  std::string reason_;
  std::string parameters_;
};

/// What a controller is built for: the plant it is designed on (its `payload` is the
/// nominal one) and the loop it runs in.
struct ControllerContext {
  PlantParameters plant;       ///< Design plant.
  double ts = 0.01;            ///< Control sample time, s.
  double torque_limit = 15.0;  ///< |τ| bound, N·m.
};

struct ControllerDefinition;

/// The values of one controller section: the definition's defaults with any field
/// replaced. Values are checked as they are set.
class ControllerSettings {
 public:
  /// The defaults of `definition`.
  explicit ControllerSettings(std::shared_ptr<const ControllerDefinition> definition);

  /// The row these settings belong to.
  const ControllerDefinition& definition() const { return *definition_; }
  const std::string& name() const;  ///< The row's name.

  double Number(std::string_view key) const;            ///< kNumber or kInteger.
  int Integer(std::string_view key) const;              ///< kInteger.
  bool Flag(std::string_view key) const;                ///< kFlag.
  const std::string& Text(std::string_view key) const;  ///< kText.
  const std::vector<double>& Numbers(std::string_view key) const;  ///< kNumbers.
  Eigen::VectorXd Vector(std::string_view key) const;  ///< Numbers as a vector.

  /// Setters; each @throws InputError("", key, problem) for an unknown key, a key of
  /// another kind, or an invalid value.
  ///@{
  void SetNumber(std::string_view key, double value);
  void SetFlag(std::string_view key, bool value);
  void SetText(std::string_view key, const std::string& value);
  void SetNumbers(std::string_view key, const std::vector<double>& value);
  ///@}

  /// The tunable numbers named (all of parameter_space() when empty), in that order.
  /// @throws InputError for a name that is not a tunable parameter.
  Eigen::VectorXd Parameters(const std::vector<std::string>& names = {}) const;
  /// Replaces the named parameters (all of parameter_space() when `names` is empty) by
  /// `values`, integers rounded. @throws InputError as the setters, or for a size
  /// mismatch.
  void SetParameters(const std::vector<std::string>& names,
                     const Eigen::VectorXd& values);

  /// The definition's checks across fields. @throws InputError("", key, problem).
  void Validate() const;

  /// The controller. @throws InputError for settings that fail Validate, DesignError
  /// when the definition's factory fails (any std::exception of the design).
  std::unique_ptr<CascadeController> Build(const ControllerContext& context) const;

  /// The controller for any plant of the plant table. @throws InputError for settings
  /// that fail Validate or a row without `build_system`, DesignError when the factory
  /// fails (any std::exception of the design but an InputError).
  std::unique_ptr<SystemController> BuildSystem(const SystemContext& context) const;

  /// The fields in definition order (the value of field i is
  /// Get(definition().settings[i])).
  const SettingSpec& Spec(std::string_view key) const;

  /// Same definition and the same values.
  bool operator==(const ControllerSettings& other) const;

  /// The tunable parameters as "name = value, ..." (for messages).
  std::string ParametersText() const;

 private:
  struct Value {
    double number = 0.0;
    bool flag = false;
    std::string text;
    std::vector<double> numbers;
    bool operator==(const Value&) const = default;
  };
  std::size_t Index(std::string_view key, SettingKind kind) const;
  std::size_t Index(std::string_view key) const;
  std::vector<std::string> ParameterOrder(const std::vector<std::string>& names) const;
  // The field of a parameter name, and the list entry (-1 for a scalar field).
  std::pair<std::size_t, int> Locate(const std::string& parameter) const;

  std::shared_ptr<const ControllerDefinition> definition_;
  std::vector<Value> values_;
};

}  // namespace ampc
