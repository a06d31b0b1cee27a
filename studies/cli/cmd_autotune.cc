// `ampc autotune`: one controller's registered parameters tuned against the scenario
// cost.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/tuning/autotune.h"
#include "ampc/studies/tuning/system_tuning.h"

namespace ampc::cli {
namespace {

struct AutotuneCliOptions {
  std::string controller;
  std::string config;
  std::optional<int> budget;
  std::optional<int> budget_per_parameter;
  int restart = 0;
  std::optional<std::uint64_t> seed;
  std::optional<std::string> plant;
  int threads = 1;
  bool resume = false;
  std::string log;
  std::string out;
  bool quiet = false;
  bool mpi = false;
};

std::string Duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  return t >= 60 ? std::to_string(t / 60) + "m" + std::to_string(t % 60) + "s"
                 : std::to_string(t) + "s";
}

// A progress bar on standard error: evaluations, best cost, ETA.
void ShowProgress(const std::string& name, const AutotuneProgress& p) {
  constexpr int kWidth = 30;
  const double done = static_cast<double>(p.evaluations) / std::max(1, p.budget);
  const int bar = static_cast<int>(done * kWidth);
  const double eta = p.evaluations > 0 ? p.elapsed_s * (1.0 / done - 1.0) : NAN;
  std::fprintf(stderr, "\rautotune %s [%s%s] %d/%d best %.6g ETA %s   ", name.c_str(),
               std::string(static_cast<std::size_t>(bar), '#').c_str(),
               std::string(static_cast<std::size_t>(kWidth - bar), '.').c_str(),
               p.evaluations, p.budget, p.best, Duration(eta).c_str());
  if (p.evaluations >= p.budget) std::fputc('\n', stderr);
}

int RunAutotuneOn(const AutotuneCliOptions& o);

int RunAutotune(const AutotuneCliOptions& o) {
  try {
    return RunAutotuneOn(o);
  } catch (const InputError&) {
    if (LauncherRank() != 0) return 2;  // rank 0 says it
    throw;
  }
}

// The command-line overrides of the tuning settings; the field a budget came from.
std::string ApplyTuningOverrides(const AutotuneCliOptions& o, TuningSettings* t) {
  std::string budget_field;
  if (o.budget) {
    if (*o.budget < 2) throw InputError("", "--budget", "must be >= 2");
    t->budget = *o.budget;
    t->budget_per_parameter = 0;
    budget_field = "--budget";
  }
  if (o.budget_per_parameter) {
    if (o.budget) {
      throw InputError("", "--budget-per-parameter", "give --budget or this, not both");
    }
    if (*o.budget_per_parameter < 1) {
      throw InputError("", "--budget-per-parameter", "must be >= 1");
    }
    t->budget_per_parameter = *o.budget_per_parameter;
    budget_field = "--budget-per-parameter";
  }
  if (o.restart < 0) throw InputError("", "--restart", "must be >= 0");
  if (o.seed) t->seed = *o.seed;
  return budget_field;
}

// Whether the run is on any plant: a file with `plant: {model: ...}`, or --plant naming
// a row of the plant table (not a fidelity of the robot's tuning).
bool OnAnyPlant(const AutotuneCliOptions& o) {
  const bool fidelity = o.plant && (*o.plant == "full" || *o.plant == "rigid");
  if (!o.config.empty() && IsSystemFile(o.config)) return true;
  if (o.plant && !fidelity) {
    if (o.config.empty()) {
      throw InputError("", "--plant",
                       "'" + *o.plant +
                           "' needs --config FILE with plant:, controllers: and "
                           "scenario: (the any-plant study form); full or rigid choose "
                           "the robot's tuning fidelity");
    }
    throw InputError(o.config, "plant",
                     "--plant " + *o.plant +
                         " needs an any-plant file (plant: {model: NAME, ...}); this is "
                         "a robot study file, whose --plant is full or rigid");
  }
  return false;
}

// The search options of the command line, its output files checked first.
AutotuneOptions CliAutotuneOptions(const AutotuneCliOptions& o,
                                   const std::string& budget_field) {
  CheckThreadCount(o.threads, "--threads");
  CheckOutputFile(o.out, {o.config});
  AutotuneOptions options;
  options.controller = o.controller;
  options.threads = o.threads;
  options.log = o.log.empty() ? o.out + ".evaluations.csv" : o.log;
  CheckOutputFile(options.log, {o.config, o.out});
  options.resume = o.resume;
  options.restart = o.restart;
  options.budget_field = budget_field;
  return options;
}

// The failed candidates and the progress bar on stderr, unless --quiet.
void AddCliReporting(const AutotuneCliOptions& o, AutotuneOptions* options) {
  if (!o.quiet) {
    options->failed = [progress = isatty(STDERR_FILENO) != 0](int evaluation,
                                                              const std::string& why) {
      std::cerr << (progress ? "\n" : "") << "autotune: candidate " << evaluation
                << " scored as failed: " << why << "\n";
    };
  }
  if (!o.quiet && isatty(STDERR_FILENO)) {
    options->progress = [name = o.controller](const AutotuneProgress& p) {
      ShowProgress(name, p);
    };
  }
}

// One line per tuned parameter at a bound of its search box.
void PrintBoundHits(const std::string& controller, const std::vector<BoundHit>& hits) {
  for (const BoundHit& h : hits) {
    std::cout << controller << ": " << h.name << " = " << NumberText(h.value)
              << " is at its " << (h.upper ? "upper" : "lower") << " search bound "
              << NumberText(h.bound) << "\n";
  }
}

int RunAutotuneOnSystem(const AutotuneCliOptions& o) {
  SystemTuningConfig config = LoadSystemTuningConfig(o.config, o.plant.value_or(""));
  const std::string budget_field = ApplyTuningOverrides(o, &config.tuning);
  AutotuneOptions options = CliAutotuneOptions(o, budget_field);
  const std::unique_ptr<JobRunner> runner = MakeRunner(o.mpi, o.threads);
  options.runner = runner.get();
  if (!runner->root()) {
    AutotuneSystem(config, options);
    return 0;
  }
  AddCliReporting(o, &options);
  const AutotuneResult r = AutotuneSystem(config, options);
  WriteFileAtomically(
      o.out, [&](std::ostream& out) { out << TunedSystemConfigYaml(config, r); });
  std::cout << o.controller << " on " << config.study.plant_name << ": hand-tuned cost "
            << NumberText(r.hand_cost) << ", tuned " << NumberText(r.tuned_cost)
            << " after " << r.evaluations << " evaluations; wrote " << o.out
            << " (evaluations in " << options.log.string() << "); best found at "
            << "evaluation " << r.last_improvement << "\n";
  PrintBoundHits(o.controller, r.at_bound);
  return 0;
}

int RunAutotuneOn(const AutotuneCliOptions& o) {
  if (OnAnyPlant(o)) return RunAutotuneOnSystem(o);
  StudyConfig config = o.config.empty() ? StudyConfig{} : LoadStudyConfig(o.config);
  const std::string budget_field = ApplyTuningOverrides(o, &config.tuning);
  if (o.plant) config.tuning.plant = *o.plant;
  AutotuneOptions options = CliAutotuneOptions(o, budget_field);
  const std::unique_ptr<JobRunner> runner = MakeRunner(o.mpi, o.threads);
  options.runner = runner.get();
  if (!runner->root()) {  // a helper rank: the same search, no files, no words
    Autotune(config, options);
    return 0;
  }
  AddCliReporting(o, &options);
  const AutotuneResult r = Autotune(config, options);
  WriteFileAtomically(o.out,
                      [&](std::ostream& out) { out << TunedConfigYaml(config, r); });
  std::cout
      << o.controller << ": hand-tuned cost " << NumberText(r.hand_cost) << ", tuned "
      << NumberText(r.tuned_cost) << " after " << r.evaluations << " evaluations ("
      << r.reused
      << " of them repeated points, answered from the log or an earlier evaluation); "
         "wrote "
      << o.out << " (evaluations in " << options.log.string() << "); best found at "
      << "evaluation " << r.last_improvement << "\n";
  PrintBoundHits(o.controller, r.at_bound);
  return 0;
}

}  // namespace

