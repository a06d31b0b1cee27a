#pragma once

/// @file
/// The paper's own settings as data: every controller-section field the paper states (or,
/// for the AMPC weights it does not print, the MATLAB defaults its tool implies), each
/// with the table or equation it comes from; the scenario settings it states; and the
/// departures that are not a settings field (what the paper says, what the toolkit does).
/// These are facts about the paper, not measurements. `ampc study paper --settings paper`
/// applies the controller values (ApplyPaperSettings); the report's departures table
/// (departures.h) compares a configuration with them.

#include <string>
#include <vector>

#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {

/// One field of a controller section as the paper gives it.
struct PaperSetting {
  std::string controller;     ///< Registered controller name ("pid_pid", ...).
  std::string field;          ///< Field key path in its section ("inner.kp").
  std::vector<double> value;  ///< The paper's value (one number, or a list field's).
  std::string group;          ///< The row it is reported in ("inner gains kp/ki/kd").
  std::string source;         ///< Where the paper states it ("§IV", "Table 3", ...).
};

/// The paper's controller settings, grouped (the fields of a group are consecutive), in
/// the order of the paper's sections: PID/PID, LQG/LQG, FBL/LQG, AMPC/LQG, then the
/// toolkit's fixed-model MPC/LQG given AMPC/LQG's values (so that the two stay paired).
const std::vector<PaperSetting>& PaperSettings();

/// A scenario setting the paper states.
struct PaperScenarioSetting {
  std::string setting;  ///< What it is ("sample time Ts").
  std::string paper;    ///< The paper's value as text.
  std::string source;   ///< Where the paper states it.
  /// True when `scenario` departs from the paper's value.
  bool (*departs)(const Scenario& scenario);
  /// The scenario's value as text.
  std::string (*ours)(const Scenario& scenario);
};

/// The scenario settings the paper states (sample time, initial angles, payload step):
/// compared with the configuration, not applied by `--settings paper` (a scenario of
/// another length keeps its own).
const std::vector<PaperScenarioSetting>& PaperScenarioSettings();

/// A departure that is not a paper-stated settings field: what the paper says (often
/// "not stated") against what the toolkit does.
struct PaperNote {
  std::string controller;           ///< Controller concerned ("" for the whole study).
  std::vector<std::string> fields;  ///< Its fields showing ours (may be empty).
  std::string topic;                ///< What it is.
  std::string paper;                ///< What the paper says ("not stated", ...).
  std::string source;               ///< Where in the paper (or "—").
  std::string ours;  ///< What the toolkit does (before the fields' values).
};

/// The departures that no paper value settles: filters, anti-windup, units, estimators,
/// metric definitions, the payload response windows, eq. 11's sign, ...
const std::vector<PaperNote>& PaperNotes();

/// True when the paper gives values for controller `name` (PaperSettings).
bool HasPaperSettings(const std::string& name);

/// `settings` with the PaperSettings values of its controller applied: those of `fields`
/// (every one when empty).
/// @throws InputError if a paper value does not fit the field (a table defect).
ControllerSettings WithPaperSettings(const ControllerSettings& settings,
                                     const std::vector<std::string>& fields = {});

/// Replaces, in `config`, the section of every listed controller that has paper values
/// by WithPaperSettings of it (over what the file set); the scenario is kept.
void ApplyPaperSettings(StudyConfig* config);

/// The fields of `settings` named, as "kp −200, ki −300" ("q [1000, 10]" for a list):
/// each named by its key's last component, or by the whole key where two would read the
/// same.
std::string SettingValuesText(const ControllerSettings& settings,
                              const std::vector<std::string>& fields);

}  // namespace ampc
