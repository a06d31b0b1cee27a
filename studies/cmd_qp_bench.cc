#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "ampc/studies/commands_internal.h"
#include "ampc/studies/output_file.h"
#include "ampc/studies/qp_bench.h"

namespace ampc::cli {

void RegisterQpBenchCommand(CLI::App& app, Action* action) {
  CLI::App* sub = app.add_subcommand(
      "qp-bench", "Run QP backends on every problem file of a folder and judge them");
  auto options = std::make_shared<QpBenchOptions>();
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  sub->add_option("--suite", options->suite_dir, "Folder of .mat problems")->required();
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
  AddOutOption(sub, out.get(), "The JSON result file");
  AddQuietFlag(sub, quiet.get());
  sub->callback([action, options, out, quiet] {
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
