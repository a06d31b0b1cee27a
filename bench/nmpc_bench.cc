// Per-step solve time of nmpc_lqg's inner loop on the full plant: the converged Ipopt
// NMPC and its real-time iteration (one Gauss–Newton SQP step on a QP backend), each
// benchmark iteration one closed-loop run of the paper scenario's first `duration`
// seconds (the start from −10°, the first 1 m position step at 10 s). The counters are
// the solve time per sample over the run (what the traces record as qp_time_us): median,
// 99th percentile and maximum, µs, the Ipopt/QP iterations per sample (mean) and the
// most iterations of a warm-started sample (every sample but the first), and the CPU
// time of the whole closed loop (plant, estimator and controller) per sample, µs.
//
// Run: build/release/bench/bench_nmpc --benchmark_repetitions=3
//        --benchmark_report_aggregates_only=true   (quote the _median rows)

#include <time.h>

#include <algorithm>
#include <string>

#include <benchmark/benchmark.h>

#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {
namespace {

// CPU time of the calling thread, s (less sensitive than wall time to a shared machine).
double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void NmpcClosedLoop(benchmark::State& state, const std::string& solver, int horizon) {
  ControllerSettings settings = DefaultSettings("nmpc_lqg");
  settings.SetText("solver", solver);
  settings.SetNumber("horizon", horizon);
  Scenario scenario = PaperScenario();
  scenario.duration = static_cast<double>(state.range(0));
  RunMetrics m;
  double iterations = 0.0;
  int max_iterations = 0;
  double cpu_us = 0.0;
  for (auto _ : state) {
    const double cpu_start = ThreadCpuSeconds();
    const ClosedLoopResult r = RunController(settings, scenario, PlantParameters{});
    cpu_us = 1e6 * (ThreadCpuSeconds() - cpu_start) / static_cast<double>(r.rows.size());
    m = r.metrics;
    double sum = 0.0;
    max_iterations = 0;
    for (const ClosedLoopRow& row : r.rows) {
      sum += row.controller.qp_iterations;
      // The first sample is a cold start; the rest are warm-started.
      if (&row != &r.rows.front()) {
        max_iterations = std::max(max_iterations, row.controller.qp_iterations);
      }
    }
    iterations = sum / static_cast<double>(r.rows.size());
    benchmark::DoNotOptimize(m.iae_x);
  }
  state.counters["median_us"] = m.qp_time_median_us;
  state.counters["p99_us"] = m.qp_time_p99_us;
  state.counters["max_us"] = m.qp_time_max_us;
  state.counters["iterations"] = iterations;
  state.counters["max_warm_iterations"] = max_iterations;
  state.counters["cpu_us_per_sample"] = cpu_us;
  state.counters["fell"] = m.fell ? 1.0 : 0.0;
  state.counters["fallbacks"] = static_cast<double>(m.fallbacks);
}

BENCHMARK_CAPTURE(NmpcClosedLoop, ipopt_N40, std::string("ipopt"), 40)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(NmpcClosedLoop, rti_N40, std::string("rti"), 40)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(NmpcClosedLoop, ipopt_N20, std::string("ipopt"), 20)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(NmpcClosedLoop, rti_N20, std::string("rti"), 20)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace ampc
