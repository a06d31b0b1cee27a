// The exported C controllers' step beside the toolkit's own (docs/export.md, "Timing"):
// each iteration replays the measurements of one paper-scenario run (rigid plant, 20,000
// samples) through a controller, Reset first. Counters: the mean step, and the median
// 99.9th percentile and largest single step of the last pass (steady_clock around each
// step, so they include the clock's own ~20 ns; the largest is a preemption on a busy
// machine, not the code's worst case).

#include <benchmark/benchmark.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "ampc/studies/controllers/exported_cascade.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"
#include "ampc/studies/export/export_controller.h"

namespace ampc {
namespace {

namespace fs = std::filesystem;

StudyConfig Config() {
  StudyConfig config;
  config.scenario.plant = "rigid";
  return config;
}

// The controller's inputs over one toolkit run of `name`.
const std::vector<CascadeMeasurement>& Recorded(const std::string& name) {
  static std::map<std::string, std::vector<CascadeMeasurement>> cache;
  auto& m = cache[name];
  if (m.empty()) {
    const StudyConfig config = Config();
    const ClosedLoopResult r = RunController(config.Settings(name), config.scenario,
                                             config.plant, config.integration);
    for (const ClosedLoopRow& row : r.rows)
      m.push_back({row.t, row.x_ref, row.x_meas, row.theta_meas, row.rho});
  }
  return m;
}

std::unique_ptr<CascadeController> Make(const std::string& name,
                                        const std::string& kind) {
  const StudyConfig config = Config();
  ControllerContext context;
  context.plant = config.plant;
  context.ts = config.scenario.ts;
  context.torque_limit = config.scenario.torque_limit;
  if (kind == "toolkit") return config.Settings(name).Build(context);
  const fs::path dir =
      fs::temp_directory_path() /
      ("ampc_export_bench_" + name + "_" + kind + "_" + std::to_string(::getpid()));
  ExportController(config, name,
                   kind == "float" ? CPrecision::kFloat : CPrecision::kDouble, dir);
  auto code = ExportedCode::Load(dir);
  fs::remove_all(dir);
  return std::make_unique<ExportedController>(code);
}

void BM_ControllerStep(benchmark::State& state, const std::string& name,
                       const std::string& kind) {
  const std::vector<CascadeMeasurement>& inputs = Recorded(name);
  const std::unique_ptr<CascadeController> c = Make(name, kind);
  std::vector<double> ns(inputs.size());
  for (auto _ : state) {
    c->Reset();
    for (std::size_t k = 0; k < inputs.size(); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(c->Step(inputs[k]));
      ns[k] =
          std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0)
              .count();
    }
  }
  std::vector<double> sorted = ns;
  std::sort(sorted.begin(), sorted.end());
  state.counters["median_ns"] = sorted[sorted.size() / 2];
  state.counters["p999_ns"] = sorted[sorted.size() * 999 / 1000];
  state.counters["max_ns"] = sorted.back();
  state.counters["steps"] = static_cast<double>(inputs.size());
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(inputs.size()));
}

BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_toolkit, "lqg_lqg", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_exported_double, "lqg_lqg", "double");
BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_exported_float, "lqg_lqg", "float");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_toolkit, "pid_pid", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_exported_double, "pid_pid", "double");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_exported_float, "pid_pid", "float");

}  // namespace
}  // namespace ampc
