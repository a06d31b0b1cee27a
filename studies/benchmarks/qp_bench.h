#pragma once

/// @file
/// studies/benchmarks/: QP benchmarking, which uses nothing else of studies/: the runner
/// of `ampc qp-bench` over a folder of problem files (this file) and the MPC scaling
/// study of `ampc qp-bench --mpc-scaling` (mpc_scaling.h).
///
/// The QP benchmark runner behind `ampc qp-bench`: every backend on every problem file
/// of a suite directory, each solution judged by the runner itself with the criterion
/// of data/README.md, summarised by success rate and shifted geometric mean.

#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ampc/solvers/ipm/ipm_solver.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// What to run. Problems are the `*.mat` files of `suite_dir`, in sorted order.
struct QpBenchOptions {
  std::filesystem::path suite_dir;   ///< Folder of `.mat` problems.
  std::vector<std::string> solvers;  ///< Backend ids; empty: every available one.
  double tolerance = 1e-6;           ///< ε of the solved criterion, > 0.
  double time_limit_s = 10.0;        ///< Per problem and solver, s, > 0.
  /// QpSettings::max_iterations for every backend (each counts in its own unit), ≥ 1.
  int max_iterations = QpSettings{}.max_iterations;
  /// Runs of each problem and solver, ≥ 1: a fresh solver (cold set-up + solve) each
  /// time, stopping early once the runs together pass time_limit_s; the times reported
  /// are the medians over the runs, the solution judged is the last run's.
  int repeat = 1;
  std::vector<std::string> problems;  ///< Problem names (file stems); empty: all.
  std::string subset;                 ///< A key of DIR/subsets.json, or empty.
  /// The ipm backend's mode (settings().ipm.mode) as ParseIpmMode reads it; empty: the
  /// default.
  std::string ipm_mode;
  /// Record the ipm backend's per-phase profile (IpmSolver::profile) of each run.
  bool ipm_profile = false;

  /// @throws InputError naming the option out of range.
  void Validate() const;
};

/// One solver on one problem.
struct QpBenchRecord {
  std::string problem;  ///< Problem name (file stem).
  std::string solver;   ///< Backend id.
  bool solved = false;  ///< Met the criterion (runner's check of x and y).
  QpStatus status = QpStatus::kNotSolved;          ///< Reported status (see RunQpBench).
  QpStatus backend_status = QpStatus::kNotSolved;  ///< What the backend said.
  std::string message;  ///< The backend's message, or why the check failed.
  double objective = std::numeric_limits<double>::quiet_NaN();          ///< Includes r.
  double optimal_objective = std::numeric_limits<double>::quiet_NaN();  ///< f*, or NaN.
  /// The seam's residuals of the result (QpResult), NaN when there is none.
  double primal_residual = std::numeric_limits<double>::quiet_NaN();
  double dual_residual = std::numeric_limits<double>::quiet_NaN();  ///< See above.
  double duality_gap = std::numeric_limits<double>::quiet_NaN();    ///< See above.
  int iterations = 0;  ///< The backend's iterations.
  /// Wall time of set-up (incl. the seam's validation) and solve, s, on the runner's
  /// clock (the median over QpBenchOptions::repeat runs); over the time limit the run
  /// counts as `time_limit` whatever it returned.
  double time_s = 0.0;
  /// The backend's Setup (the seam's validation, the backend's structure and
  /// factorizations), s, as QpResult::setup_time_s reports it; part of time_s.
  double setup_time_s = 0.0;
  /// The backend's Solve, s (QpResult::solve_time_s); part of time_s.
  double solve_time_s = 0.0;
  /// The ipm backend's profile of the last run (QpBenchOptions::ipm_profile), else
  /// empty.
  std::optional<IpmProfile> ipm_profile;
};

