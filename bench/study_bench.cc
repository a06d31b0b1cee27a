// Wall and CPU time of one closed-loop run of each cascade over the full 200 s `paper`
// scenario on the full plant (RK4 at 1 ms): the five together are the study's run time.
#include <benchmark/benchmark.h>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/engine/study_engine.h"

namespace {

void BM_PaperScenarioRun(benchmark::State& state, const char* name) {
  const ampc::StudyConfig config;
  const ampc::ControllerSettings controller = config.Settings(name);
  for (auto _ : state) {
    const ampc::ClosedLoopResult r =
        ampc::RunController(controller, config.scenario, config.plant);
    benchmark::DoNotOptimize(r.metrics.iae_x);
  }
  state.counters["simulated_s"] = config.scenario.duration;
}

BENCHMARK_CAPTURE(BM_PaperScenarioRun, pid_pid, "pid_pid")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioRun, lqg_lqg, "lqg_lqg")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioRun, fbl_lqg, "fbl_lqg")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioRun, ampc_lqg, "ampc_lqg")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PaperScenarioRun, mpc_lqg, "mpc_lqg")->Unit(benchmark::kMillisecond);

}  // namespace
