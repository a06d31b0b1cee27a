#pragma once

/// @file
/// `ampc study run`: the configured controllers on the configured plant and scenario,
/// over one or more noise seeds, with the outputs of `ampc study paper` (metrics.json,
/// report.md, traces, config.yaml, figures). The file:
///   plant: {model: NAME, fidelity: F, PARAM: value, ...}
///   controllers: [NAME, ...]            (rows of the controller table with build_system)
///   NAME: {...}                          (a controller's section, as in study paper)
///   scenario: {duration, ts, references: {OUTPUT: [[t, v], ...] | {points, linear}},
///              events: [[t, PARAM, value], ...], noise: {OUTPUT: sigma},
///              initial: {STATE: value}, disturbances: {INPUT: [[t, v], ...]},
///              seed, integration: {dt}}
///   seeds: [1, 2, ...]                   (optional; default: scenario.seed only)

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plants/plant.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/engine/system_loop.h"
#include "ampc/studies/engine/system_scenario.h"

namespace ampc {

/// A study on any plant, as read from its file.
struct SystemStudyConfig {
  std::string plant_name;              ///< Row of the plant table.
  std::string fidelity;                ///< "" for the row's default.
  std::shared_ptr<const Plant> plant;  ///< GetPlant(plant_name, fidelity).
  /// The parameters set in the file (name → value); the rest at their defaults.
  std::vector<std::pair<std::string, double>> parameter_values;
  Eigen::VectorXd parameters;                   ///< p at t = 0.
  std::vector<ControllerSettings> controllers;  ///< In file order.
  SystemScenario scenario;                      ///< Validated against the plant.
  std::vector<std::uint64_t> seeds;             ///< Noise seeds (≥ 1 entry).
};

/// Reads a study file. @throws InputError(path, field, problem) for any bad field,
/// unknown plant, controller, output, state, input or parameter name.
SystemStudyConfig LoadSystemStudyConfig(const std::string& path);
/// The same from YAML (or JSON) text; `file` names it in errors ("<dict>" from Python).
SystemStudyConfig ParseSystemStudyConfig(const std::string& text,
                                         const std::string& file);

/// LoadSystemStudyConfig with the plant replaced by the row `plant_override` (`--plant`;
/// "" keeps the file's): the file's fidelity and plant parameters are kept where the new
/// row has them (and validly), the rest at the row's defaults; the scenario's names are
/// then checked against the new row. @throws InputError as LoadSystemStudyConfig.
SystemStudyConfig LoadSystemStudyConfig(const std::string& path,
                                        const std::string& plant_override);
/// ParseSystemStudyConfig with the plant replaced, as the overload above.
SystemStudyConfig ParseSystemStudyConfig(const std::string& text, const std::string& file,
                                         const std::string& plant_override);

/// The SystemContext a study's controllers are designed for: its plant and parameters,
/// scenario.ts, the plant's stepping parameters as scheduling names and the equilibrium
/// at the parameters. @throws InputError("", "plant", ...) when the row has none there.
SystemContext MakeSystemContext(const SystemStudyConfig& config);

/// The whole configuration as YAML that ParseSystemStudyConfig reads back to an equal
/// one (what config.yaml holds): every plant parameter, every field of each section.
std::string SystemStudyConfigYaml(const SystemStudyConfig& config);

/// One controller over the seeds.
struct SystemControllerResult {
  std::string controller;             ///< Row name.
  std::vector<SystemRunResult> runs;  ///< One per seed, in seed order.
};

/// Every controller of a study.
struct SystemStudyResult {
  SystemStudyConfig config;                     ///< As run.
  std::vector<SystemControllerResult> results;  ///< In the config's controller order.
};

/// Builds each controller (SystemContext from the config) and runs it over each seed,
/// on `threads` threads (the same bytes whatever the count).
/// @throws DesignError for a design that fails; InputError for a controller without
///         build_system.
SystemStudyResult RunSystemStudy(const SystemStudyConfig& config, int threads = 1);

/// Writes metrics.json, report.md, config.yaml, traces/NAME[_seedS].csv (and figures
/// unless `figures` is false) into `out`, atomically (as study paper does).
void WriteSystemStudy(const SystemStudyResult& result, const std::string& out,
                      bool figures);

/// "CONTROLLER: noise seed S: MESSAGE" of every run that threw (kept as
/// SystemMetrics::error, no data point), in result order.
std::vector<std::string> FailedSystemRuns(const SystemStudyResult& result);

}  // namespace ampc
