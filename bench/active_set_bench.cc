// Measurement harness of the "active_set" QP backend on the benchmark data
// (../shared/data/README.md).
//
//   bench_active_set --mm  [NAME...]  Maros–Meszaros dense_subset, eps 1e-6, 10 s each,
//                                     judged by the README criterion; one line each.
//   bench_active_set --mpc [NAME...]  the 62 mpc_qpbenchmark problems, residuals only;
//                                     median over 21 cold Setup+Solve of each problem.
//   bench_active_set [benchmark flags]  Google Benchmark: cold Setup+Solve and
//                                     warm re-Solve on every mpc_qpbenchmark problem.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ampc/solvers/active_set_solver.h"
#include "mat_qp_reader_internal.h"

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
  settings.eps_abs = 1e-6;
  settings.time_limit_s = 10.0;
  settings.max_iterations = 1000000;
  settings.verbose = std::getenv("AMPC_VERBOSE") != nullptr;
  int solved = 0;
  std::printf("%-10s %5s %5s %-18s %7s %9s %9s %9s %16s %16s %s\n", "name", "n", "m",
              "status", "iter", "time_s", "primal", "dual", "f", "f*", "ok");
  for (const std::string& name : names) {
    ampc::QpProblem p = ampc::bench::ReadMatQp(dir + "/" + name + ".mat", name);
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

int RunMpc(const std::vector<std::string>& only) {
  std::vector<std::string> names = only.empty() ? MpcNames() : only;
  ampc::QpSettings settings;
  settings.eps_abs = 1e-6;
  settings.time_limit_s = 10.0;
  int solved = 0;
  std::vector<double> medians;
  for (const std::string& name : names) {
    ampc::QpProblem p =
        ampc::bench::ReadMatQp(DataDir() + "/mpc_qpbenchmark/" + name + ".mat", name);
    std::vector<double> times;
    ampc::QpResult res;
    for (int rep = 0; rep < 21; ++rep) {
      auto solver = ampc::MakeActiveSetSolver();
      const auto t0 = std::chrono::steady_clock::now();
      res = solver->Solve(p, settings);
      times.push_back(Seconds(t0, std::chrono::steady_clock::now()));
    }
    std::nth_element(times.begin(), times.begin() + 10, times.end());
    const double med = times[10];
    medians.push_back(med);
    const bool ok = res.status == ampc::QpStatus::kSolved &&
                    res.primal_residual <= 1e-6 && res.dual_residual <= 1e-6;
    solved += ok ? 1 : 0;
    std::printf("%-12s %4d %4d %-16s %6d %10.1f us %9.2e %9.2e %s %s\n", name.c_str(),
                p.n(), p.m(), std::string(to_string(res.status)).c_str(), res.iterations,
                med * 1e6, res.primal_residual, res.dual_residual, ok ? "yes" : "NO",
                res.message.c_str());
    std::fflush(stdout);
  }
  std::sort(medians.begin(), medians.end());
  const double median = medians.empty() ? NAN : medians[medians.size() / 2];
  std::printf(
      "solved %d of %zu; median (over problems) of median cold Setup+Solve: %.1f us\n",
      solved, names.size(), median * 1e6);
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
        ampc::bench::ReadMatQp(DataDir() + "/mpc_qpbenchmark/" + name + ".mat", name));
  }
  for (const ampc::QpProblem& p : problems) {
    benchmark::RegisterBenchmark(("BM_ColdSolve/" + p.name).c_str(), BM_ColdSolve, p)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_WarmResolve/" + p.name).c_str(), BM_WarmResolve, p)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
