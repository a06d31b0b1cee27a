#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ampc/common/input_error.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/engine/study_output.h"
#include "ampc/studies/report/paper_settings.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/tuning/fair_study.h"
#include "ampc/studies/tuning/system_fair_study.h"
#include "ampc/studies/tuning/system_tuning.h"

namespace ampc::cli {

namespace {

// A study whose runs over seeds failed (threw: RunMetrics::error) is written whole, the
// report listing them, and then fails: exit 1, the count and the first on standard error.
void ThrowIfRunsFailed(const std::vector<std::string>& failed,
                       const std::filesystem::path& report) {
  if (failed.empty()) return;
  throw std::runtime_error(std::to_string(failed.size()) +
                           " run(s) over the noise seeds failed (listed in " +
                           report.string() + "); the first: " + failed.front());
}

}  // namespace

// "A..B" (inclusive) or "a,b,c": non-negative integers, none repeated.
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
  if (text.empty()) throw InputError("", field, "is empty (expected A..B or a,b,c)");
  if (text.back() == ',') {
    throw InputError("", field, "'" + text + "' ends with a comma (expected a,b,c)");
  }
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    const std::uint64_t seed = number(item);
    // A repeated seed would count one noise realization twice (n too large).
    if (std::find(seeds.begin(), seeds.end(), seed) != seeds.end()) {
      throw InputError("", field, "seed " + std::to_string(seed) + " is repeated");
    }
    seeds.push_back(seed);
  }
  if (seeds.empty()) throw InputError("", field, "no seeds");
  return seeds;
}

