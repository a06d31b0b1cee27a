#pragma once

/// @file
/// The outputs of a study, written after the engine has run: DIR/metrics.json,
/// timing.json, config.yaml (the whole configuration as run), traces/NAME.csv,
/// figures/*.png, report.md, claims.json, model_error.csv, metrics_noise_free.json (when
/// run) and, over seeds, statistics.json and per_seed.csv (and plant_draws.csv with a
/// plant spread); with departures (`ampc study paper`), departures.json. The folder is
/// written whole or not at all.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/trace_csv.h"
#include "ampc/studies/report/departures.h"

namespace ampc {

/// The trace CSV of a closed-loop run: the columns of the trace format, then x_ref,
/// theta_ref, x_meas, theta_meas and, when the controller solved QPs, qp_status (the
/// QpStatus enum value), qp_iterations, qp_time_us, mpc_cost, slack, fallback, and,
/// when the controller estimates ρ, rho (the true ρ) and rho_hat (its estimate), kg,
/// and, when computation is charged, compute_us (the step's charged time) and delay_us
/// (when its move reached the plant after the row's t; NaN for a late move, dropped).
Trace ClosedLoopTrace(const ClosedLoopResult& run);

/// What a study folder holds (the names OutputFolder may replace).
std::vector<std::string> StudyOutputNames();

/// plant_draws.csv of a study over `seeds` with a plant spread: `seed`, then the drawn
/// value of every parameter the spread perturbs (SpreadValues of SeedPlant: base_mass,
/// link_masses.0, ...), one row per seed, round-trip numbers.
std::string PlantDrawsCsv(const StudyConfig& config,
                          const std::vector<std::uint64_t>& seeds);

/// Options of WriteStudyOutputs.
struct StudyOutputOptions {
  std::filesystem::path out_dir;  ///< The study folder.
  bool figures = true;            ///< Render the figures (python3 + matplotlib).
  /// Runs over noise seeds (RunStudyOverSeeds) and their seeds: statistics.json, and the
  /// report's statistics and claims judged on them. Empty: a single-run study.
  std::vector<ControllerSamples> seed_runs;
  std::vector<std::uint64_t> seeds;  ///< The noise seeds of seed_runs, in order.
  /// The study's departures from the paper (MeasureDepartures, PaperSettingsDepartures):
  /// report.md opens with them, departures.json holds them and config.yaml names the
  /// settings set in its first line. Empty: none of the three.
  std::optional<Departures> departures;
  /// One run per controller with the sensor noise off (σ = 0), else empty:
  /// metrics_noise_free.json and the report's effort without noise.
  std::vector<StudyRun> noise_free;
};

/// Where the figure script SCRIPT (plot_study.py, ...) is: PREFIX/share/ampc/scripts of
/// the ampc that runs, found relative to its library or executable (the build tree has
/// the same layout), so a prefix moved elsewhere still finds it.
/// @throws std::runtime_error when it is in neither place (with the paths tried).
std::filesystem::path FigureScriptPath(const std::string& script);

/// Runs the figure script SCRIPT of the toolkit (FigureScriptPath) with python3
/// ($AMPC_PYTHON, else /usr/bin/python3) on `args`; returns the lines it printed (the
/// files it wrote).
/// @throws std::runtime_error when it cannot run or fails (with its output).
std::vector<std::string> RunFigureScript(const std::string& script,
                                         const std::vector<std::string>& args);

/// Writes every output of `runs` (as RunStudy returned them for `config`) into
/// options.out_dir, replacing a previous study there only when all are written.
/// @throws InputError when out_dir cannot be used; std::runtime_error when an output
///         cannot be written or the figures fail.
void WriteStudyOutputs(const StudyConfig& config, const std::vector<StudyRun>& runs,
                       const StudyOutputOptions& options);

}  // namespace ampc
