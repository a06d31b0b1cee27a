#pragma once

/// @file
/// studies/controllers/: the robot's cascade controllers and the table that lists them.
/// Each controller is one row: its name, its label, the fields of its configuration
/// section (every tunable number with default, bounds and scale: its ParameterSpace),
/// and a factory. The study configuration, `ampc simulate --controller`, the report and
/// the figures learn of a controller from this table alone; a new controller is one
/// source file that defines its row, and one line in registry.cc (or a call to
/// RegisterController from the program that brings it).

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "ampc/common/input_error.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/controllers/parameter_space.h"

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

/// What a field of a controller section holds.
enum class SettingKind {
  kNumber,   ///< A finite number.
  kInteger,  ///< A whole number.
  kFlag,     ///< true or false.
  kText,     ///< A word (one of `choices`, when given).
  kNumbers,  ///< A list of numbers (a scalar in a file applies to every entry).
};

/// One field of a controller's configuration section. Make them with the functions
/// below (NumberSetting, ...) and the modifiers, as the built-in rows do.
struct SettingSpec {
  std::string key;                          ///< Key path in the section: "k", "inner.kp".
  SettingKind kind = SettingKind::kNumber;  ///< What it holds.
  std::string doc;                          ///< What it is, with its unit.
  /// The default (the member of its kind).
  ///@{
  double number = 0.0;
  bool flag = false;
  std::string text;
  std::vector<double> numbers;
  ///@}
  // What is valid.
  double min = -std::numeric_limits<double>::infinity();  ///< Numbers: lowest valid.
  double max = std::numeric_limits<double>::infinity();   ///< Numbers: highest valid.
  bool min_exclusive = false;                             ///< min itself is invalid.
  std::vector<std::string> choices;  ///< kText: the valid words (empty: any word).
  bool fixed_length = true;   ///< kNumbers: exactly as many entries as the default.
  bool may_be_empty = false;  ///< kText: the empty word is valid (an unset option).
  /// kText: a file path; a relative one in a configuration file is taken from that
  /// file's folder (made absolute when read).
  bool is_path = false;
  /// Numbers (each entry of a list): tuned within these bounds (none: not tuned).
  std::optional<Parameter> search;

  /// Tuned within [lower, upper] (log: on log|x|).
  SettingSpec& Search(double lower, double upper, bool log_scale = false);
  SettingSpec& Positive();              ///< Valid when > 0.
  SettingSpec& NonNegative();           ///< Valid when ≥ 0.
  SettingSpec& AtLeast(double lowest);  ///< Valid when ≥ lowest.
  SettingSpec& AnyLength();             ///< kNumbers: any non-empty length.
  SettingSpec& MayBeEmpty();            ///< kText: "" is valid (the option is unset).
  SettingSpec& FilePath();              ///< kText: a file path (see is_path).
};

/// A field `key` of each kind with its default `value` and `doc` (what it is, with its
/// unit); TextSetting's `choices` are the valid words (empty: any word).
///@{
SettingSpec NumberSetting(std::string key, double value, std::string doc);
SettingSpec IntegerSetting(std::string key, int value, std::string doc);
SettingSpec FlagSetting(std::string key, bool value, std::string doc);
SettingSpec TextSetting(std::string key, std::string value,
                        std::vector<std::string> choices, std::string doc);
SettingSpec NumbersSetting(std::string key, std::vector<double> value, std::string doc);
///@}

class ControllerSettings;

/// What a controller is built for: the plant it is designed on (its `payload` is the
/// nominal one) and the loop it runs in.
struct ControllerContext {
  PlantParameters plant;       ///< Design plant.
  double ts = 0.01;            ///< Control sample time, s.
  double torque_limit = 15.0;  ///< |τ| bound, N·m.
};

/// A row of the controller table.
struct ControllerDefinition {
  std::string name;         ///< Configuration name: the section key, `--controller NAME`.
  std::string label;        ///< As tables and figures show it ("AMPC/LQG").
  std::string description;  ///< One line: what it is.
  std::vector<SettingSpec> settings;  ///< Every field of its section, with defaults.
  /// Checks across fields (e.g. control_horizon ≤ prediction_horizon), optional.
  /// @throws InputError("", key, problem).
  std::function<void(const ControllerSettings&)> validate;
  /// Builds the controller. @throws std::invalid_argument for a design that fails.
  std::function<std::unique_ptr<CascadeController>(const ControllerSettings&,
                                                   const ControllerContext&)>
      build;

  /// The tunable numbers of `settings`, in order (a list contributes "key.i" each).
  ParameterSpace parameter_space() const;
};

/// The values of one controller section: the definition's defaults with any field
/// replaced. Values are checked as they are set.
class ControllerSettings {
 public:
  /// The defaults of `definition`.
  explicit ControllerSettings(std::shared_ptr<const ControllerDefinition> definition);

  /// The row these settings belong to.
  const ControllerDefinition& definition() const { return *definition_; }
  const std::string& name() const { return definition_->name; }  ///< The row's name.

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

/// Adds a controller to the table (after the built-in ones).
/// @throws std::invalid_argument for an empty or taken name, a missing factory, or a
///         field whose default is invalid or outside its search bounds.
void RegisterController(ControllerDefinition definition);

/// The row named `name`, or null.
std::shared_ptr<const ControllerDefinition> FindController(std::string_view name);

/// The row named `name`. @throws InputError("", field, "unknown controller ... (known:
/// ...)") naming `field` (the option or key the name came from).
std::shared_ptr<const ControllerDefinition> GetController(std::string_view name,
                                                          const std::string& field);

/// Every registered name, built-in ones first, in table order.
std::vector<std::string> RegisteredControllers();

/// The label of `name` (the name itself for an unregistered one).
std::string ControllerLabel(std::string_view name);

/// The defaults of the controller `name`. @throws InputError as GetController.
ControllerSettings DefaultSettings(std::string_view name);

}  // namespace ampc