/// Per solver totals.
struct QpBenchSummary {
  int solved = 0;                  ///< Problems solved by the criterion.
  int total = 0;                   ///< Problems run.
  double success_rate = 0.0;       ///< solved / total (0 when total = 0).
  double shifted_geomean_s = 0.0;  ///< Shift 10 s; failures counted at the time limit.
  /// Medians over all runs of the solver (solved or not), s: set-up + solve on the
  /// runner's clock (time_s), and the backend's set-up and solve alone.
  double median_time_s = 0.0;
  double median_setup_time_s = 0.0;  ///< See median_time_s.
  double median_solve_time_s = 0.0;  ///< See median_time_s.
};

/// Two backends that both solved a problem (by the runner's criterion) with objectives
/// further apart than ε·max(1, |f_a|, |f_b|): one of them is wrong, a bug to chase.
struct QpBenchDisagreement {
  std::string problem;       ///< Problem name.
  std::string solver_a;      ///< One backend.
  std::string solver_b;      ///< The other.
  double objective_a = 0.0;  ///< solver_a's objective.
  double objective_b = 0.0;  ///< solver_b's objective.
};

/// A whole run.
struct QpBenchReport {
  double tolerance = 0.0;                          ///< The criterion's ε.
  double time_limit_s = 0.0;                       ///< Per run, s.
  std::vector<std::string> solvers;                ///< In the order run.
  std::vector<QpBenchRecord> results;              ///< Problem-major, sorted by problem.
  std::map<std::string, QpBenchSummary> summary;   ///< By solver id.
  std::vector<QpBenchDisagreement> disagreements;  ///< Problem-major, in solver order.
};

/// The pairs of `records` (one problem, one record per solver) that were both solved
/// and whose objectives differ by more than tolerance·max(1, |f_a|, |f_b|).
std::vector<QpBenchDisagreement> FindQpBenchDisagreements(
    const std::vector<QpBenchRecord>& records, double tolerance);

/// The judgement of one solution: primal and dual residuals ≤ ε, and
/// |f − f*| ≤ ε·max(1, |f*|) where f* is known (not NaN), else duality gap ≤ ε.
/// @return an empty string when solved, else the first failed test.
std::string CheckQpBenchCriterion(const QpProblem& problem, const QpResult& result,
                                  double tolerance, double optimal_objective);

/// @f[ \Big(\prod_i (t_i + s)\Big)^{1/N} - s @f] of `times` (s), 0 for none.
double ShiftedGeometricMean(const std::vector<double>& times, double shift);

/// The median of `values` (the mean of the two middle ones for an even count), 0 for
/// none.
double Median(std::vector<double> values);

/// The problem files the options select, sorted by name.
/// @throws InputError for a missing folder, one without a .mat file, an unknown or empty
///         problem subset, or a bad subsets.json.
std::vector<std::filesystem::path> SelectQpBenchProblems(const QpBenchOptions& options);

/// f* by problem name from DIR/optimal_objectives.json; empty when there is none.
/// @throws InputError when the file exists but is malformed.
std::map<std::string, double> ReadOptimalObjectives(const std::filesystem::path& dir);

/// Runs every solver on every selected problem. A result's status is "solved" when the
/// runner's criterion holds (whatever the backend said), "solved_inaccurate" when the
/// backend claimed success but the check failed, else the backend's status.
/// `progress` (may be empty) is called after each run with a one-line note.
/// @throws InputError for bad options, an unknown or unavailable solver, or a bad file.
QpBenchReport RunQpBench(const QpBenchOptions& options,
                         const std::function<void(const std::string&)>& progress = {});

/// The qp-bench JSON of the spec (the README's `ampc qp-bench` section), keys in its
/// order, with extra keys backend_status, optimal_objective, message, solvers and
/// disagreements; NaN as null.
void WriteQpBenchJson(const QpBenchReport& report, std::ostream& out);

/// A Markdown table: per solver, solved/total, success rate, shifted geomean and the
/// medians of set-up + solve, set-up and solve (µs).
void WriteQpBenchMarkdown(const QpBenchReport& report, std::ostream& out);

}  // namespace ampc
