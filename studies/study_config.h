#pragma once

/// @file
/// The study configuration (spec/interfaces.md, "Study configuration"): the scenario,
/// the controllers to run, and each controller's parameter section. The `paper` scenario
/// is the default; a file overrides any part of it.

#include <filesystem>
#include <string>
#include <vector>

#include "ampc/core/pid_cascade.h"
#include "ampc/studies/scenario.h"

namespace ampc {

/// Everything `ampc study` needs to know.
struct StudyConfig {
  Scenario scenario = PaperScenario();
  /// Controllers to run, in order (spec names: pid_pid, lqg_lqg, fbl_lqg, ampc_lqg,
  /// mpc_lqg).
  std::vector<std::string> controllers = {"pid_pid", "lqg_lqg", "fbl_lqg", "ampc_lqg"};
  PidCascadeSettings pid_pid = PidCascadeSettings::Paper();  ///< Section `pid_pid`.
  std::string source;  ///< The file it was read from ("" for the built-in defaults).
};

/// Reads a study configuration file over the defaults.
/// @throws InputError naming the file, the field and the problem (unknown keys
///         included), for a file that cannot be read or holds bad values.
StudyConfig LoadStudyConfig(const std::filesystem::path& path);

/// The same from YAML text; `origin` names it in error messages.
/// @throws InputError as LoadStudyConfig.
StudyConfig ParseStudyConfig(const std::string& yaml_text, const std::string& origin);

}  // namespace ampc
