#include <unistd.h>

#include <cstdint>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/studies/commands_internal.h"
#include "ampc/studies/output_file.h"
#include "ampc/studies/study_engine.h"
#include "ampc/studies/study_output.h"

namespace ampc::cli {

namespace {

// "A..B" (inclusive) or "a,b,c": non-negative integers.
std::vector<std::uint64_t> ParseSeeds(const std::string& text, const std::string& field) {
  std::vector<std::uint64_t> seeds;
  const auto number = [&](const std::string& t) {
    if (t.empty() || t.find_first_not_of("0123456789") != std::string::npos ||
        t.size() > 18) {
      throw InputError("", field,
                       "'" + t + "' is not a non-negative integer (A..B or a,b,c)");
    }
    return static_cast<std::uint64_t>(std::stoull(t));
  };
  if (const auto dots = text.find(".."); dots != std::string::npos) {
    const std::uint64_t a = number(text.substr(0, dots)),
                        b = number(text.substr(dots + 2));
    if (b < a || b - a >= 10000) {
      throw InputError("", field, "expected A..B with A <= B, at most 10000 seeds");
    }
    for (std::uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    return seeds;
  }
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) seeds.push_back(number(item));
  if (seeds.empty()) throw InputError("", field, "no seeds");
  return seeds;
}

}  // namespace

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
    std::string seeds;
    int threads = 1;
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
  paper->add_option("--seeds", opts->seeds,
                    "Also run every controller over these noise seeds (A..B or a,b,c): "
                    "statistics.json, and statistics and claims over them in the report");
  paper
      ->add_option("--threads", opts->threads,
                   "Threads for the runs over seeds (the result does not depend on it)")
      ->capture_default_str();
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
      if (!opts->seeds.empty()) {
        if (opts->threads < 1) throw InputError("", "--threads", "must be >= 1");
        options.seeds = ParseSeeds(opts->seeds, "--seeds");
        options.seed_runs = RunStudyOverSeeds(config, options.seeds, opts->threads);
      }
      WriteStudyOutputs(config, runs, options);
      std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
      return 0;
    };
  });
}

}  // namespace ampc::cli
