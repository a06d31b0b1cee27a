#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/studies/benchmarks/mpc_scaling.h"
#include "ampc/studies/benchmarks/qp_bench.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/output_file.h"

namespace ampc::cli {

void RegisterQpBenchCommand(CLI::App& app, Action* action) {
  CLI::App* sub = app.add_subcommand(
      "qp-bench", "Run QP backends on every problem file of a folder and judge them");
  auto options = std::make_shared<QpBenchOptions>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto scaling = std::make_shared<MpcScalingOptions>();
  auto mpc_scaling = std::make_shared<bool>(false);
  CLI::Option* suite =
      sub->add_option("--suite", options->suite_dir, "Folder of .mat problems");
  sub->add_flag(
      "--mpc-scaling", *mpc_scaling,
      "Instead of a suite: the MPC scaling study (mass chain over a grid of nx, "
      "nu, p; every backend x formulation, see docs/qp-backends.md)");
  CLI::Option* nx = sub->add_option("--nx", scaling->nx,
                                    "--mpc-scaling: state counts (even), comma separated")
                        ->delimiter(',');
  CLI::Option* nu =
      sub->add_option("--nu", scaling->nu, "--mpc-scaling: input counts, comma separated")
          ->delimiter(',');
  CLI::Option* p =
      sub->add_option("--p", scaling->p, "--mpc-scaling: horizons, comma separated")
          ->delimiter(',');
  sub->add_option("--solvers", options->solvers,
                  "Backends to run, comma separated (default: every available one)")
      ->delimiter(',');
  sub->add_option("--tol", options->tolerance,
                  "Tolerance eps of the solved criterion (residuals and objective)")
      ->capture_default_str();
  sub->add_option("--time-limit", options->time_limit_s,
                  "Time limit per problem and solver, s")
      ->capture_default_str();
  sub->add_option("--max-iterations", options->max_iterations,
                  "Iteration limit per run (in each backend's own unit; raise it to let "
                  "the time limit decide)")
      ->capture_default_str();
  sub->add_option("--repeat", options->repeat,
                  "Runs of each problem and solver (fresh set-up each time); times are "
                  "the medians over them")
      ->capture_default_str();
  sub->add_option("--problems", options->problems,
                  "Only these problems (file stems), comma separated")
      ->delimiter(',');
  sub->add_option(
      "--subset", options->subset,
      "Only the problems of this key of DIR/subsets.json (e.g. dense_subset)");
  sub->add_option("--ipm-mode", options->ipm_mode,
                  "The ipm backend's mode, robust or speed (default: settings' default; "
                  "see docs/qp-backends.md)");
  sub->add_flag("--ipm-profile", options->ipm_profile,
                "Time the ipm backend's phases: per record in the JSON, shares in the "
                "table");
  AddOutOption(sub, out.get(), "The JSON result file");
  AddQuietFlag(sub, quiet.get());
  sub->callback([action, options, out, quiet, scaling, mpc_scaling, suite, nx, nu, p,
                 sub] {
    // Option conflicts are checked when the command runs (InputError: exit 2).
    const auto given = [sub](const char* name) {
      return sub->get_option(name)->count() > 0;
    };
    const bool grid_given = nx->count() + nu->count() + p->count() > 0;
    if (*mpc_scaling) {
      // --tol, --time-limit, --repeat and --solvers carry over; their suite defaults
      // do not (the scaling study has its own, mpc_scaling.h).
      if (given("--tol")) scaling->tolerance = options->tolerance;
      if (given("--time-limit")) scaling->time_limit_s = options->time_limit_s;
      if (given("--repeat")) scaling->min_repeats = options->repeat;
      scaling->solvers = options->solvers;
      std::string conflict;
      for (const char* name : {"--suite", "--problems", "--subset", "--max-iterations",
                               "--ipm-mode", "--ipm-profile"}) {
        if (conflict.empty() && given(name)) conflict = name;
      }
      *action = [scaling, out, quiet, conflict] {
        if (!conflict.empty()) throw InputError(conflict, "", "not with --mpc-scaling");
        scaling->Validate();
        CheckOutputFile(*out);  // before the grid runs
        const bool show = !*quiet;
        const MpcScalingReport report =
            RunMpcScaling(*scaling, [show](const std::string& line) {
              if (show) std::cerr << line << "\n";
            });
        WriteFileAtomically(
            *out, [&report](std::ostream& s) { WriteMpcScalingJson(report, s); });
        WriteMpcScalingMarkdown(report, std::cout);
        return 0;
      };
      return;
    }
    if (grid_given || suite->count() == 0) {
      *action = [grid_given]() -> int {
        if (grid_given) throw InputError("--nx/--nu/--p", "", "only with --mpc-scaling");
        throw InputError("--suite", "", "is required (or --mpc-scaling)");
      };
      return;
    }
    *action = [options, out, quiet] {
      CheckOutputFile(*out);  // before the benchmark runs
      const bool show = !*quiet;
      const QpBenchReport report = RunQpBench(*options, [show](const std::string& line) {
        if (show) std::cerr << line << "\n";
      });
      WriteFileAtomically(*out,
                          [&report](std::ostream& s) { WriteQpBenchJson(report, s); });
      WriteQpBenchMarkdown(report, std::cout);
      return 0;
    };
  });
}

}  // namespace ampc::cli