void RegisterStudyCommand(CLI::App& app, Action* action) {
  CLI::App* study =
      app.add_subcommand("study", "Run a study of the cascades on a scenario");
  study->require_subcommand(1);
  AddIdentifiedStudyCommand(study, action);
  AddSystemStudyCommand(study, action);
  CLI::App* paper = study->add_subcommand(
      "paper",
      "The paper's comparison: every configured cascade on the `paper` scenario");
  struct Options {
    std::string config;
    std::string out;
    std::vector<std::string> controllers;
    bool quiet = false;
    bool no_figures = false;
    std::optional<std::string> seeds;  // given, even as '': checked
    int threads = 1;
    std::string settings = "ours";
    QpDumpOptions dump;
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
  paper->add_option(
      "--seeds", opts->seeds,
      "Also run every controller over these noise seeds (A..B or a,b,c): "
      "statistics.json, and statistics and claims over them in the report "
      "(with the config's uncertainty.plant each seed also draws the plant)");
  paper
      ->add_option("--threads", opts->threads,
                   "Threads for the controllers' runs and the runs over seeds (the "
                   "result does not depend on it)")
      ->capture_default_str();
  paper
      ->add_option("--settings", opts->settings,
                   "Settings set: ours (the configuration as given; the report's "
                   "departures table runs the paper's values beside it) or paper (the "
                   "paper's controller values applied over the configuration)")
      ->check(CLI::IsMember({"ours", "paper"}))
      ->capture_default_str();
  AddQpDumpOptions(paper, &opts->dump);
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
        CheckComputeTimes(config, opts->config);
      }
      const bool paper_settings = opts->settings == "paper";
      if (paper_settings) ApplyPaperSettings(&config);
      OutputFolder::Check(opts->out, StudyOutputNames());  // before minutes of work
      CheckQpDump(opts->dump, config.controllers);
      CheckInputsOutsideFolder(opts->out, {opts->config, opts->dump.dir});
      CheckInputsOutsideFolder(opts->dump.dir, {opts->config, opts->out});
      const FolderLock lock(opts->out);  // no other run writes this folder meanwhile
      std::optional<FolderLock> dump_lock;
      if (!opts->dump.dir.empty()) dump_lock.emplace(opts->dump.dir);
      const bool progress = !opts->quiet && isatty(STDERR_FILENO);
      CheckThreadCount(opts->threads, "--threads");
      StudyOutputOptions options;
      options.out_dir = opts->out;
      options.figures = !opts->no_figures;
      if (opts->seeds) options.seeds = ParseSeeds(*opts->seeds, "--seeds");
      try {
        const std::vector<StudyRun> runs = RunStudy(
            config,
            [progress](const StudyRun& r) {
              if (!progress) return;
              std::cerr << "ampc study: " << r.name << " done in " << r.result.wall_time_s
                        << " s" << (r.result.metrics.fell ? " (fell)" : "")
                        << (r.result.metrics.diverged ? " (diverged)" : "") << "\n";
            },
            opts->threads, opts->dump.Capture());
        if (!options.seeds.empty()) {
          options.seed_runs = RunStudyOverSeeds(config, options.seeds, opts->threads);
        }
        options.departures = paper_settings
                                 ? PaperSettingsDepartures(config, runs)
                                 : MeasureDepartures(config, runs, opts->threads);
        // The same runs with the sensor noise off: how much of the effort is noise
        // (the runs themselves when the configured noise is off already).
        StudyConfig quiet = config;
        quiet.scenario.noise.sigma_x = 0.0;
        quiet.scenario.noise.sigma_theta = 0.0;
        options.noise_free = quiet.scenario.noise == config.scenario.noise
                                 ? runs
                                 : RunStudy(quiet, {}, opts->threads);
        WriteStudyOutputs(config, runs, options);
        if (!opts->dump.dir.empty()) {
          std::vector<std::pair<std::string, const std::vector<CapturedQp>*>> kept;
          for (const StudyRun& r : runs) kept.emplace_back(r.name, &r.result.qps);
          const int files = WriteQpDump(opts->dump, kept);
          Note(opts->quiet, "ampc study: wrote " + std::to_string(files) +
                                " QP files to " + opts->dump.dir);
        }
      } catch (const Interrupted& e) {
        throw Interrupted(e.signal(), opts->out + " left as it was; rerun the command");
      }
      std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
      ThrowIfRunsFailed(FailedRuns(options.seed_runs), options.out_dir / "report.md");
      return 0;
    };
  });

  CLI::App* fair = study->add_subcommand(
      "fair",
      "Every configured cascade autotuned with the same budget, cost and seeds, then "
      "hand-tuned and tuned sets compared on the tuning scenario and a held-out one");
  struct FairCli {
    std::string config;
    std::string out;
    std::optional<int> budget;
    std::optional<int> budget_per_parameter;
    std::optional<int> restarts;
    std::optional<double> widen;
    std::optional<std::string> seeds;  // given, even as '': checked
    std::optional<std::string> held_out_seeds;
    int threads = 1;
    bool resume = false;
    bool quiet = false;
    bool no_figures = false;
    bool check_budget = false;
    std::string plant;
  };
  auto f = std::make_shared<FairCli>();
  AddConfigOption(fair, &f->config,
                  "Study configuration: scenario, plant, hand-tuned sections, tuning:, "
                  "held_out:");
  fair->add_option("--budget", f->budget,
                   "Evaluations per cascade and restart, the same for every cascade "
                   "(overrides tuning.budget and tuning.budget_per_parameter)");
  fair->add_option("--budget-per-parameter", f->budget_per_parameter,
                   "Evaluations per tuned parameter and restart (overrides "
                   "tuning.budget_per_parameter; default 40)");
  fair->add_option(
      "--restarts", f->restarts,
      "Independent searches per cascade (overrides tuning.restarts; default 2)");
  fair->add_option("--widen-at-bound", f->widen,
                   "Re-tune cascades whose parameters end at a search bound in a box "
                   "widened by FACTOR on those sides (overrides tuning.widen)");
  fair->add_option("--seeds", f->seeds,
                   "Noise seeds of the evaluation on the tuning scenario (overrides "
                   "tuning.evaluation_seeds; default 2..6)");
  fair->add_option("--held-out-seeds", f->held_out_seeds,
                   "Noise seeds of the evaluation on the held-out scenario (overrides "
                   "held_out.seeds; default 101..105)");
  fair->add_option("--threads", f->threads,
                   "Searches and runs evaluated in parallel (the result does not "
                   "depend on it)")
      ->capture_default_str();
  fair->add_flag("--resume", f->resume,
                 "Continue an interrupted run in DIR from its evaluation logs");
  fair->add_flag("--check-budget", f->check_budget,
                 "Also run the study at twice the budget (DIR/budget_2x) and mark every "
                 "tuned verdict that changes 'not converged'");
  fair->add_flag("--no-figures", f->no_figures,
                 "Do not render figures/tuning_curves.png");
  AddOutOption(fair, &f->out,
               "Output folder (new or empty; with --resume, the interrupted run's)");
  AddQuietFlag(fair, &f->quiet);
  fair->add_option("--plant", f->plant,
                   "Any-plant file (plant: {model: ...}): the plant row to run on "
                   "instead of the file's");
  fair->callback([f, action] {
    *action = [f] {
      // The command-line overrides, the same on the robot's file and on any plant's.
      FairStudyOptions options;
      std::optional<FolderLock> lock;  // no other run writes the folder meanwhile
      const auto overrides = [&](TuningSettings* t,
                                 std::vector<std::uint64_t>* held_out_seeds) {
        if (f->budget) {
          if (*f->budget < 2) throw InputError("", "--budget", "must be >= 2");
          t->budget = *f->budget;
          t->budget_per_parameter = 0;
          options.budget_field = "--budget";
        }
        if (f->budget_per_parameter) {
          if (f->budget) {
            throw InputError("", "--budget-per-parameter",
                             "give --budget or this, not both");
          }
          if (*f->budget_per_parameter < 1) {
            throw InputError("", "--budget-per-parameter", "must be >= 1");
          }
          t->budget_per_parameter = *f->budget_per_parameter;
          options.budget_field = "--budget-per-parameter";
        }
        if (f->restarts) {
          if (*f->restarts < 1) throw InputError("", "--restarts", "must be >= 1");
          t->restarts = *f->restarts;
        }
        if (f->widen) {
          if (!(*f->widen >= 1.0)) {
            throw InputError("", "--widen-at-bound", "must be >= 1");
          }
          t->widen = *f->widen;
        }
        CheckThreadCount(f->threads, "--threads");
        options.out_dir = f->out;
        CheckInputsOutsideFolder(f->out, {f->config});
        lock.emplace(f->out);
        if (f->seeds) {
          t->evaluation_seeds = ParseSeeds(*f->seeds, "--seeds");
          options.seeds_field = "--seeds";
        }
        if (f->held_out_seeds) {
          *held_out_seeds = ParseSeeds(*f->held_out_seeds, "--held-out-seeds");
          options.held_out_seeds_field = "--held-out-seeds";
        }
        options.threads = f->threads;
        options.resume = f->resume;
        options.figures = !f->no_figures;
        options.check_budget = f->check_budget;
        const bool quiet = f->quiet;
        options.progress = [quiet](const std::string& line) { Note(quiet, line); };
      };
      if ((!f->config.empty() && IsSystemFile(f->config)) || !f->plant.empty()) {
        if (f->config.empty() || !IsSystemFile(f->config)) {
          throw InputError(f->config, f->config.empty() ? "--plant" : "plant",
                           "--plant needs an any-plant file (--config FILE with plant: "
                           "{model: NAME, ...}, controllers: and scenario:)");
        }
        SystemTuningConfig config = LoadSystemTuningConfig(f->config, f->plant);
        overrides(&config.tuning, &config.held_out_seeds);
        const SystemFairResult r = RunSystemFairStudy(config, options);
        std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
        std::size_t errors = 0;
        for (const SystemRanking& k : r.rankings) {
          for (const SystemRankingRow& row : k.rows) errors += row.errors;
        }
        if (errors > 0) {
          throw std::runtime_error(std::to_string(errors) +
                                   " evaluation run(s) diverged or failed (listed in " +
                                   (options.out_dir / "report.md").string() + ")");
        }
        return 0;
      }
      StudyConfig config = f->config.empty() ? StudyConfig{} : LoadStudyConfig(f->config);
      overrides(&config.tuning, &config.held_out.seeds);
      const FairStudyResult r = RunFairStudy(config, options);
      std::cout << "report: " << (options.out_dir / "report.md").string() << "\n";
      std::vector<std::string> failed;
      for (const auto* s : {&r.hand, &r.tuned, &r.hand_held_out, &r.tuned_held_out}) {
        for (std::string& line : FailedRuns(*s)) failed.push_back(std::move(line));
      }
      ThrowIfRunsFailed(failed, options.out_dir / "report.md");
      return 0;
    };
  });
}

}  // namespace ampc::cli
