#include <unistd.h>

#include <iostream>

#include "ampc/common/input_error.h"
#include "ampc/studies/commands_internal.h"
#include "ampc/studies/output_file.h"
#include "ampc/studies/study_engine.h"
#include "ampc/studies/study_output.h"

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
  AddConfigOption(paper, &opts->config,
                  "Study configuration (YAML) over the paper defaults (see "
                  "studies/paper_study.yaml)");
  AddOutOption(paper, &opts->out,
               "Output folder (new, or a previous study's: replaced when the run is "
               "complete)");
  paper
      ->add_option("--controllers", opts->controllers,
                   "Run only these controllers (comma-separated), overriding the file")
      ->delimiter(',');
  AddQuietFlag(paper, &opts->quiet);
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
      OutputFolder::Check(opts->out, StudyOutputNames());  // before minutes of work
      const bool progress = !opts->quiet && isatty(STDERR_FILENO);
      const std::vector<StudyRun> runs = RunStudy(config, [progress](const StudyRun& r) {
        if (!progress) return;
        std::cerr << "ampc study: " << r.name << " done in " << r.result.wall_time_s
                  << " s" << (r.result.metrics.fell ? " (fell)" : "") << "\n";
      });
      StudyOutputOptions options;
      options.out_dir = opts->out;
      options.figures = !opts->no_figures;
      WriteStudyOutputs(config, runs, options);
      std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
      return 0;
    };
  });
}

}  // namespace ampc::cli
