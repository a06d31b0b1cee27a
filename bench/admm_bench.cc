// Timings of the admm backend on MPC QPs of data/mpc_qpbenchmark: a cold
// Setup + Solve, and the MPC hot path (UpdateVectors + warm-started Solve).

#include <benchmark/benchmark.h>

#include <string>

#include "ampc/solvers/admm/admm_solver.h"
#include "ampc/solvers/qp/qp_mat_file.h"

namespace {

const char* const kProblems[] = {"LIPMWALK0", "WHLIPBAL0", "QUADCMPC3"};

ampc::QpProblem Load(int index) {
  return ampc::ReadQpMatFile(std::string(AMPC_BENCH_DATA_DIR) + "/mpc_qpbenchmark/" +
                             kProblems[index] + ".mat");
}

void BM_AdmmColdSetupAndSolve(benchmark::State& state) {
  const ampc::QpProblem p = Load(static_cast<int>(state.range(0)));
  state.SetLabel(kProblems[state.range(0)]);
  const ampc::QpSettings s = ampc::QpSettings::ForMpc();
  int iterations = 0;
  for (auto _ : state) {
    ampc::AdmmSolver solver;
    const ampc::QpResult r = solver.Solve(p, s);
    if (r.status != ampc::QpStatus::kSolved) state.SkipWithError("not solved");
    iterations = r.iterations;
  }
  state.counters["admm_iterations"] = iterations;
}
BENCHMARK(BM_AdmmColdSetupAndSolve)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

// The MPC hot path: q changes a little every sample, the solver is warm.
void BM_AdmmWarmResolve(benchmark::State& state) {
  const ampc::QpProblem p = Load(static_cast<int>(state.range(0)));
  state.SetLabel(kProblems[state.range(0)]);
  ampc::AdmmSolver solver;
  solver.Setup(p, ampc::QpSettings::ForMpc());
  solver.Solve();
  Eigen::VectorXd q = p.q;
  int k = 0;
  double iterations = 0.0;
  for (auto _ : state) {
    q = p.q * (1.0 + 1e-3 * ((k++ % 10) - 5));
    solver.UpdateVectors(q, {}, {});
    const ampc::QpResult& r = solver.Solve();
    if (r.status != ampc::QpStatus::kSolved) state.SkipWithError("not solved");
    iterations += r.iterations;
  }
  state.counters["admm_iterations"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_AdmmWarmResolve)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

}  // namespace
