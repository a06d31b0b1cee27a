#include "ampc/studies/benchmarks/qp_bench.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "ampc/common/input_error.h"
#include "ampc/common/input_file.h"
#include "ampc/common/number_text.h"
#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/studies/engine/interrupt.h"

namespace ampc {

namespace {

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  const std::string text = ReadInputFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), "", std::string("malformed JSON: ") + e.what());
  }
}

std::string KnownSolvers() {
  std::string s;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    s += (s.empty() ? "" : ", ") + info.id;
  }
  return s;
}

}  // namespace

void QpBenchOptions::Validate() const {
  if (!ipm_mode.empty() && ipm_mode != "robust" && ipm_mode != "speed") {
    throw InputError("--ipm-mode", ipm_mode, "must be robust or speed");
  }
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    throw InputError("--tol", "",
                     "must be a finite number > 0, got " + SignificantText(tolerance, 3));
  }
  if (!(time_limit_s > 0.0)) {
    throw InputError("--time-limit", "",
                     "must be > 0, got " + SignificantText(time_limit_s, 3));
  }
  if (repeat < 1) {
    throw InputError("--repeat", "", "must be ≥ 1, got " + std::to_string(repeat));
  }
  if (max_iterations < 1) {
    throw InputError("--max-iterations", "",
                     "must be ≥ 1, got " + std::to_string(max_iterations));
  }
}

std::string CheckQpBenchCriterion(const QpProblem& problem, const QpResult& result,
                                  double tolerance, double optimal_objective) {
  if (result.x.size() != problem.n() || result.y.size() != problem.m()) {
    return "no primal-dual solution returned";
  }
  if (!result.x.allFinite() || !result.y.allFinite()) return "solution has NaN/Inf";
  const QpResiduals res = ComputeQpResiduals(problem, result.x, result.y);
  if (!(res.primal <= tolerance))
    return "primal residual " + SignificantText(res.primal, 3) + " > tol";
  if (!(res.dual <= tolerance))
    return "dual residual " + SignificantText(res.dual, 3) + " > tol";
  if (std::isnan(optimal_objective)) {
    if (!(res.duality_gap <= tolerance)) {
      return "duality gap " + SignificantText(res.duality_gap, 3) + " > tol";
    }
    return {};
  }
  const double f = problem.Objective(result.x);
  const double error = std::abs(f - optimal_objective);
  if (!(error <= tolerance * std::max(1.0, std::abs(optimal_objective)))) {
    std::ostringstream s;
    s << std::setprecision(10) << "objective " << f << " differs from f* "
      << optimal_objective;
    return s.str();
  }
  return {};
}

std::vector<QpBenchDisagreement> FindQpBenchDisagreements(
    const std::vector<QpBenchRecord>& records, double tolerance) {
  std::vector<QpBenchDisagreement> found;
  for (size_t a = 0; a < records.size(); ++a) {
    for (size_t b = a + 1; b < records.size(); ++b) {
      const QpBenchRecord& ra = records[a];
      const QpBenchRecord& rb = records[b];
      if (!ra.solved || !rb.solved) continue;
      const double scale =
          std::max({1.0, std::abs(ra.objective), std::abs(rb.objective)});
      if (std::abs(ra.objective - rb.objective) > tolerance * scale) {
        found.push_back({ra.problem, ra.solver, rb.solver, ra.objective, rb.objective});
      }
    }
  }
  return found;
}

