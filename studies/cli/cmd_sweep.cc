// `ampc sweep`: a grid and/or Monte Carlo sweep of study runs, on threads or MPI ranks.

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/sweeps/job_runner.h"
#include "ampc/studies/sweeps/sweep.h"
#include "ampc/studies/sweeps/system_sweep.h"

namespace ampc::cli {
namespace {

struct SweepCliOptions {
  std::string config;
  std::string out;
  int threads = 1;
  bool resume = false;
  bool mpi = false;
  bool no_figures = false;
  bool quiet = false;
  std::string plant;
};

int RunSweepCommand(const SweepCliOptions& o) {
  try {
    CheckThreadCount(o.threads, "--threads");
    // On any plant: the same runner and result format, the rows of SystemSweepTable.
    const bool any_plant = IsSystemSweepFile(o.config);
    if (!any_plant && !o.plant.empty()) {
      throw InputError(o.config, "plant",
                       "--plant needs a sweep on any plant (plant: {model: NAME, ...} in "
                       "the sweep file or its base)");
    }
    std::optional<SweepSpec> spec;
    std::optional<SystemSweepSpec> system_spec;
    std::optional<SweepTable> system_table;
    if (any_plant) {
      system_spec = LoadSystemSweepSpec(o.config, o.plant);
      system_table = SystemSweepTable(*system_spec);
    } else {
      spec = LoadSweepSpec(o.config);
    }
    const std::size_t runs = spec ? spec->runs() : system_spec->runs();
    const std::size_t jobs =
        spec ? spec->jobs() : system_spec->cells() * system_spec->draws();
    const std::size_t controllers =
        spec ? spec->base.controllers.size() : system_spec->base.controllers.size();
    const std::unique_ptr<JobRunner> runner = MakeRunner(o.mpi, o.threads);
    const bool talk = runner->root() && !o.quiet;
    if (talk) {
      std::cerr << "sweep: " << runs << " runs (" << jobs << " jobs × " << controllers
                << " controllers) on " << runner->processes() << " process(es) × "
                << runner->threads() << " thread(s)\n";
    }
    SweepOptions options;
    options.out = o.out;
    options.resume = o.resume;
    options.figures = !o.no_figures;
    const bool tty = isatty(STDERR_FILENO) != 0;
    if (talk) {
      options.progress = [tty](std::size_t done, std::size_t all) {
        if (tty) {
          std::fprintf(stderr, "\rsweep: %zu/%zu runs", done, all);
          if (done == all) std::fputc('\n', stderr);
        } else if (done == all || done % std::max<std::size_t>(1, all / 10) == 0) {
          std::fprintf(stderr, "sweep: %zu/%zu runs\n", done, all);
        }
      };
    }
    try {
      const SweepOutcome r = spec ? RunSweep(*spec, *runner, options)
                                  : RunSweepTable(*system_table, *runner, options);
      if (talk) {
        std::cerr << "sweep: " << r.runs << " rows"
                  << (r.reused
                          ? " (" + std::to_string(r.reused) + " from the interrupted run)"
                          : std::string())
                  << " in " << NumberText(std::round(r.wall_time_s * 10) / 10) << " s → "
                  << r.out.string() << "\n";
      }
    } catch (const InputError&) {
      if (!runner->root()) return 2;  // the root says it
      throw;
    }
    return 0;
  } catch (const InputError& e) {
    if (LauncherRank() != 0) return 2;
    throw;
  }
}

}  // namespace

void RegisterSweepCommand(CLI::App& app, Action* action) {
  auto [sub, opts] =
      AddCommand<SweepCliOptions>(app, action, "sweep",
                                  "A grid and/or Monte Carlo sweep of study runs, on "
                                  "threads or MPI ranks (mpirun -n N ampc sweep …)",
                                  &RunSweepCommand);
  sub->add_option("--config", opts->config, "Sweep file (YAML; see docs in README)")
      ->required();
  AddOutOption(sub, &opts->out,
               "Result folder (new): results.csv, summary.json, sweep.yaml, figures/; "
               "OUT.partial while it runs");
  sub->add_option("--threads", opts->threads, "Threads (per MPI rank)")
      ->capture_default_str();
  sub->add_flag("--resume", opts->resume,
                "Continue the interrupted sweep in OUT.partial (its finished rows kept)");
  sub->add_option("--plant", opts->plant,
                  "Sweep on any plant: the plant row to run on instead of the file's");
  AddMpiFlag(sub, &opts->mpi);
  sub->add_flag("--no-figures", opts->no_figures, "Do not render the PNG figures");
  AddQuietFlag(sub, &opts->quiet);
}

}  // namespace ampc::cli
