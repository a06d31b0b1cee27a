// The real-time iteration of nmpc_lqg's inner loop on each QP backend: the stage-wise QP
// (core/mpc/nmpc_rti.h: set up once, values-only updates) on active_set, admm, ipm with
// each engine (Riccati among them) and ipopt, beside the sparse QP built from the NLP's
// Jacobian every sample (`rti_qp: sparse` on active_set, the RTI before the stage-wise
// QP), at N = 20 and N = 40. Each benchmark iteration is one closed-loop run of the paper
// scenario's first `duration` seconds on the full plant (the −10° start, the 1 m step at
// 10 s). Counters: the RTI step time per sample over the run (building the QP and solving
// it: what the traces record as qp_time_us), median, 99th percentile and maximum, µs; the
// QP iterations per sample (mean); heap allocations per sample of the whole closed loop
// (plant, estimator and controller; bench/alloc_counter.cc); whether it fell and the
// fallbacks taken.
//
// Run (interleaved, so that a loaded machine loads every case alike):
//   build/release/bench/bench_nmpc_rti --benchmark_repetitions=3
//     --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true
//   (quote the _median rows)

#include <string>

#include <benchmark/benchmark.h>

#include "alloc_counter_internal.h"
#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {
namespace {

void NmpcRti(benchmark::State& state, const std::string& form, const std::string& backend,
             const std::string& engine) {
  ControllerSettings settings = DefaultSettings("nmpc_lqg");
  settings.SetText("solver", "rti");
  settings.SetText("rti_qp", form);
  settings.SetText("rti_backend", backend);
  settings.SetText("rti_ipm_engine", engine);
  settings.SetNumber("horizon", static_cast<double>(state.range(0)));
  Scenario scenario = PaperScenario();
  scenario.duration = 15.0;
  RunMetrics m;
  double iterations = 0.0, allocations = 0.0;
  for (auto _ : state) {
    const long before = bench::AllocationCount();
    const ClosedLoopResult r = RunController(settings, scenario, PlantParameters{});
    const long after = bench::AllocationCount();
    m = r.metrics;
    double sum = 0.0;
    for (const ClosedLoopRow& row : r.rows) sum += row.controller.qp_iterations;
    iterations = sum / static_cast<double>(r.rows.size());
    allocations =
        static_cast<double>(after - before) / static_cast<double>(r.rows.size());
    benchmark::DoNotOptimize(m.iae_x);
  }
  state.counters["median_us"] = m.qp_time_median_us;
  state.counters["p99_us"] = m.qp_time_p99_us;
  state.counters["max_us"] = m.qp_time_max_us;
  state.counters["iterations"] = iterations;
  state.counters["allocs_per_sample"] = allocations;
  state.counters["fell"] = m.fell ? 1.0 : 0.0;
  state.counters["fallbacks"] = static_cast<double>(m.fallbacks);
}

#define AMPC_RTI_CASE(name, form, backend, engine)                          \
  BENCHMARK_CAPTURE(NmpcRti, name, std::string(form), std::string(backend), \
                    std::string(engine))                                    \
      ->ArgName("N")                                                        \
      ->Arg(20)                                                             \
      ->Arg(40)                                                             \
      ->Unit(benchmark::kMillisecond)                                       \
      ->Iterations(1)

AMPC_RTI_CASE(sparse_active_set, "sparse", "active_set", "auto");
AMPC_RTI_CASE(stagewise_active_set, "stagewise", "active_set", "auto");
AMPC_RTI_CASE(stagewise_admm, "stagewise", "admm", "auto");
AMPC_RTI_CASE(stagewise_ipm_riccati, "stagewise", "ipm", "riccati");
AMPC_RTI_CASE(stagewise_ipm_kkt, "stagewise", "ipm", "kkt");
AMPC_RTI_CASE(stagewise_ipm_normal, "stagewise", "ipm", "normal");
AMPC_RTI_CASE(stagewise_ipm_dense, "stagewise", "ipm", "dense");
AMPC_RTI_CASE(stagewise_ipopt, "stagewise", "ipopt", "auto");

}  // namespace
}  // namespace ampc
