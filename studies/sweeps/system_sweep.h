#pragma once

/// @file
/// Sweeps on any plant of the plant table: a sweep file whose base is an any-plant study
/// (`plant: {model: NAME, ...}`, `controllers:`, sections, `scenario:`), given inline
/// (the sweep file holds `plant:` itself) or as `base:` (a file or a mapping). The grid's
/// keys are paths into that study (`plant.PARAM`, `NAME.key`, `scenario.ts`,
/// `scenario.references.OUTPUT.1.1`, ...; a key the base does not set is added); Monte
/// Carlo draws perturb the simulated plant's parameters (the controllers are designed on
/// the nominal ones). The rows go through RunSweepTable: results.csv, summary.json and
/// sweep.yaml as the robot's sweep writes them, the same bytes whatever the thread count.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "ampc/studies/sweeps/sweep.h"
#include "ampc/studies/tuning/system_tuning.h"

namespace ampc {

/// Section `monte_carlo` of a sweep on any plant.
struct SystemMonteCarlo {
  int draws = 0;             ///< Draws per grid cell; 0: none.
  std::uint64_t seed = 1;    ///< Seed of the parameter draws.
  bool noise_seeds = false;  ///< Draw d runs with noise seed scenario.seed + d.
  /// Relative uniform spread per plant parameter (PARAM → s in [0, 1)): the simulated
  /// value is nominal·(1 + s·U(−1, 1)).
  std::vector<std::pair<std::string, double>> plant;
};

/// A sweep on any plant.
struct SystemSweepSpec {
  std::string base_yaml;         ///< The base study (any-plant form) as YAML.
  SystemStudyConfig base;        ///< It, parsed.
  std::vector<SweepAxis> grid;   ///< Axes, the last varying fastest.
  SystemMonteCarlo monte_carlo;  ///< Draws per cell.
  std::string source;            ///< The sweep file.

  std::size_t cells() const;  ///< Grid cells (1 without a grid).
  std::size_t draws() const;  ///< Runs per cell and controller.
  /// Rows: cells × draws × controllers.
  std::size_t runs() const { return cells() * draws() * base.controllers.size(); }
};

/// Whether the sweep file at `path` is on any plant (it holds `plant: {model: ...}`, or
/// its base does).
bool IsSystemSweepFile(const std::filesystem::path& path);

/// Reads a sweep on any plant; `plant`, when not empty, replaces plant.model. Every grid
/// cell is checked as a study before anything runs.
/// @throws InputError naming the file and the key.
SystemSweepSpec LoadSystemSweepSpec(const std::filesystem::path& path,
                                    const std::string& plant = "");

/// The same from YAML text; `folder` resolves a `base:` file.
SystemSweepSpec ParseSystemSweepSpec(const std::string& text, const std::string& origin,
                                     const std::filesystem::path& folder = {},
                                     const std::string& plant = "");

/// The header of results.csv: job, one column per grid key (named as the key), draw,
/// controller, iae_total, isci, failed, failed_at, diverged, peak_u,
/// saturation_fraction, samples, fallbacks, iae.OUTPUT, ise.OUTPUT, mae.OUTPUT per
/// output, drawn.PARAM per Monte Carlo parameter, noise_seed, error.
std::vector<std::string> SystemSweepColumns(const SystemSweepSpec& spec);

/// The simulated parameters of draw `draw` of a cell whose nominal parameters are
/// `nominal` (unchanged without Monte Carlo).
Eigen::VectorXd SystemDraw(const SystemSweepSpec& spec, const Plant& plant,
                           const Eigen::VectorXd& nominal, std::size_t draw);

/// Row `run` (job run / controllers) as a CSV line: a run that throws has its message in
/// `error` and the metrics empty.
std::string SystemSweepRow(const SystemSweepSpec& spec, std::size_t run);

/// The sweep as RunSweepTable runs it.
SweepTable SystemSweepTable(const SystemSweepSpec& spec);

}  // namespace ampc
