#pragma once

/// @file
/// studies/export/: `ampc export`, a study's controller as dependency-free C99
/// (codegen/c_export.h), built exactly as the study builds it (its section, tuned files
/// and the plant it is designed on included).

#include <filesystem>
#include <string>
#include <vector>

#include "ampc/codegen/c_export.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {

/// The controllers `ampc export` writes: pid_pid, lqg_lqg, ampc_lqg and mpc_lqg.
std::vector<std::string> ExportableControllers();

/// The cascade `name` of `config`, built as a study run builds it (design plant
/// config.plant, the scenario's sample time and torque limit), as the C runtime runs it.
/// @throws InputError(config.source, "--controller", why) for a controller that cannot
///         be exported (NMPC, FBL, ampc_est_lqg, a Python or generic one),
///         or as ControllerSettings::Build for a design that fails.
ExportedCascade DescribeCascadeForExport(const StudyConfig& config,
                                         const std::string& name);

/// Writes the C sources of controller `name` of `config` in `precision` to `out`, whole
/// or not at all (OutputFolder): returns the names of the files written.
/// @throws InputError as DescribeCascadeForExport, or naming `out` when it cannot be
///         used (a folder holding other files).
std::vector<std::string> ExportController(const StudyConfig& config,
                                          const std::string& name, CPrecision precision,
                                          const std::filesystem::path& out);

}  // namespace ampc