void RegisterAutotuneCommand(CLI::App& app, Action* action) {
  const auto [sub, o] = AddCommand(
      app, action, "autotune",
      "Tune one controller's registered parameters against the scenario cost (NLopt: a "
      "global stage, then a local derivative-free polish, in one budget)",
      &RunAutotune);
  sub->add_option("--controller", o->controller, "Controller to tune (a registered name)")
      ->required();
  AddConfigOption(
      sub, &o->config,
      "Study configuration: scenario, plant, the hand-tuned section to start "
      "from, and the tuning: section (budget, algorithms, cost weights, seeds)");
  sub->add_option(
      "--budget", o->budget,
      "Evaluations (overrides tuning.budget and tuning.budget_per_parameter)");
  sub->add_option("--budget-per-parameter", o->budget_per_parameter,
                  "Evaluations per tuned parameter (overrides "
                  "tuning.budget_per_parameter; default 40)");
  sub->add_option(
         "--restart", o->restart,
         "Which independent restart to run (0: from the hand-tuned point; k >= 1: "
         "randomized global stage, seed tuning.seed + k)")
      ->capture_default_str();
  sub->add_option("--seed", o->seed,
                  "Seed of the stochastic global algorithms (overrides tuning.seed)");
  sub->add_option("--plant", o->plant,
                  "Robot study file: the fidelity the candidates run on (full or rigid, "
                  "default rigid); any-plant file (plant: {model: ...}): the plant row "
                  "to tune on instead of the file's");
  sub->add_option("--threads", o->threads,
                  "Threads for the evaluations (the result does not depend on it)")
      ->capture_default_str();
  sub->add_flag("--resume", o->resume,
                "Continue an interrupted run from its evaluation log (same result as "
                "an uninterrupted one)");
  sub->add_option("--log", o->log, "Evaluation log (CSV; default OUT.evaluations.csv)");
  AddOutOption(sub, &o->out, "The tuned study configuration (YAML, loads with --config)");
  AddQuietFlag(sub, &o->quiet);
  AddMpiFlag(sub, &o->mpi);
}

}  // namespace ampc::cli
