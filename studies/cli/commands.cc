#include "ampc/studies/cli/commands_internal.h"

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

#include "ampc/common/input_error.h"
#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/studies/engine/output_file.h"

namespace ampc::cli {

void RegisterCommands(CLI::App& app, Action* action) {
  RegisterSolversCommand(app, action);
  RegisterSimulateCommand(app, action);
  RegisterLinearizeCommand(app, action);
  RegisterStudyCommand(app, action);
  RegisterQpBenchCommand(app, action);
  RegisterIdentifyCommand(app, action);
  RegisterAutotuneCommand(app, action);
  RegisterSweepCommand(app, action);
  RegisterPlantsCommand(app, action);
  RegisterExportCommand(app, action);
}

void AddPlantOption(CLI::App* sub, std::string* plant) {
  sub->add_option("--plant", *plant, "Plant fidelity")
      ->required()
      ->check(CLI::IsMember({"full", "rigid", "pendulum"}));
}

void AddOutOption(CLI::App* sub, std::string* out, const std::string& what) {
  sub->add_option("--out", *out, what)->required();
}

void AddQuietFlag(CLI::App* sub, bool* quiet) {
  sub->add_flag("--quiet", *quiet, "No progress or messages on standard error");
}

void AddParamsOption(CLI::App* sub, std::string* params_file) {
  sub->add_option("--params", *params_file,
                  "Plant parameters YAML (default: the toolkit's robot)");
}

void AddTsOption(CLI::App* sub, double* ts, const std::string& what) {
  sub->add_option("--ts", *ts, what)->capture_default_str();
}

void AddConfigOption(CLI::App* sub, std::string* config, const std::string& what) {
  sub->add_option("--config", *config, what)->check(CLI::ExistingFile);
}

void AddMpiFlag(CLI::App* sub, bool* mpi) {
  sub->add_flag("--mpi", *mpi,
                "Distribute the runs over the MPI ranks (implied under mpirun or srun)");
}

std::unique_ptr<JobRunner> MakeRunner(bool mpi, int threads) {
  if (mpi && !MpiAvailable()) return MakeMpiRunner(threads);  // throws: says why
  if (LaunchedByMpi() && !MpiAvailable()) {
    throw InputError("", "mpirun",
                     "this ampc was built without MPI, so each rank would do all the "
                     "work; rebuild with libopenmpi-dev, or use --threads");
  }
  return mpi || LaunchedByMpi() ? MakeMpiRunner(threads) : MakeThreadRunner(threads);
}

int LauncherRank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK"}) {
    if (const char* v = std::getenv(name); v != nullptr) return std::atoi(v);
  }
  return 0;
}

void Note(bool quiet, const std::string& message) {
  if (!quiet) std::cerr << message << "\n";
}

PlantParameters LoadParamsOption(const std::string& params_file) {
  return params_file.empty() ? PlantParameters{} : LoadPlantParameters(params_file);
}

std::vector<double> SplitNumbers(const std::string& text, const std::string& field) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end == item.c_str() || *end != '\0' || !std::isfinite(x)) {
      throw InputError("", field, "'" + item + "' is not a number");
    }
    v.push_back(x);
  }
  return v;
}

QpCapture QpDumpOptions::Capture() const {
  QpCapture c;
  if (!dir.empty()) {
    c.steps = steps;
    c.every = every;
  }
  return c;
}

void AddQpDumpOptions(CLI::App* sub, QpDumpOptions* dump) {
  auto* dir = sub->add_option("--dump-qps", dump->dir,
                              "Folder to write the MPC steps' QPs into (NAME_stepK.mat, "
                              "the layout of data/README.md; ampc qp-bench --suite DIR)");
  sub->add_option("--dump-steps", dump->steps,
                  "With --dump-qps: the QPs of at most N MPC steps per controller")
      ->capture_default_str()
      ->check(CLI::PositiveNumber)
      ->needs(dir);
  sub->add_option("--dump-every", dump->every,
                  "With --dump-qps: of every K-th control step (0, K, 2K, ...)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber)
      ->needs(dir);
}

namespace {

std::string QpDumpFileName(const std::string& controller, std::size_t step) {
  std::ostringstream s;
  s << controller << "_step";
  s.width(6);
  s.fill('0');
  s << step << ".mat";
  return s.str();
}

std::vector<std::string> QpDumpNames(const QpDumpOptions& dump,
                                     const std::vector<std::string>& controllers) {
  std::vector<std::string> names;
  for (const std::string& c : controllers) {
    for (int i = 0; i < dump.steps; ++i) {
      names.push_back(QpDumpFileName(c, static_cast<std::size_t>(i) * dump.every));
    }
  }
  return names;
}

}  // namespace

void CheckQpDump(const QpDumpOptions& dump, const std::vector<std::string>& controllers) {
  if (dump.dir.empty()) return;
  try {
    OutputFolder::Check(dump.dir, QpDumpNames(dump, controllers));
  } catch (const InputError& e) {
    throw InputError("", "--dump-qps", e.what());
  }
}

int WriteQpDump(
    const QpDumpOptions& dump,
    const std::vector<std::pair<std::string, const std::vector<CapturedQp>*>>& runs) {
  if (dump.dir.empty()) return 0;
  std::vector<std::string> controllers;
  for (const auto& [name, qps] : runs) controllers.push_back(name);
  OutputFolder folder(dump.dir, QpDumpNames(dump, controllers));
  int files = 0;
  for (const auto& [name, qps] : runs) {
    for (const CapturedQp& c : *qps) {
      QpProblem qp = c.problem;
      qp.name = QpDumpFileName(name, c.step);
      WriteQpMatFile(folder.staging() / qp.name, qp);
      ++files;
    }
  }
  folder.Publish();
  return files;
}

}  // namespace ampc::cli
