#pragma once

/// @file
/// studies/sweeps/: studies over many configurations: the sweep file, its grid and
/// Monte Carlo draws, the results table and summary (this file), and the job runner that
/// spreads the runs over threads and MPI ranks (job_runner.h).
///
/// Sweeps: the study engine run over a grid of configuration values and/or Monte Carlo
/// draws of plant-parameter uncertainty and noise, for several controllers, on threads
/// or MPI ranks (job_runner.h). Every (job, controller) run is one row of
/// DIR/results.csv, appended as it finishes so that a killed sweep resumes; the final
/// table, DIR/summary.json and the figures are the same bytes whatever the thread or
/// rank count, and whether the sweep was resumed or not.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ampc/models/plant_parameters.h"
#include "ampc/studies/engine/plant_uncertainty.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {

/// One grid axis: a key path into the study configuration (map keys and list indices
/// joined by dots, e.g. `scenario.initial_deg.0`, `scenario.payload.1.1`,
/// `plant.link_masses.3`, `ampc_lqg.prediction_horizon`) and the values it takes.
struct SweepAxis {
  std::string key;                  ///< Key path into the study configuration.
  std::vector<std::string> values;  ///< Each as YAML text (flow style), as written.
};

/// Section `monte_carlo` of a sweep file.
struct MonteCarloSettings {
  int draws = 0;           ///< Draws per grid cell; 0: no Monte Carlo (one run each).
  std::uint64_t seed = 1;  ///< Seed of the parameter draws.
  /// Draw d runs with noise seed scenario.noise.seed + d (else the scenario's seed).
  bool noise_seeds = false;
  /// Relative uniform spread per plant parameter (factor 1 + s·U(−1, 1), each list
  /// element drawn on its own), in the order of MonteCarloParameters(). The drawn plant
  /// is the one simulated; the controllers are designed on the nominal one. Drawn by
  /// DrawPlant(nominal, plant, seed, draw) (plant_uncertainty.h).
  PlantSpread plant;
};

/// The plant parameters a Monte Carlo draw may perturb.
std::vector<std::string> MonteCarloParameters();

/// A sweep: the study configuration swept around, the grid, the draws.
struct SweepSpec {
  StudyConfig base;                ///< Its controllers are the sweep's.
  std::vector<SweepAxis> grid;     ///< Axes, the last varying fastest.
  MonteCarloSettings monte_carlo;  ///< Draws per cell (none by default).
  std::string source;              ///< The sweep file.

  std::size_t cells() const;  ///< Grid cells (1 without a grid).
  std::size_t draws() const;  ///< Runs per cell and controller (1 without Monte Carlo).
  /// Jobs: cells × draws.
  std::size_t jobs() const { return cells() * draws(); }
  /// Rows of the results: jobs × controllers.
  std::size_t runs() const { return jobs() * base.controllers.size(); }
};

/// Reads a sweep file (docs/file-formats.md, "Sweep file"): `base` (a study
/// configuration file, relative to the sweep file's folder, else to the current one;
/// or the configuration itself as a mapping), `controllers`, `grid`, `monte_carlo`.
/// Every grid cell is checked as a study configuration before anything runs.
/// @throws InputError naming the file and key for unknown keys and bad values.
SweepSpec LoadSweepSpec(const std::filesystem::path& path);

/// The same from YAML text; `origin` names it in errors, `folder` resolves `base`.
SweepSpec ParseSweepSpec(const std::string& yaml_text, const std::string& origin,
                         const std::filesystem::path& folder = {});

/// The sweep as run, as a sweep file that ParseSweepSpec reads back to the same sweep
/// (the base configuration written out in full). Written as DIR/sweep.yaml; a resumed
/// sweep must match it.
std::string SweepSpecYaml(const SweepSpec& spec);

