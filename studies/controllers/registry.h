#pragma once

/// @file
/// studies/controllers/: the robot's cascade controllers and the table that lists them.
/// Each controller is one row: its name, its label, the fields of its configuration
/// section (every tunable number with default, bounds and scale: its ParameterSpace),
/// and a factory. The study configuration, `ampc simulate --controller`, the report and
/// the figures learn of a controller from this table alone; a new controller is one
/// source file that defines its row, and one line in registry.cc (or a call to
/// RegisterController from the program that brings it). This header is the table; the
/// fields of a section are setting specs (setting_spec.h) and the values of one section
/// are a controller's settings (controller_settings.h).

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/parameter_space.h"
#include "ampc/studies/controllers/setting_spec.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc {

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
  /// Builds the controller for any plant of the plant table (system_controller.h); null
  /// for a row that runs on the robot's cascade loop only. A row needs `build` or this.
  /// RegisterController gives a row with `build` and without this one that runs the
  /// cascade on the plant row robot (cascade_system_adapter.h).
  /// @throws std::invalid_argument for a design that fails.
  std::function<std::unique_ptr<SystemController>(const ControllerSettings&,
                                                  const SystemContext&)>
      build_system;

  /// The tunable numbers of `settings`, in order (a list contributes "key.i" each).
  ParameterSpace parameter_space() const;
};

/// Adds a controller to the table (after the built-in ones).
/// @throws std::invalid_argument for an empty or taken name, a missing factory, or a
///         field whose default is invalid or outside its search bounds.
void RegisterController(ControllerDefinition definition);

/// Replaces or adds the row `definition.name` (Python's register_controller
/// re-registers). @throws std::invalid_argument for a built-in name, or as
/// RegisterController for a bad definition.
void ReplaceController(ControllerDefinition definition);

/// The row named `name`, or null.
std::shared_ptr<const ControllerDefinition> FindController(std::string_view name);

/// The row named `name`. @throws InputError("", field, "unknown controller ... (known:
/// ...)") naming `field` (the option or key the name came from).
std::shared_ptr<const ControllerDefinition> GetController(std::string_view name,
                                                          const std::string& field);

/// Every registered name, built-in ones first, in table order.
std::vector<std::string> RegisteredControllers();

/// Checks that `definition` has a cascade factory (`build`), for the commands that run
/// the robot's cascade loop. @throws InputError(file, field, problem) for a row with
/// only `build_system` (a generic controller: lqg, mpc, ampc, nmpc, pid).
void RequireCascadeController(const ControllerDefinition& definition,
                              const std::string& file, const std::string& field);

/// The label of `name` (the name itself for an unregistered one).
std::string ControllerLabel(std::string_view name);

/// The defaults of the controller `name`. @throws InputError as GetController.
ControllerSettings DefaultSettings(std::string_view name);

}  // namespace ampc
