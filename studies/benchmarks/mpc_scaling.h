#pragma once

/// @file
/// The MPC scaling study behind `ampc qp-bench --mpc-scaling`: a deterministic
/// mass-chain MPC problem of chosen size (MakeMassChainMpc), its first QP built in each
/// formulation (condensed, sparse, stagewise) and solved by each backend that applies,
/// timed, and compared with a reference plan.
///
/// The mass chain: M = nx/2 unit masses in a row between two walls, neighbours (and the
/// walls) joined by springs k = 1 N/m and dampers c = 0.1 N·s/m; states
/// [positions; velocities]; input i (i = 0 … nu−1) is a force on mass
/// ⌊i·M/nu⌋ when nu ≤ M, else on mass i mod M. Discretized by DiscretizeZoh with
/// T_s = 0.5 s. Outputs y = [p_1 … p_M; p_1 − p_2] (ny = M + 1; for M = 1 the last is
/// p_1). Weights: 1 on the positions, 0 on the relative output, 0.01 on u, 0.1 on Δu;
/// bounds |u| ≤ 0.5, |Δu| ≤ 0.3, |p_i| ≤ 0.7, |p_1 − p_2| ≤ 1.2, all hard; no move
/// blocking (m = p). The chain starts at rest in equilibrium (x_0 = 0, u_{−1} = 0,
/// so u = 0 is feasible) and the references ask for p_i = +1 (i odd) and −1 (i even):
/// beyond the position bounds, and the relative position 2 beyond its bound, so the
/// position, relative-position and input bounds are active in the plan.

#include <functional>
#include <limits>
#include <ostream>
#include <string>
#include <vector>

#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// A mass-chain MPC problem and the data of its first sample.
struct MassChainMpc {
  MpcProblem problem;  ///< See the file comment.
  MpcStepData data;    ///< One LTI model, x_0 = 0, u_{−1} = 0, the references.
};

/// The mass chain of the file comment.
/// @param nx states, even and ≥ 2 (M = nx/2 masses).
/// @param nu force inputs, ≥ 1.
/// @param p prediction horizon (= control horizon), ≥ 1.
/// @throws std::invalid_argument for sizes out of range.
MassChainMpc MakeMassChainMpc(int nx, int nu, int p);

/// What `ampc qp-bench --mpc-scaling` runs.
struct MpcScalingOptions {
  std::vector<int> nx = {4, 8, 16, 32};         ///< State counts (even, ≥ 2).
  std::vector<int> nu = {1, 2, 4};              ///< Input counts (≥ 1).
  std::vector<int> p = {10, 20, 50, 100, 200};  ///< Horizons (≥ 1).
  /// Backend ids; empty: active_set, admm, ipopt and ipm, those available.
  std::vector<std::string> solvers;
  double tolerance = 1e-6;    ///< QpSettings::eps_abs, > 0.
  double time_limit_s = 2.0;  ///< Per solve (QpSettings::time_limit_s), > 0.
  /// Repeats: at least min_repeats runs and min_time_s in total, but no further runs
  /// once the runs together pass time_limit_s (or a run fails).
  int min_repeats = 3;
  double min_time_s = 0.2;  ///< See min_repeats.

  /// @throws InputError naming the option (--nx, --nu, --p, --tol, --time-limit).
  void Validate() const;
};

/// One backend × formulation (× ipm engine) on one grid point.
struct MpcScalingRecord {
  int nx = 0;               ///< The grid point: states,
  int nu = 0;               ///< inputs,
  int p = 0;                ///< horizon.
  std::string backend;      ///< Registry id.
  std::string formulation;  ///< "condensed", "sparse" or "stagewise".
  std::string engine;       ///< QpSettings::ipm.engine for ipm ("auto", "kkt", …); "".
  int n = 0;                ///< QP variables.
  int m = 0;                ///< QP rows.
  QpStatus status = QpStatus::kNotSolved;  ///< The backend's status (last run).
  std::string message;                     ///< The backend's message (last run).
  int iterations = 0;                      ///< The backend's iterations (last run).
  int runs = 0;                            ///< Runs timed.
  double time_s = 0.0;  ///< Median wall time of a fresh solver's set-up and solve, s.
  double setup_time_s = 0.0;  ///< Median QpResult::setup_time_s.
  double solve_time_s = 0.0;  ///< Median QpResult::solve_time_s.
  /// solve_time_s / iterations (NaN without iterations).
  double time_per_iteration_s = std::numeric_limits<double>::quiet_NaN();
  double objective = std::numeric_limits<double>::quiet_NaN();  ///< Incl. r (= J).
  /// max |u − u_ref| over the planned inputs (nu × p) against the reference record
  /// (NaN when this record or the reference did not solve).
  double max_deviation = std::numeric_limits<double>::quiet_NaN();
  std::string reference;  ///< The reference, "backend/formulation[/engine]", or "".
  /// Median time of the formulation's MpcQpBuilder::Update with a changed model, s:
  /// what an adaptive MPC pays every sample its model moves, before any solver runs
  /// (the same for every backend on a formulation; not part of time_s).
  double model_update_time_s = std::numeric_limits<double>::quiet_NaN();
};

/// A whole scaling run.
struct MpcScalingReport {
  std::string cpu_model;      ///< From /proc/cpuinfo ("unknown" if unreadable).
  int cores = 0;              ///< std::thread::hardware_concurrency.
  double tolerance = 0.0;     ///< ε of every run (--tol).
  double time_limit_s = 0.0;  ///< Time limit per solve, s (--time-limit).
  std::vector<MpcScalingRecord> results;  ///< Grid-major (nx, nu, p), then the runs.
};

/// Runs the grid. Per point: condensed × every backend, sparse and stagewise × every
/// backend but the dense-only active_set, ipm on stagewise twice (engines kkt and
/// riccati); the reference is active_set on condensed when it solved, else ipm kkt on
/// stagewise. A combination over the time limit at some p is not run at the larger p
/// that follow for the same nx and nu (a record with status time_limit, NaN times and
/// a message saying so): one run's set-up is not bounded by the limit. `progress` (may
/// be empty) gets one line per record. Per point and formulation, the builder's Update
/// is timed first, alternating the model with one whose A(0, 0) is 10⁻⁴(1 + |A(0, 0)|)
/// larger (so that every Update rewrites the matrices), under the runs' repeat rule,
/// and the builder is left at the point's own model before any backend runs.
/// @throws InputError for bad options or an unknown or unavailable backend.
MpcScalingReport RunMpcScaling(
    const MpcScalingOptions& options,
    const std::function<void(const std::string&)>& progress = {});

/// The JSON of a run: machine {cpu, cores}, tolerance, time_limit_s and results (one
/// object per record, the fields of MpcScalingRecord; NaN as null).
void WriteMpcScalingJson(const MpcScalingReport& report, std::ostream& out);

/// A Markdown table of the run: one row per record (µs).
void WriteMpcScalingMarkdown(const MpcScalingReport& report, std::ostream& out);

}  // namespace ampc
