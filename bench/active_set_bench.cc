// Measurement harness of the "active_set" QP backend on the benchmark data
// (data/README.md).
//
//   bench_active_set --mm  [NAME...]  Maros–Meszaros dense_subset, eps 1e-6, 10 s each,
//                                     judged by the README criterion; one line each.
//   bench_active_set --mpc [NAME...]  the 62 mpc_qpbenchmark problems, residuals only;
//                                     median over 21 cold Setup+Solve of each problem.
//   bench_active_set [benchmark flags]  Google Benchmark: cold Setup+Solve and
//                                     warm re-Solve on every mpc_qpbenchmark problem;
//                                     BM_Setup and BM_SetupSolve (a fresh solver each
//                                     time, as qp-bench runs it) on LIPMWALK0 (n = 16),
//                                     WHLIPBAL0 (n = 50) and QUADCMPC3 (n = 384), with
//                                     10 repetitions: mean, median, stddev reported.
//
//     bench_active_set --benchmark_filter='BM_Setup'   set-up alone, set-up + solve

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "alloc_counter_internal.h"
#include "ampc/solvers/active_set/active_set_solver.h"
#include "ampc/solvers/qp/qp_mat_file.h"

namespace {

std::string DataDir() {
  if (const char* env = std::getenv("AMPC_DATA_DIR")) return env;
  return AMPC_BENCH_DATA_DIR;
}

std::vector<std::string> MpcNames() {
  std::vector<std::string> names;
  for (const auto& e :
       std::filesystem::directory_iterator(DataDir() + "/mpc_qpbenchmark"))
    if (e.path().extension() == ".mat") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

double Seconds(std::chrono::steady_clock::time_point a,
               std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

int RunMarosMeszaros(const std::vector<std::string>& only) {
  const std::string dir = DataDir() + "/maros_meszaros";
  nlohmann::json subsets = nlohmann::json::parse(std::ifstream(dir + "/subsets.json"));
  nlohmann::json fstar =
      nlohmann::json::parse(std::ifstream(dir + "/optimal_objectives.json"));
  std::vector<std::string> names = only;
  if (names.empty()) names = subsets["dense_subset"].get<std::vector<std::string>>();
  ampc::QpSettings settings;
  // AMPC_EPS overrides the solver tolerance (the judging criterion stays at 1e-6).
  settings.eps_abs = std::getenv("AMPC_EPS") ? std::atof(std::getenv("AMPC_EPS")) : 1e-6;
  settings.time_limit_s = 10.0;
  settings.max_iterations = 1000000;
  settings.verbose = std::getenv("AMPC_VERBOSE") != nullptr;
  int solved = 0;
  std::printf("%-10s %5s %5s %-18s %7s %9s %9s %9s %16s %16s %s\n", "name", "n", "m",
              "status", "iter", "time_s", "primal", "dual", "f", "f*", "ok");
  for (const std::string& name : names) {
    ampc::QpProblem p = ampc::ReadQpMatFile(dir + "/" + name + ".mat");
    auto solver = ampc::MakeActiveSetSolver();
    const auto t0 = std::chrono::steady_clock::now();
    const ampc::QpResult res = solver->Solve(p, settings);
    const double t = Seconds(t0, std::chrono::steady_clock::now());
    const double fs = fstar.contains(name) ? fstar[name].get<double>() : NAN;
    const bool obj_ok = std::isnan(fs) || std::abs(res.objective - fs) <=
                                              1e-6 * std::max(1.0, std::abs(fs));
    const bool ok = res.status == ampc::QpStatus::kSolved &&
                    res.primal_residual <= 1e-6 && res.dual_residual <= 1e-6 && obj_ok;
    solved += ok ? 1 : 0;
    std::printf("%-10s %5d %5d %-18s %7d %9.3f %9.2e %9.2e %16.9g %16.9g %s %s\n",
                name.c_str(), p.n(), p.m(), std::string(to_string(res.status)).c_str(),
                res.iterations, t, res.primal_residual, res.dual_residual, res.objective,
                fs, ok ? "yes" : "NO", res.message.c_str());
    std::fflush(stdout);
  }
  std::printf("solved %d of %zu\n", solved, names.size());
  return 0;
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int RunMpc(const std::vector<std::string>& only) {
  std::vector<std::string> names = only.empty() ? MpcNames() : only;
  ampc::QpSettings settings;
  settings.eps_abs = 1e-6;
  settings.time_limit_s = 10.0;
  int solved = 0;
  std::vector<double> totals, setups, solves, warms, validates;
  long max_alloc = 0;
  std::printf("%-12s %4s %4s %-10s %5s %10s %10s %10s %10s %9s %9s %6s\n", "name", "n",
              "m", "status", "iter", "total_us", "setup_us", "solve_us", "warm_us",
              "primal", "dual", "allocs");
  for (const std::string& name : names) {
    ampc::QpProblem p =
        ampc::ReadQpMatFile(DataDir() + "/mpc_qpbenchmark/" + name + ".mat");
    std::vector<double> total, setup, solve, warm, validate;
    ampc::QpResult res;
    long allocs = 0;
    for (int rep = 0; rep < 21; ++rep) {
      auto solver = ampc::MakeActiveSetSolver();
      const auto t0 = std::chrono::steady_clock::now();
      solver->Setup(p, settings);
      const long before = ampc::bench::AllocationCount();
      res = solver->Solve();
      allocs = ampc::bench::AllocationCount() - before;
      total.push_back(Seconds(t0, std::chrono::steady_clock::now()));
      setup.push_back(res.setup_time_s);
      solve.push_back(res.solve_time_s);
      // Warm re-solve of the same data (the MPC case of an unchanged active set).
      warm.push_back(solver->Solve().solve_time_s);
      // The seam's validation alone (part of Setup: ValidateQpData, O(nnz)).
      const auto v0 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(ampc::ValidateQpData(p));
      validate.push_back(Seconds(v0, std::chrono::steady_clock::now()));
    }
    max_alloc = std::max(max_alloc, allocs);
    const bool ok = res.status == ampc::QpStatus::kSolved &&
                    res.primal_residual <= 1e-6 && res.dual_residual <= 1e-6;
    solved += ok ? 1 : 0;
    totals.push_back(Median(total));
    setups.push_back(Median(setup));
    solves.push_back(Median(solve));
    warms.push_back(Median(warm));
    validates.push_back(Median(validate));
    std::printf(
        "%-12s %4d %4d %-10s %5d %10.1f %10.1f %10.1f %10.1f %9.2e %9.2e %6ld %s\n",
        name.c_str(), p.n(), p.m(), std::string(to_string(res.status)).c_str(),
        res.iterations, totals.back() * 1e6, setups.back() * 1e6, solves.back() * 1e6,
        warms.back() * 1e6, res.primal_residual, res.dual_residual, allocs,
        ok ? "" : "NOT SOLVED");
    std::fflush(stdout);
  }
  std::printf(
      "solved %d of %zu; medians over problems of per-problem medians (21 runs): "
      "Setup+Solve %.1f us, Setup %.1f us (of which seam validation %.1f us), cold Solve "
      "%.1f us, warm re-Solve %.1f us; "
      "max heap allocations in one Solve after Setup: %ld\n",
      solved, names.size(), Median(totals) * 1e6, Median(setups) * 1e6,
      Median(validates) * 1e6, Median(solves) * 1e6, Median(warms) * 1e6, max_alloc);
  return 0;
}

void BM_ColdSolve(benchmark::State& state, const ampc::QpProblem& p) {
  ampc::QpSettings settings;
  for (auto _ : state) {
    auto solver = ampc::MakeActiveSetSolver();
    const ampc::QpResult res = solver->Solve(p, settings);
    benchmark::DoNotOptimize(res.objective);
    if (res.status != ampc::QpStatus::kSolved) state.SkipWithError("not solved");
  }
}

// Cold set-up alone: a fresh solver (as qp-bench makes one per run), the seam's
// validation, the backend's structure and factorization.
void BM_Setup(benchmark::State& state, const ampc::QpProblem& p) {
  ampc::QpSettings settings;
  settings.warm_start = false;
  for (auto _ : state) {
    auto solver = ampc::MakeActiveSetSolver();
    const ampc::QpStatus status = solver->Setup(p, settings);
    benchmark::DoNotOptimize(status);
    if (status != ampc::QpStatus::kNotSolved) state.SkipWithError("set-up refused");
  }
}

// Cold set-up + solve, what qp-bench times (settings as qp-bench: no warm start).
void BM_SetupSolve(benchmark::State& state, const ampc::QpProblem& p) {
  ampc::QpSettings settings;
  settings.warm_start = false;
  for (auto _ : state) {
    auto solver = ampc::MakeActiveSetSolver();
    solver->Setup(p, settings);
    const ampc::QpResult& res = solver->Solve();
    benchmark::DoNotOptimize(res.objective);
    if (res.status != ampc::QpStatus::kSolved) state.SkipWithError("not solved");
  }
}

// Re-solve after a 1 % change of q, warm-started from the previous solve.
void BM_WarmResolve(benchmark::State& state, const ampc::QpProblem& p) {
  ampc::QpSettings settings;
  auto solver = ampc::MakeActiveSetSolver();
  solver->Setup(p, settings);
  solver->Solve();
  const Eigen::VectorXd q0 = p.q;
  const Eigen::VectorXd q1 = 1.01 * p.q;
  bool flip = false;
  const Eigen::VectorXd empty;
  for (auto _ : state) {
    solver->UpdateVectors(flip ? q0 : q1, empty, empty);
    flip = !flip;
    const ampc::QpResult& res = solver->Solve();
    benchmark::DoNotOptimize(res.objective);
    if (res.status != ampc::QpStatus::kSolved) state.SkipWithError("not solved");
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 &&
      (std::strcmp(argv[1], "--mm") == 0 || std::strcmp(argv[1], "--mpc") == 0)) {
    std::vector<std::string> only(argv + 2, argv + argc);
    return std::strcmp(argv[1], "--mm") == 0 ? RunMarosMeszaros(only) : RunMpc(only);
  }
  static std::vector<ampc::QpProblem> problems;
  for (const std::string& name : MpcNames()) {
    problems.push_back(
        ampc::ReadQpMatFile(DataDir() + "/mpc_qpbenchmark/" + name + ".mat"));
  }
  for (const ampc::QpProblem& p : problems) {
    benchmark::RegisterBenchmark(("BM_ColdSolve/" + p.name).c_str(), BM_ColdSolve, p)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_WarmResolve/" + p.name).c_str(), BM_WarmResolve, p)
        ->Unit(benchmark::kMicrosecond);
  }
  for (const ampc::QpProblem& p : problems) {
    if (p.name != "LIPMWALK0" && p.name != "WHLIPBAL0" && p.name != "QUADCMPC3") continue;
    using Fn = void (*)(benchmark::State&, const ampc::QpProblem&);
    for (const auto& [label, fn] :
         {std::pair<std::string, Fn>{"BM_Setup/", BM_Setup},
          std::pair<std::string, Fn>{"BM_SetupSolve/", BM_SetupSolve}}) {
      benchmark::RegisterBenchmark((label + p.name).c_str(), fn, p)
          ->Unit(benchmark::kMicrosecond)
          ->Repetitions(10)
          ->ReportAggregatesOnly(true);
    }
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