double ShiftedGeometricMean(const std::vector<double>& times, double shift) {
  if (times.empty()) return 0.0;
  double sum = 0.0;
  for (double t : times) sum += std::log(t + shift);
  return std::exp(sum / static_cast<double>(times.size())) - shift;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid),
                   values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(
      values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

std::map<std::string, double> ReadOptimalObjectives(const std::filesystem::path& dir) {
  std::map<std::string, double> f;
  const std::filesystem::path path = dir / "optimal_objectives.json";
  if (!std::filesystem::exists(path)) return f;
  const nlohmann::json j = ReadJsonFile(path);
  if (!j.is_object()) throw InputError(path.string(), "", "expected a JSON object");
  for (const auto& [name, value] : j.items()) {
    if (!value.is_number()) throw InputError(path.string(), name, "expected a number");
    f[name] = value.get<double>();
  }
  return f;
}

std::vector<std::filesystem::path> SelectQpBenchProblems(const QpBenchOptions& options) {
  const std::filesystem::path& dir = options.suite_dir;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError("--suite", "", dir.string() + " is not a directory");
  }
  std::map<std::string, std::filesystem::path> all;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() == ".mat") {
      // A FIFO, device or folder named *.mat is refused, not skipped or waited on.
      CheckInputFile(entry.path(), std::size_t{1} << 30);
      all[entry.path().stem().string()] = entry.path();
    }
  }
  std::set<std::string> chosen;
  for (const auto& [name, path] : all) chosen.insert(name);
  if (!options.subset.empty()) {
    const std::filesystem::path path = dir / "subsets.json";
    if (!std::filesystem::exists(path)) {
      throw InputError("--subset", options.subset, "no subsets.json in " + dir.string());
    }
    const nlohmann::json j = ReadJsonFile(path);
    if (!j.is_object() || !j.contains(options.subset)) {
      throw InputError(path.string(), options.subset, "no such subset");
    }
    const nlohmann::json& list = j.at(options.subset);
    if (!list.is_array())
      throw InputError(path.string(), options.subset, "expected a list");
    std::set<std::string> in_subset;
    for (const nlohmann::json& name : list) {
      if (!name.is_string()) {
        throw InputError(path.string(), options.subset, "expected problem names");
      }
      const std::string s = name.get<std::string>();
      if (all.count(s) == 0) {
        throw InputError(path.string(), options.subset,
                         "problem " + s + " has no file in " + dir.string());
      }
      in_subset.insert(s);
    }
    chosen = in_subset;
  }
  if (!options.problems.empty()) {
    std::set<std::string> named;
    for (const std::string& name : options.problems) {
      if (all.count(name) == 0) {
        throw InputError("--problems", name,
                         "no file " + name + ".mat in " + dir.string());
      }
      if (chosen.count(name) == 0) {
        throw InputError("--problems", name, "not in subset " + options.subset);
      }
      named.insert(name);
    }
    chosen = named;
  }
  if (chosen.empty()) {
    throw InputError("--suite", "",
                     options.subset.empty() ? dir.string() + " holds no .mat problem file"
                                            : "subset " + options.subset + " of " +
                                                  dir.string() + " names no problem");
  }
  std::vector<std::filesystem::path> files;
  for (const std::string& name : chosen) files.push_back(all.at(name));
  return files;
}

