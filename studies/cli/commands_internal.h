#pragma once

// Registration of the `ampc` subcommands; private to the studies module. Each
// subcommand lives in its own cmd_NAME.cc and adds itself to the app here.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "ampc/identification/identify_log.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc::cli {

/// The action a subcommand runs after parsing; returns the exit status.
using Action = std::function<int()>;

/// Adds every subcommand to `app`; `*action` is set to the one the user chose.
void RegisterCommands(CLI::App& app, Action* action);

}  // namespace ampc::cli

namespace ampc::cli {

// One registration function per subcommand (defined in cmd_NAME.cc).
void RegisterSolversCommand(CLI::App& app, Action* action);
void RegisterSimulateCommand(CLI::App& app, Action* action);
void RegisterLinearizeCommand(CLI::App& app, Action* action);
void RegisterStudyCommand(CLI::App& app, Action* action);
void RegisterQpBenchCommand(CLI::App& app, Action* action);
void RegisterIdentifyCommand(CLI::App& app, Action* action);
void RegisterAutotuneCommand(CLI::App& app, Action* action);
void RegisterSweepCommand(CLI::App& app, Action* action);
/// `ampc plants` (cmd_plants.cc): the plant table.
void RegisterPlantsCommand(CLI::App& app, Action* action);
/// `ampc export` (cmd_export.cc): a controller as C99 sources.
void RegisterExportCommand(CLI::App& app, Action* action);
/// `study identified` (cmd_study_identified.cc), added under `study`.
void AddIdentifiedStudyCommand(CLI::App* study, Action* action);
/// `study run` (cmd_study_run.cc), added under `study`.
void AddSystemStudyCommand(CLI::App* study, Action* action);
/// Noise seeds of the option `field`: "A..B" (inclusive) or "a,b,c", none repeated
/// (cmd_study.cc). @throws InputError naming `field`.
std::vector<std::uint64_t> ParseSeeds(const std::string& text, const std::string& field);

/// Adds the subcommand `name` whose options live in an Options object (returned, for
/// the caller to declare them on) and whose action is run(options).
template <typename Options>
std::pair<CLI::App*, std::shared_ptr<Options>> AddCommand(CLI::App& app, Action* action,
                                                          const std::string& name,
                                                          const std::string& description,
                                                          int (*run)(const Options&)) {
  auto options = std::make_shared<Options>();
  CLI::App* sub = app.add_subcommand(name, description);
  sub->callback(
      [options, action, run] { *action = [options, run] { return run(*options); }; });
  return {sub, options};
}

// The options several subcommands share, declared once.

/// `--plant full|rigid|pendulum` (required): the plant fidelity.
void AddPlantOption(CLI::App* sub, std::string* plant);
/// `--out PATH` (required): `what` says what is written there.
void AddOutOption(CLI::App* sub, std::string* out, const std::string& what);
/// `--quiet`: no progress or messages on standard error.
void AddQuietFlag(CLI::App* sub, bool* quiet);
/// `--params FILE`: plant parameters YAML (defaults when not given).
void AddParamsOption(CLI::App* sub, std::string* params_file);
/// `--ts S`: a sample time; `what` says of what.
void AddTsOption(CLI::App* sub, double* ts, const std::string& what);
/// `--config FILE`: a study configuration over the paper defaults.
void AddConfigOption(CLI::App* sub, std::string* config, const std::string& what);

/// `--mpi`: distribute the runs over the MPI ranks.
void AddMpiFlag(CLI::App* sub, bool* mpi);

/// Where the runs go: MPI ranks (with `--mpi`, or when started by an MPI launcher), else
/// `threads` threads of this process. @throws InputError when MPI is asked for and this
/// build has none.
std::unique_ptr<JobRunner> MakeRunner(bool mpi, int threads);

/// This process's rank as an MPI launcher announced it (0 when not started by one), so
/// that an error found before MPI starts is printed once, not once per rank.
int LauncherRank();

/// Checks a `--rho` grid: each value at least the last link's mass of `params`, the
/// values strictly increasing. @throws InputError naming --rho.
void CheckRhoGridOption(const std::vector<double>& rho, const PlantParameters& params);

/// What `ampc identify` prints of an identification (the fit per grid point, the
/// validation on held-out data, the order scan), `k_steps` the validation horizon.
std::string IdentifyReport(const LogIdentification& result, int k_steps);

/// `message` and a newline on standard error, unless `quiet`.
void Note(bool quiet, const std::string& message);

/// The plant of `--params` (the defaults for "").
PlantParameters LoadParamsOption(const std::string& params_file);

/// Comma-separated finite numbers of the option `field`. @throws InputError.
std::vector<double> SplitNumbers(const std::string& text, const std::string& field);

/// `--dump-qps DIR [--dump-steps N] [--dump-every K]` (simulate, study): the QPs of the
/// MPC steps 0, K, 2K, … (at most N per controller) as `.mat` files in the layout of
/// data/README.md, `DIR/NAME_stepKKKKKK.mat` (NAME the controller, KKKKKK the control
/// step), so that `ampc qp-bench --suite DIR` or any external solver runs on them.
struct QpDumpOptions {
  std::string dir;  ///< Empty: no dump.
  int steps = 10;   ///< N, ≥ 1.
  int every = 1;    ///< K, ≥ 1.
  /// What the runs keep (nothing without --dump-qps).
  QpCapture Capture() const;
};
void AddQpDumpOptions(CLI::App* sub, QpDumpOptions* dump);

/// The folder of QP files written whole or not at all (OutputFolder: absent, or holding
/// only the files this dump writes for `controllers`). Checked before the runs.
/// @throws InputError naming --dump-qps when it cannot be used.
void CheckQpDump(const QpDumpOptions& dump, const std::vector<std::string>& controllers);

/// Writes each controller's kept QPs (name, ClosedLoopResult::qps) into the dump folder,
/// staged and published at the end. Returns the number of files written.
int WriteQpDump(
    const QpDumpOptions& dump,
    const std::vector<std::pair<std::string, const std::vector<CapturedQp>*>>& runs);

}  // namespace ampc::cli
