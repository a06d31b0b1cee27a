#pragma once

/// @file
/// studies/engine/: the study engine and what it reads and writes: the scenario
/// (scenario.h), the closed loop of plant, sensors and controller (closed_loop.h), the
/// study configuration (study_config.h), the engine itself (this file), the study's
/// output files (study_output.h, output_file.h), the trace CSV (trace_csv.h) and the
/// interruption of long runs by signals (interrupt.h).
///
/// studies/: the study engine and everything composed on it (the `ampc` commands, the
/// outputs). The engine runs one controller on one scenario with given plant parameters
/// and returns the trace and the metrics in memory: no files, no Python, no global
/// state, safe to call from several threads at once. A study is the engine run for each
/// configured controller; writing traces, the report and the figures are separate steps
/// after it (study_output.h).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {

/// Builds `controller` for `plant` (its payload the nominal one) at the scenario's
/// sample time and torque limit, and runs it on the scenario.
/// @throws InputError for invalid settings; std::invalid_argument for a design that
///         fails or a scenario that does not fit the plant; whatever the controller
///         throws during the run (e.g. ρ outside its LPV grid).
ClosedLoopResult RunController(const ControllerSettings& controller,
                               const Scenario& scenario, const PlantParameters& plant,
                               const PlantIntegration& integration = {},
                               const QpCapture& capture = {});

/// The same with a model mismatch: `controller` designed for `design` (its payload the
/// nominal one), the scenario run on `simulated` (e.g. a Monte Carlo draw of the plant's
/// parameters). With design == simulated it is the call above.
ClosedLoopResult RunController(const ControllerSettings& controller,
                               const Scenario& scenario, const PlantParameters& design,
                               const PlantParameters& simulated,
                               const PlantIntegration& integration = {},
                               const QpCapture& capture = {});

/// One controller's run in a study.
struct StudyRun {
  std::string name;         ///< Controller name (pid_pid, ...).
  ClosedLoopResult result;  ///< Trace and metrics.
};

/// The runs of one controller: one per noise seed (one run without seeds), the seeds in
/// the same order for every controller so that differences pair up.
struct ControllerSamples {
  std::string name;              ///< Controller name.
  std::vector<RunMetrics> runs;  ///< One per seed, in seed order.
};

/// The plant seed `seed` of a study over seeds runs on: config.plant drawn with
/// config.uncertainty.plant from the stream (seed, 0) (DrawPlant; the sweep's draw 0
/// with `monte_carlo.seed` = seed), config.plant itself without a spread.
PlantParameters SeedPlant(const StudyConfig& config, std::uint64_t seed);

/// Runs every configured controller of `config` once per seed: the seed replaces the
/// scenario's noise seed and, with a plant spread (config.uncertainty), draws the plant
/// simulated (SeedPlant: the same for every controller, so that differences pair up;
/// the controllers designed on the nominal config.plant). The (controller, seed) runs go
/// in parallel on up to `threads` threads; the result does not depend on their number.
/// A run that throws (a std::exception) is kept as an error, not as data: its
/// RunMetrics::error holds the seed and the message; so is a drawn plant that fixed-step
/// RK4 cannot integrate at config.integration.dt (CheckRk4Stable).
std::vector<ControllerSamples> RunStudyOverSeeds(const StudyConfig& config,
                                                 const std::vector<std::uint64_t>& seeds,
                                                 int threads = 1);

/// Runs every configured controller of `config` on its scenario and plant, the runs in
/// parallel on up to `threads` threads; the result is in the configured order and does
/// not depend on the thread count (a run's wall time aside). `on_done`, when given, is
/// called after each run, one call at a time, in the order they finish (progress).
/// `capture` selects QPs each run keeps (ClosedLoopResult::qps; `--dump-qps`).
std::vector<StudyRun> RunStudy(const StudyConfig& config,
                               const std::function<void(const StudyRun&)>& on_done = {},
                               int threads = 1, const QpCapture& capture = {});

}  // namespace ampc
