// `ampc study run`: the configured controllers on any plant of the plant table and the
// configured scenario, over one or more noise seeds (studies/engine/system_study.h).

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ampc/studies/cli/commands_internal.h"
#include "ampc/studies/engine/interrupt.h"
#include "ampc/studies/engine/output_file.h"
#include "ampc/studies/engine/system_study.h"

namespace ampc::cli {
namespace {

struct SystemStudyOptions {
  std::string config;
  std::string out;
  std::string plant;
  std::optional<std::string> seeds;  // given, even as '': checked
  int threads = 1;
  bool no_figures = false;
  bool quiet = false;
};

int RunSystemStudyCommand(const SystemStudyOptions& o) {
  SystemStudyConfig config = LoadSystemStudyConfig(o.config, o.plant);
  if (o.seeds) config.seeds = ParseSeeds(*o.seeds, "--seeds");
  CheckThreadCount(o.threads, "--threads");
  // Before the runs: the folder must be usable (as study paper checks it).
  OutputFolder::Check(o.out,
                      {"metrics.json", "config.yaml", "report.md", "traces", "figures"});
  CheckInputsOutsideFolder(o.out, {o.config});
  const FolderLock lock(o.out);  // no other run writes this folder meanwhile
  const bool progress = !o.quiet && isatty(STDERR_FILENO);
  if (progress) {
    std::cerr << "ampc study run: " << config.controllers.size() << " controller(s) × "
              << config.seeds.size() << " seed(s) on " << config.plant_name << "\n";
  }
  SystemStudyResult result;
  try {
    result = RunSystemStudy(config, o.threads);
    WriteSystemStudy(result, o.out, !o.no_figures);
  } catch (const Interrupted& e) {
    throw Interrupted(e.signal(), o.out + " left as it was; rerun the command");
  }
  const std::filesystem::path report = std::filesystem::path(o.out) / "report.md";
  std::cout << "report: " << report.string() << "\n";
  const std::vector<std::string> failed = FailedSystemRuns(result);
  if (!failed.empty()) {
    throw std::runtime_error(std::to_string(failed.size()) +
                             " run(s) failed (listed in " + report.string() +
                             "); the first: " + failed.front());
  }
  return 0;
}

}  // namespace

void AddSystemStudyCommand(CLI::App* study, Action* action) {
  const auto [sub, o] = AddCommand(
      *study, action, "run",
      "The configured controllers on any plant of the table (`ampc plants`) and the "
      "configured scenario, over noise seeds",
      &RunSystemStudyCommand);
  sub->add_option(
         "--config", o->config,
         "Study file (YAML): plant, controllers, their sections, scenario, seeds")
      ->required()
      ->check(CLI::ExistingFile);
  AddOutOption(sub, &o->out,
               "Output folder (new, or a previous study's: replaced when the run is "
               "complete)");
  sub->add_option("--plant", o->plant,
                  "Run on this plant row instead of the file's plant.model (the file's "
                  "parameters kept where the row has them)");
  sub->add_option("--seeds", o->seeds,
                  "Noise seeds (A..B or a,b,c), replacing the file's `seeds:`");
  sub->add_option("--threads", o->threads,
                  "Threads for the runs (the result does not depend on it)")
      ->capture_default_str();
  sub->add_flag("--no-figures", o->no_figures, "Do not render the PNG figures");
  AddQuietFlag(sub, &o->quiet);
}

}  // namespace ampc::cli