QpBenchReport RunQpBench(const QpBenchOptions& options,
                         const std::function<void(const std::string&)>& progress) {
  options.Validate();
  QpBenchReport report;
  report.tolerance = options.tolerance;
  report.time_limit_s = options.time_limit_s;
  if (options.solvers.empty()) {
    for (const QpSolverInfo& info : ListQpSolvers()) {
      if (info.available) report.solvers.push_back(info.id);
    }
  } else {
    for (const std::string& id : options.solvers) {
      bool known = false;
      bool available = false;
      for (const QpSolverInfo& info : ListQpSolvers()) {
        if (info.id == id) {
          known = true;
          available = info.available;
        }
      }
      if (!known) {
        throw InputError("--solvers", id,
                         "unknown QP backend (known: " + KnownSolvers() + ")");
      }
      if (!available) {
        throw InputError("--solvers", id, "QP backend not available in this build");
      }
      if (std::find(report.solvers.begin(), report.solvers.end(), id) ==
          report.solvers.end()) {
        report.solvers.push_back(id);
      }
    }
  }
  if (report.solvers.empty()) throw InputError("--solvers", "", "no backend available");

  const std::vector<std::filesystem::path> files = SelectQpBenchProblems(options);
  const std::map<std::string, double> optimal = ReadOptimalObjectives(options.suite_dir);
  std::map<std::string, std::vector<double>> times;
  std::map<std::string, std::vector<double>> wall, setup, solve;  // For the medians.
  const size_t runs = files.size() * report.solvers.size();
  size_t done = 0;

  const auto stop_if_asked = [&] {
    ThrowIfInterrupted(std::to_string(done) + " of " + std::to_string(runs) +
                       " runs were done (not written); rerun the command, with "
                       "--problems for part of the suite");
  };
  for (const std::filesystem::path& file : files) {
    stop_if_asked();
    const QpProblem problem = ReadQpMatFile(file);
    const auto f_star = optimal.find(problem.name);
    const size_t first_record = report.results.size();
    for (const std::string& id : report.solvers) {
      stop_if_asked();
      QpBenchRecord rec;
      rec.problem = problem.name;
      rec.solver = id;
      if (f_star != optimal.end()) rec.optimal_objective = f_star->second;
      QpSettings settings;
      settings.eps_abs = options.tolerance;
      settings.time_limit_s = options.time_limit_s;
      settings.max_iterations = options.max_iterations;
      settings.warm_start = false;
      if (!options.ipm_mode.empty()) settings.ipm.mode = ParseIpmMode(options.ipm_mode);
      QpResult result;
      // The runner's own clock, around set-up (with the seam's validation) and solve:
      // a backend's deadline may cover its solve only, the limit covers both. With
      // --repeat, a fresh solver each run, until the runs together pass the limit.
      std::vector<double> run_wall, run_setup, run_solve;
      double spent = 0.0;
      for (int run = 0; run < options.repeat && spent <= options.time_limit_s; ++run) {
        const auto start = std::chrono::steady_clock::now();
        try {
          std::unique_ptr<QpSolver> solver = MakeQpSolver(id);
          auto* ipm =
              options.ipm_profile ? dynamic_cast<IpmSolver*>(solver.get()) : nullptr;
          if (ipm != nullptr) ipm->set_profiling(true);
          result = solver->Solve(problem, settings);
          if (ipm != nullptr) rec.ipm_profile = ipm->profile();
        } catch (const std::exception& e) {
          result = QpResult{};
          result.status = QpStatus::kNumericalError;
          result.message = std::string("exception: ") + e.what();
        }
        run_wall.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
                .count());
        run_setup.push_back(result.setup_time_s);
        run_solve.push_back(result.solve_time_s);
        spent += run_wall.back();
      }
      rec.backend_status = result.status;
      rec.iterations = result.iterations;
      rec.time_s = Median(run_wall);
      rec.setup_time_s = Median(run_setup);
      rec.solve_time_s = Median(run_solve);
      rec.objective = result.objective;
      rec.primal_residual = result.primal_residual;
      rec.dual_residual = result.dual_residual;
      rec.duality_gap = result.duality_gap;
      rec.message = result.message;
      const std::string why = CheckQpBenchCriterion(problem, result, options.tolerance,
                                                    rec.optimal_objective);
      const bool over_time = rec.time_s > options.time_limit_s;
      rec.solved = why.empty() && !over_time;
      if (over_time) {
        rec.status = QpStatus::kTimeLimit;
        rec.message =
            "set-up and solve took " + SignificantText(rec.time_s, 3) +
            " s, over the limit" +
            (result.message.empty() ? "" : " (backend: " + result.message + ")");
      } else if (rec.solved) {
        rec.status = QpStatus::kSolved;
      } else if (result.status == QpStatus::kSolved) {
        rec.status = QpStatus::kSolvedInaccurate;
        rec.message = "backend reported solved, but " + why;
      } else {
        rec.status = result.status;
        if (result.status == QpStatus::kSolvedInaccurate) {
          rec.message += (rec.message.empty() ? "" : "; ") + why;
        }
      }
      times[id].push_back(rec.solved ? rec.time_s : options.time_limit_s);
      wall[id].push_back(rec.time_s);
      setup[id].push_back(rec.setup_time_s);
      solve[id].push_back(rec.solve_time_s);
      QpBenchSummary& sum = report.summary[id];
      ++sum.total;
      if (rec.solved) ++sum.solved;
      ++done;
      if (progress) {
        std::ostringstream s;
        s << "[" << done << "/" << runs << "] " << rec.problem << " " << id << ": "
          << to_string(rec.status) << " (" << SignificantText(rec.time_s, 3) << " s)";
        progress(s.str());
      }
      report.results.push_back(std::move(rec));
    }
    const std::vector<QpBenchRecord> this_problem(report.results.begin() + first_record,
                                                  report.results.end());
    for (QpBenchDisagreement& d :
         FindQpBenchDisagreements(this_problem, options.tolerance)) {
      if (progress) {
        std::ostringstream s;
        s << std::setprecision(10) << "DISAGREE " << d.problem << ": " << d.solver_a
          << " " << d.objective_a << " vs " << d.solver_b << " " << d.objective_b;
        progress(s.str());
      }
      report.disagreements.push_back(std::move(d));
    }
  }
  for (const std::string& id : report.solvers) {
    QpBenchSummary& sum = report.summary[id];
    sum.success_rate =
        sum.total > 0 ? static_cast<double>(sum.solved) / static_cast<double>(sum.total)
                      : 0.0;
    sum.shifted_geomean_s = ShiftedGeometricMean(times[id], 10.0);
    sum.median_time_s = Median(wall[id]);
    sum.median_setup_time_s = Median(setup[id]);
    sum.median_solve_time_s = Median(solve[id]);
  }
  return report;
}