/// What one job runs: the configuration of its grid cell and the plant of its draw.
struct SweepJob {
  /// Job index, its grid cell and its draw (index = cell · draws + draw).
  ///@{
  std::size_t index = 0, cell = 0, draw = 0;
  ///@}
  std::vector<std::string> values;  ///< The cell's value on each axis.
  StudyConfig config;               ///< The base with the cell's values.
  PlantParameters simulated;        ///< config.plant with the draw's perturbation.
};

/// Job `index` (cell-major: index = cell · draws + draw). @throws InputError for a cell
/// whose values do not make a valid configuration.
SweepJob MakeSweepJob(const SweepSpec& spec, std::size_t index);

/// The header of results.csv: job, one column per grid key, draw, controller, the
/// metrics (as metrics.json names them; deadline_misses and compute_median_us, _p99_us,
/// _max_us too when the base or an axis sets simulation.compute), noise_seed, error.
std::vector<std::string> SweepColumns(const SweepSpec& spec);

/// Runs row `run` (job run / controllers, controller run % controllers) and returns its
/// CSV line (no newline). A run that throws is a row with its message in `error` and
/// the metrics empty; a fall is a row with `fell` true; a simulation that diverged (NaN
/// or Inf in the state) keeps the metrics up to it, with the step and state in `error`
/// (a failure in the summary).
std::string SweepRow(const SweepSpec& spec, std::size_t run);

/// summary.json from every row of results.csv (in row order): per controller, overall
/// and per grid cell, the runs, falls, failures and fall rate, and the mean, standard
/// deviation and 95 % confidence interval of each metric over the runs that completed.
std::string SweepSummaryJson(const SweepSpec& spec, const std::vector<std::string>& rows);

/// Options of RunSweep.
struct SweepOptions {
  std::filesystem::path out;  ///< The result folder (new).
  bool resume = false;        ///< Continue the interrupted sweep in out.partial.
  bool figures = true;        ///< Render figures (python3 + matplotlib).
  /// After each finished row (root only): rows done, of all.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// What RunSweep did.
struct SweepOutcome {
  std::size_t runs = 0;       ///< Rows in results.csv.
  std::size_t reused = 0;     ///< Rows taken from the interrupted sweep.
  double wall_time_s = 0;     ///< Of this call.
  std::filesystem::path out;  ///< The result folder.
};

/// What RunSweepTable needs of a sweep: its columns, its text (sweep.yaml, which a
/// resumed sweep must match), its rows, and its summary and figures.
struct SweepTable {
  std::vector<std::string> columns;             ///< The header of results.csv.
  std::string spec_yaml;                        ///< sweep.yaml.
  std::size_t runs = 0;                         ///< Rows.
  std::function<std::string(std::size_t)> row;  ///< Row `run` as a CSV line.
  /// The run index of a row's fields, or nullopt for a row of another sweep.
  std::function<std::optional<std::size_t>(const std::vector<std::string>&)> run_of;
  /// summary.json from the rows in run order.
  std::function<std::string(const std::vector<std::string>&)> summary;
  std::function<void(const std::filesystem::path&)> figures;  ///< Null: none.
};

/// Runs the rows of `table` as RunSweep does (resume, order, atomic result folder).
/// @throws as RunSweep.
SweepOutcome RunSweepTable(const SweepTable& table, JobRunner& runner,
                           const SweepOptions& options);

/// Runs the sweep: the rows go to OUT.partial/results.csv as they finish (with
/// sweep.yaml beside them); when all are done the table is written in run order with
/// summary.json and the figures, and OUT.partial becomes OUT. Collective over the
/// runner's processes (every one calls it; the root writes).
/// @throws InputError when OUT exists, an interrupted sweep is in the way (or missing,
///         with resume), or it belongs to another sweep; std::runtime_error when a file
///         cannot be written; Interrupted on SIGINT/SIGTERM (the finished rows kept).
SweepOutcome RunSweep(const SweepSpec& spec, JobRunner& runner,
                      const SweepOptions& options);

}  // namespace ampc
