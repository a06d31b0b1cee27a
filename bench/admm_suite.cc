// Runs the admm backend over a directory of benchmark .mat files and judges each
// solution by the criterion of data/README.md. Not a Google Benchmark: one
// solve per problem, with a time limit, printing one line per problem and a summary.
//
//   admm_suite DATA_DIR SET EPS [TIME_LIMIT_S]
//     SET: dense (subsets.json dense_subset), all (every .mat), residuals (every .mat,
//     judged by residuals only, e.g. mpc_qpbenchmark).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ampc/solvers/admm/admm_solver.h"
#include "ampc/solvers/qp/qp_mat_file.h"

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: %s DATA_DIR dense|all|residuals EPS [TIME_LIMIT_S]\n",
                 argv[0]);
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const std::string set = argv[2];
  const double eps = std::stod(argv[3]);
  const double time_limit = argc > 4 ? std::stod(argv[4]) : 10.0;

  std::vector<std::string> names;
  if (set == "dense") {
    std::ifstream in(dir / "subsets.json");
    const nlohmann::json subsets = nlohmann::json::parse(in);
    for (const auto& n : subsets["dense_subset"]) names.push_back(n);
  } else {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      if (e.path().extension() == ".mat") names.push_back(e.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  nlohmann::json objectives = nlohmann::json::object();
  if (set != "residuals" && std::filesystem::exists(dir / "optimal_objectives.json")) {
    std::ifstream in(dir / "optimal_objectives.json");
    objectives = nlohmann::json::parse(in);
  }

  ampc::QpSettings settings;
  settings.eps_abs = eps;
  settings.eps_rel = 0.0;
  settings.max_iterations = 1000000;
  settings.time_limit_s = time_limit;

  int solved = 0;
  std::vector<double> times;
  std::vector<std::string> failures;
  std::printf("%-10s %7s %7s %-18s %8s %9s %9s %9s %14s %14s %s\n", "name", "n", "m",
              "status", "iter", "time_s", "prim", "dual", "f", "f*", "ok");
  for (const std::string& name : names) {
    ampc::QpProblem p;
    try {
      p = ampc::ReadQpMatFile((dir / (name + ".mat")).string());
    } catch (const std::exception& e) {
      std::printf("%-10s read error: %s\n", name.c_str(), e.what());
      failures.push_back(name + "(read)");
      continue;
    }
    ampc::AdmmSolver solver;
    const ampc::QpResult r = solver.Solve(p, settings);
    const bool has_f = objectives.contains(name);
    const double f_star = has_f ? objectives[name].get<double>() : NAN;
    bool ok = r.primal_residual <= eps && r.dual_residual <= eps;
    if (has_f)
      ok = ok && std::abs(r.objective - f_star) <= eps * std::max(1.0, std::abs(f_star));
    const double t = r.setup_time_s + r.solve_time_s;
    std::printf(
        "%-10s %7d %7d %-18s %8d %9.3g %9.2e %9.2e %14.7e %14.7e %s\n", name.c_str(),
        p.n(), p.m(), std::string(ampc::to_string(r.status)).c_str(), r.iterations, t,
        r.primal_residual, r.dual_residual, r.objective, f_star, ok ? "yes" : "NO");
    std::fflush(stdout);
    if (ok) {
      ++solved;
      times.push_back(t);
    } else {
      failures.push_back(name);
    }
  }
  std::sort(times.begin(), times.end());
  const double median = times.empty() ? NAN : times[times.size() / 2];
  std::printf("\nsolved %d of %zu at eps %g (median time of solved %.3g s)\nfailures:",
              solved, names.size(), eps, median);
  for (const std::string& f : failures) std::printf(" %s", f.c_str());
  std::printf("\n");
  return 0;
}