void WriteQpBenchJson(const QpBenchReport& report, std::ostream& out) {
  const auto number = [](double v) -> nlohmann::ordered_json {
    if (std::isfinite(v)) return v;
    return nullptr;
  };
  nlohmann::ordered_json j;
  j["tolerance"] = report.tolerance;
  j["time_limit_s"] = number(report.time_limit_s);
  j["solvers"] = report.solvers;
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  for (const QpBenchRecord& r : report.results) {
    nlohmann::ordered_json e;
    e["problem"] = r.problem;
    e["solver"] = r.solver;
    e["status"] = std::string(to_string(r.status));
    e["backend_status"] = std::string(to_string(r.backend_status));
    e["objective"] = number(r.objective);
    e["optimal_objective"] = number(r.optimal_objective);
    e["primal_residual"] = number(r.primal_residual);
    e["dual_residual"] = number(r.dual_residual);
    e["duality_gap"] = number(r.duality_gap);
    e["iterations"] = r.iterations;
    e["time_s"] = r.time_s;
    e["setup_time_s"] = r.setup_time_s;
    e["solve_time_s"] = r.solve_time_s;
    if (!r.message.empty()) e["message"] = r.message;
    if (r.ipm_profile) {
      nlohmann::ordered_json phases = nlohmann::ordered_json::object();
      for (int ph = 0; ph < IpmProfile::kPhaseCount; ++ph) {
        phases[std::string(IpmProfile::name(static_cast<IpmProfile::Phase>(ph)))] =
            r.ipm_profile->seconds[ph];
      }
      e["ipm_profile"] = {{"seconds", std::move(phases)},
                          {"factorizations", r.ipm_profile->factorizations},
                          {"solves", r.ipm_profile->solves},
                          {"refinements", r.ipm_profile->refinements},
                          {"residuals", r.ipm_profile->residuals},
                          {"scaling_passes", r.ipm_profile->scaling_passes}};
    }
    results.push_back(std::move(e));
  }
  j["results"] = std::move(results);
  nlohmann::ordered_json summary = nlohmann::ordered_json::object();
  for (const auto& [id, s] : report.summary) {
    summary[id] = {{"solved", s.solved},
                   {"total", s.total},
                   {"success_rate", s.success_rate},
                   {"shifted_geomean_s", s.shifted_geomean_s},
                   {"median_time_s", s.median_time_s},
                   {"median_setup_time_s", s.median_setup_time_s},
                   {"median_solve_time_s", s.median_solve_time_s}};
  }
  j["summary"] = std::move(summary);
  nlohmann::ordered_json disagreements = nlohmann::ordered_json::array();
  for (const QpBenchDisagreement& d : report.disagreements) {
    disagreements.push_back({{"problem", d.problem},
                             {"solver_a", d.solver_a},
                             {"objective_a", number(d.objective_a)},
                             {"solver_b", d.solver_b},
                             {"objective_b", number(d.objective_b)}});
  }
  j["disagreements"] = std::move(disagreements);
  out << j.dump(1) << "\n";
}

