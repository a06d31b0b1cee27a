#include <unistd.h>

#include <iostream>

#include "ampc/solvers/input_error.h"
#include "ampc/studies/commands_internal.h"
#include "ampc/studies/paper_study.h"

namespace ampc::cli {

void RegisterStudyCommand(CLI::App& app, Action* action) {
  CLI::App* study =
      app.add_subcommand("study", "Run a study of the cascades on a scenario");
  study->require_subcommand(1);
  CLI::App* paper = study->add_subcommand(
      "paper",
      "The paper's comparison: every configured cascade on the `paper` scenario");
  struct Options {
    std::string config;
    std::string out;
    std::vector<std::string> controllers;
    bool quiet = false;
    bool no_figures = false;
  };
  auto opts = std::make_shared<Options>();
  paper
      ->add_option("--config", opts->config,
                   "Study configuration (YAML) over the paper defaults "
                   "(see studies/paper_study.yaml)")
      ->check(CLI::ExistingFile);
  paper->add_option("--out", opts->out, "Output folder")->required();
  paper
      ->add_option("--controllers", opts->controllers,
                   "Run only these controllers (comma-separated), overriding the file")
      ->delimiter(',');
  paper->add_flag("--quiet", opts->quiet, "No progress on standard error");
  paper->add_flag("--no-figures", opts->no_figures, "Do not render the PNG figures");
  paper->callback([opts, action] {
    *action = [opts] {
      StudyConfig config =
          opts->config.empty() ? StudyConfig{} : LoadStudyConfig(opts->config);
      if (!opts->controllers.empty()) {
        // Validate the names through the same parser as the file.
        std::string list = "controllers: [";
        for (std::size_t i = 0; i < opts->controllers.size(); ++i) {
          list += (i ? ", " : "") + opts->controllers[i];
        }
        config.controllers = ParseStudyConfig(list + "]", "--controllers").controllers;
      }
      StudyOptions options;
      options.out_dir = opts->out;
      options.figures = !opts->no_figures;
      options.progress = !opts->quiet && isatty(STDERR_FILENO);
      const std::vector<StudyRun> runs = RunStudy(config, options);
      std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
      return 0;
    };
  });
}

}  // namespace ampc::cli
