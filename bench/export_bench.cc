// The exported C controllers' step beside the toolkit's own (docs/export.md, "Timing"):
// each iteration replays the measurements of one paper-scenario run (rigid plant, 20,000
// samples), or of the 12 runs of a tilt × payload sweep of hard cases (ampc_lqg_sweep_*),
// through a controller, Reset before each run. Counters: the mean step, and the median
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

// The hard cases of the sweep: initial tilt of the base link θ₀ (the upper links at
// −θ₀, as the paper's start) × a payload held from t = 0, each 20 s with a 1 m step at
// 1 s (the MPC's torque bound and soft output bounds active at the start).
std::vector<Scenario> HardCases() {
  std::vector<Scenario> cases;
  for (double tilt : {-5.0, -10.0, -15.0, -20.0}) {
    for (double payload : {0.0, 0.1, 0.2}) {
      Scenario s = Config().scenario;
      s.duration = 20.0;
      s.initial_deg = {tilt, -tilt, -tilt, -tilt};
      s.reference = HeldSchedule{{{0, 0}, {1, 1}}};
      s.payload = HeldSchedule{{{0, payload}}};
      cases.push_back(s);
    }
  }
  return cases;
}

// The controller's inputs over the toolkit runs of `name`: the paper scenario, or each
// case of the tilt × payload sweep (a Reset before each run).
const std::vector<std::vector<CascadeMeasurement>>& Recorded(const std::string& name,
                                                             bool sweep) {
  static std::map<std::string, std::vector<std::vector<CascadeMeasurement>>> cache;
  auto& runs = cache[name + (sweep ? "/sweep" : "/paper")];
  if (runs.empty()) {
    const StudyConfig config = Config();
    const std::vector<Scenario> scenarios =
        sweep ? HardCases() : std::vector<Scenario>{config.scenario};
    for (const Scenario& scenario : scenarios) {
      const ClosedLoopResult r = RunController(config.Settings(name), scenario,
                                               config.plant, config.integration);
      std::vector<CascadeMeasurement> m;
      for (const ClosedLoopRow& row : r.rows)
        m.push_back({row.t, row.x_ref, row.x_meas, row.theta_meas, row.rho});
      runs.push_back(std::move(m));
    }
  }
  return runs;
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
                       const std::string& kind, bool sweep = false) {
  const std::vector<std::vector<CascadeMeasurement>>& runs = Recorded(name, sweep);
  const std::unique_ptr<CascadeController> c = Make(name, kind);
  std::size_t steps = 0;
  for (const auto& run : runs) steps += run.size();
  std::vector<double> ns(steps);
  for (auto _ : state) {
    std::size_t i = 0;
    for (const auto& run : runs) {
      c->Reset();
      for (const CascadeMeasurement& m : run) {
        const auto t0 = std::chrono::steady_clock::now();
        benchmark::DoNotOptimize(c->Step(m));
        ns[i++] = std::chrono::duration<double, std::nano>(
                      std::chrono::steady_clock::now() - t0)
                      .count();
      }
    }
  }
  std::vector<double> sorted = ns;
  std::sort(sorted.begin(), sorted.end());
  state.counters["median_ns"] = sorted[sorted.size() / 2];
  state.counters["p999_ns"] = sorted[sorted.size() * 999 / 1000];
  state.counters["max_ns"] = sorted.back();
  state.counters["steps"] = static_cast<double>(steps);
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(steps));
}

BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_toolkit, "lqg_lqg", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_exported_double, "lqg_lqg", "double");
BENCHMARK_CAPTURE(BM_ControllerStep, lqg_lqg_exported_float, "lqg_lqg", "float");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_toolkit, "pid_pid", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_exported_double, "pid_pid", "double");
BENCHMARK_CAPTURE(BM_ControllerStep, pid_pid_exported_float, "pid_pid", "float");
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_toolkit, "ampc_lqg", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_exported_double, "ampc_lqg", "double");
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_exported_float, "ampc_lqg", "float");
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_sweep_toolkit, "ampc_lqg", "toolkit", true);
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_sweep_exported_double, "ampc_lqg", "double",
                  true);
BENCHMARK_CAPTURE(BM_ControllerStep, ampc_lqg_sweep_exported_float, "ampc_lqg", "float",
                  true);
BENCHMARK_CAPTURE(BM_ControllerStep, mpc_lqg_toolkit, "mpc_lqg", "toolkit");
BENCHMARK_CAPTURE(BM_ControllerStep, mpc_lqg_exported_double, "mpc_lqg", "double");

}  // namespace
}  // namespace ampc