namespace {

// The ipm profile's table (QpBenchOptions::ipm_profile): per phase its share of the
// time summed over all problems and over the solved ones, and per iteration.
void WriteIpmProfileMarkdown(const QpBenchReport& report, std::ostream& out) {
  std::array<double, IpmProfile::kPhaseCount> all{}, solved{};
  double all_total = 0.0, solved_total = 0.0;
  std::vector<double> per_iteration;
  std::vector<double> iterations;
  long solves = 0, refinements = 0;
  for (const QpBenchRecord& r : report.results) {
    if (!r.ipm_profile) continue;
    double total = 0.0;
    for (int ph = 0; ph < IpmProfile::kPhaseCount; ++ph) {
      all[ph] += r.ipm_profile->seconds[ph];
      all_total += r.ipm_profile->seconds[ph];
      total += r.ipm_profile->seconds[ph];
      if (r.solved) {
        solved[ph] += r.ipm_profile->seconds[ph];
        solved_total += r.ipm_profile->seconds[ph];
      }
    }
    solves += r.ipm_profile->solves;
    refinements += r.ipm_profile->refinements;
    if (r.solved) {
      iterations.push_back(r.iterations);
      if (r.iterations > 0) per_iteration.push_back(total / r.iterations);
    }
  }
  if (!(all_total > 0.0)) return;
  out << "\n| ipm phase | share, all problems | share, solved ones |\n|---|---:|---:|\n"
      << std::fixed << std::setprecision(1);
  for (int ph = 0; ph < IpmProfile::kPhaseCount; ++ph) {
    out << "| " << IpmProfile::name(static_cast<IpmProfile::Phase>(ph)) << " | "
        << 100.0 * all[ph] / all_total << " % | "
        << (solved_total > 0.0 ? 100.0 * solved[ph] / solved_total : 0.0) << " % |\n";
  }
  out << std::defaultfloat << "\nipm, solved problems: median iterations "
      << Median(iterations) << ", median set-up + solve per iteration "
      << SignificantText(1e6 * Median(per_iteration), 3) << " µs; refinement steps "
      << refinements << " over " << solves << " solves (all problems)\n";
}

}  // namespace

void WriteQpBenchMarkdown(const QpBenchReport& report, std::ostream& out) {
  out << "| solver | solved | total | success rate | shifted geomean (s) | median "
         "set-up + solve (µs) | median set-up (µs) | median solve (µs) |\n"
      << "|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const std::string& id : report.solvers) {
    const QpBenchSummary& s = report.summary.at(id);
    std::ostringstream rate;
    rate << std::fixed << std::setprecision(1) << 100.0 * s.success_rate << " %";
    out << "| " << id << " | " << s.solved << " | " << s.total << " | " << rate.str()
        << " | " << std::setprecision(4) << s.shifted_geomean_s << " | " << std::fixed
        << std::setprecision(1) << 1e6 * s.median_time_s << " | "
        << 1e6 * s.median_setup_time_s << " | " << 1e6 * s.median_solve_time_s << " |\n"
        << std::defaultfloat;
  }
  out << "\ntolerance " << report.tolerance << ", time limit " << report.time_limit_s
      << " s per problem; shift 10 s, failures counted at the time limit; medians over "
         "every run, set-up and solve as the backend reports them\n";
  WriteIpmProfileMarkdown(report, out);
  if (report.solvers.size() > 1) {
    out << "\n"
        << report.disagreements.size()
        << " problem(s) where two backends both solved with different objectives"
        << (report.disagreements.empty() ? "" : ":") << "\n";
    for (const QpBenchDisagreement& d : report.disagreements) {
      out << "- " << d.problem << ": " << d.solver_a << " " << std::setprecision(10)
          << d.objective_a << " vs " << d.solver_b << " " << d.objective_b << "\n";
    }
  }
}

}  // namespace ampc
