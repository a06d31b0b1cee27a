#pragma once

/// @file
/// Autotuning on any plant of the plant table: a tuning file is an `ampc study run` file
/// (`plant:`, `controllers:`, sections, `scenario:`) with a `tuning:` section (the
/// robot's keys that apply to any plant) and, for `ampc study fair`, a `held_out:`
/// section and `claims: {margin}`. Each candidate runs the scenario on RunSystemLoop
/// over tuning.seeds; the search is Autotune's (AutotuneProblem).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/system_controller.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/system_loop.h"
#include "ampc/studies/engine/system_study.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/tuning/autotune.h"

namespace ampc {

/// A tuning (or fair study) file on any plant, as read.
struct SystemTuningConfig {
  /// The study part: plant, controllers, their sections, scenario
  /// (ParseSystemStudyConfig).
  SystemStudyConfig study;
  /// Section `tuning:`: every key of the robot's section except plant, payloads and
  /// w_theta (they concern the robot alone); w_u weighs ISCI, fall_penalty a failure.
  TuningSettings tuning;
  /// Section `held_out:` (study fair): any field of `scenario:` given there replaces the
  /// scenario's; none given: no held-out evaluation.
  std::optional<SystemScenario> held_out;
  /// `held_out.seeds`: its noise seeds (default 101..105), disjoint from tuning.seeds.
  std::vector<std::uint64_t> held_out_seeds = {101, 102, 103, 104, 105};
  /// `claims.margin`: the margin of practical equivalence of the ranking's paired
  /// comparisons, a share of the better controller's mean J (default 0.05).
  double margin = 0.05;
  std::string source;  ///< The file ("" for text).
  /// The study part as SystemStudyConfigYaml writes it (every plant parameter and
  /// field), with any --plant override applied: what identifies a tuning run's log.
  std::string study_yaml;

  /// The section of `name`: the configured one, else the row's defaults.
  /// @throws InputError naming `field` for an unknown controller.
  ControllerSettings Settings(const std::string& name,
                              const std::string& field = "--controller") const;
};

/// Whether the YAML file at `path` is an any-plant file (a top-level `plant:` mapping
/// with `model:`); false for the robot's study files and for files that cannot be read.
bool IsSystemFile(const std::filesystem::path& path);

/// Reads a tuning file on any plant; `plant`, when not empty, replaces plant.model
/// (`--plant NAME`; the file's other plant parameters must then be that row's).
/// @throws InputError(file, field, problem) for any bad field.
SystemTuningConfig LoadSystemTuningConfig(const std::filesystem::path& path,
                                          const std::string& plant = "");

/// The same from YAML text; `file` names it in errors.
SystemTuningConfig ParseSystemTuningConfig(const std::string& text,
                                           const std::string& file,
                                           const std::string& plant = "");

/// The tuning cost of a run on any plant: J = iae_total + w_u·ISCI, plus for a run that
/// fails (the row's failure predicate) at t_f of T the penalty fall_penalty·(2 − t_f/T).
double SystemScenarioCost(const SystemMetrics& metrics, double duration,
                          const TuningSettings& t);

/// Builds `settings`' controller for `study` (build_system) and runs it on `scenario`.
/// @throws InputError for a row without build_system or settings that fail Validate;
///         std::exception from the design; Interrupted.
SystemRunResult RunSystemController(const ControllerSettings& settings,
                                    const SystemStudyConfig& study,
                                    const SystemScenario& scenario);

/// The cost of `settings` under `config`: the scenario for each of tuning.seeds (noise
/// seed), combined by tuning.robust, the runs on `runner` (the value does not depend on
/// it). A design that fails or a run that diverges costs FailedCost; `failure`, when
/// given, receives the first such reason in seed order ("" when none).
double SystemTuningCostOf(const SystemTuningConfig& config,
                          const ControllerSettings& settings, JobRunner& runner,
                          std::string* failure = nullptr);

/// Tunes options.controller's section of `config` (its hand-tuned start) against
/// SystemTuningCostOf with config.tuning: Autotune's search, log and resume.
/// @throws as Autotune.
AutotuneResult AutotuneSystem(const SystemTuningConfig& config,
                              const AutotuneOptions& options);

/// tuning.restarts searches of options.controller (as AutotuneRestarts).
TuningRestarts AutotuneSystemRestarts(const SystemTuningConfig& config,
                                      const AutotuneOptions& options);

/// The study part of `config` with `result.tuned` as its section, loadable by `ampc
/// study run --config`, headed by comments that record the costs reached.
std::string TunedSystemConfigYaml(const SystemTuningConfig& config,
                                  const AutotuneResult& result);

}  // namespace ampc
