#pragma once

/// @file
/// studies/tuning/: tuning the controllers: the autotuning of one cascade's parameter
/// space against the scenario cost (this file) and the fair study, every cascade tuned
/// with the same budget and the paper's claims judged again (fair_study.h).
///
/// Autotuning on NLopt: a controller's registered parameters (its ParameterSpace, inner
/// and outer loops both) searched against one scenario cost, the same for every
/// controller, with a global stage and a local derivative-free polish inside one budget
/// of evaluations. Every evaluation is logged as it happens; a run resumed from its log
/// ends where an uninterrupted one would, whatever the thread count.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/controllers/registry.h"
#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/sweeps/job_runner.h"

namespace ampc {

/// The scenario cost, J = IAE_x + w_θ·IAE_θ + w_u·ISCI over the run (the metrics'
/// definitions), plus for a run that falls at t_f of T a penalty fall_penalty·(2 −
/// t_f/T): finite, and larger the earlier it falls, so that a search sees a slope. A
/// candidate whose design or run fails costs 3·fall_penalty.
double ScenarioCost(const RunMetrics& metrics, double duration, const TuningSettings& t);

/// What a candidate whose design fails costs.
double FailedCost(const TuningSettings& t);

/// The cost of `controller` under `config`'s tuning settings: the scenario on
/// tuning.plant for each of tuning.seeds (noise seed) × tuning.payloads (schedule),
/// combined by tuning.robust (mean or worst). The runs go in parallel on up to `threads`
/// threads; the value does not depend on their number. A run whose design fails
/// (DesignError) or whose simulation diverges costs FailedCost; `failure`, when given,
/// receives the first such reason in seed order ("" when none).
/// @throws Interrupted on SIGINT/SIGTERM.
double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    int threads = 1, std::string* failure = nullptr);

/// The same with the runs on `runner` (threads, or MPI ranks: collective, every process
/// gets the cost).
double TuningCostOf(const StudyConfig& config, const ControllerSettings& controller,
                    JobRunner& runner, std::string* failure = nullptr);

/// Progress of a tuning run.
struct AutotuneProgress {
  int evaluations = 0;   ///< Done (including those read back from the log).
  int budget = 0;        ///< Of at most this many.
  double best = 0.0;     ///< Lowest cost so far.
  double elapsed_s = 0;  ///< Wall time of this process.
};

/// The evaluations one search (restart) of a controller with `parameters` tuned
/// parameters gets: tuning.budget_per_parameter × parameters when that is > 0, else
/// tuning.budget.
int TuningBudget(const TuningSettings& t, std::size_t parameters);

/// The fewest evaluations a search of `parameters` parameters can be given under `t`: its
/// local stage's share (the budget less the global share) must hold the local
/// algorithm's start plus one step: bobyqa 2n+2 (NLopt interpolates its first quadratic
/// model through 2n+1 points), sbplx and neldermead n+2 (a simplex of n+1 points);
/// without a local stage, 2.
int MinimumBudget(const TuningSettings& t, std::size_t parameters);

/// Refuses a budget below MinimumBudget for `controller`.
/// @throws InputError naming `field` (default: tuning.budget_per_parameter when that
///         rule is in force, else tuning.budget) and the minimum.
void CheckTuningBudget(const TuningSettings& t, const std::string& controller,
                       std::size_t parameters, const std::string& field = "");

/// A tuned parameter at (within tolerance of) a bound of its search box.
struct BoundHit {
  std::string name;   ///< Parameter name (key path).
  bool upper = true;  ///< At the upper bound (else the lower).
  double value = 0;   ///< The tuned value.
  double bound = 0;   ///< The bound it is at.
};

/// The parameters of `values` (in `space`'s order) within `tolerance` (a share of the
/// box, in the search's unit coordinates) of a bound; integers only at the bound.
std::vector<BoundHit> AtBound(const ParameterSpace& space, const Eigen::VectorXd& values,
                              double tolerance);

/// `space` with the box of each hit parameter widened by `factor` on the side it hit:
/// a log-scale bound moved by that factor away from the default (×factor or ÷factor),
/// a linear one by (factor − 1)·(upper − lower), a non-negative lower bound kept ≥ 0
/// (≥ 1 for an integer that was ≥ 1).
ParameterSpace WidenedSpace(const ParameterSpace& space,
                            const std::vector<BoundHit>& hits, double factor);

/// Options of Autotune.
struct AutotuneOptions {
  std::string controller;  ///< Registered name.
  int threads = 1;         ///< Threads for the evaluations, ≥ 1.
  /// Where each candidate's runs go (e.g. MPI ranks: every process calls Autotune, the
  /// root alone writes the log); null: `threads` threads of this process.
  JobRunner* runner = nullptr;
  std::filesystem::path log;  ///< Evaluation log (CSV), appended as it goes.
  bool resume = false;        ///< Reuse the evaluations of an existing log.
  std::function<void(const AutotuneProgress&)> progress;  ///< After each evaluation.
  /// A candidate scored as failed: its evaluation number and why (design failure with
  /// the reason and parameters, or divergence with the step and state).
  std::function<void(int, const std::string&)> failed;
  /// Which restart (0: from the hand-tuned point with tuning.global; k ≥ 1: without the
  /// hand-tuned point, a deterministic global algorithm replaced by its randomized form
  /// (direct_l → NLopt's DIRECT-L-RAND) and the stochastic ones seeded tuning.seed + k;
  /// with no global stage, the local one starts from a point drawn uniformly in the box
  /// from that seed).
  int restart = 0;
  /// The box searched (null: the controller's ParameterSpace), e.g. WidenedSpace.
  std::optional<ParameterSpace> space;
  /// The field a too-small budget is reported on ("": CheckTuningBudget's default).
  std::string budget_field;
};

/// Result of Autotune.
struct AutotuneResult {
  ControllerSettings hand;                ///< The starting (hand-tuned) section.
  ControllerSettings tuned;               ///< The best section found.
  double hand_cost = 0.0;                 ///< Cost of the starting section.
  double tuned_cost = 0.0;                ///< Cost of the best section found.
  int evaluations = 0;                    ///< Of the budget.
  int reused = 0;                         ///< Taken from the log of an interrupted run.
  std::vector<std::string> parameters{};  ///< The names searched.
  int restart = 0;                        ///< Which restart (AutotuneOptions::restart).
  int budget = 0;                         ///< Its budget (TuningBudget).
  /// The lowest cost after each evaluation (best_so_far[i]: after evaluation i + 1).
  std::vector<double> best_so_far{};
  int last_improvement = 0;           ///< The evaluation that found tuned_cost (1-based).
  std::vector<double> local_start{};  ///< Unit coordinates the local stage started from.
  ParameterSpace space{};             ///< The box searched.
  /// Tuned parameters at a bound (tuning.bound_tolerance).
  std::vector<BoundHit> at_bound{};
};

/// A search independent of the plant and the loop: the section it starts from, the
/// settings that rule it, the text that identifies the run, and the cost of a candidate.
struct TuningProblem {
  ControllerSettings start;  ///< The hand-tuned section the search starts from.
  TuningSettings tuning;     ///< Budget, algorithms, restarts, seeds of the search.
  /// Text whose hash heads the evaluation log (a resumed log must match it), e.g. the
  /// configuration as YAML.
  std::string configuration;
  /// The cost of a candidate section with its runs on `runner` (the same value whatever
  /// the runner); `failure`, when given, receives why a candidate failed ("" if not).
  std::function<double(const ControllerSettings&, JobRunner&, std::string*)> cost;
  double failed_cost = 0.0;  ///< The cost of a candidate whose settings are invalid.
};

/// Tunes problem.start's parameters (options.controller names it in messages) against
/// problem.cost: the NLopt search of Autotune, whatever computes the cost.
/// @throws as Autotune.
AutotuneResult AutotuneProblem(const TuningProblem& problem,
                               const AutotuneOptions& options);

/// Tunes options.controller's section of `config` (the hand-tuned start) with
/// config.tuning.
/// @throws InputError for bad settings, or a log that belongs to another run;
///         std::runtime_error when the log cannot be written.
AutotuneResult Autotune(const StudyConfig& config, const AutotuneOptions& options);

/// The tuning.restarts searches of one controller and what they say together.
struct TuningRestarts {
  std::vector<AutotuneResult> restarts;  ///< In restart order.
  std::size_t best = 0;  ///< The restart with the lowest tuned cost (the first if equal).
  double spread = 0.0;   ///< (max − min)/|min| of the restarts' tuned costs.
  bool converged = true;  ///< spread ≤ tuning.restart_margin.
  /// The best restart's result (its tuned section is the one used).
  const AutotuneResult& Best() const { return restarts[best]; }
};

/// The log of restart `k` of a search logged at `log`: `log` itself for 0, else
/// LOG_STEM.restartK.csv.
std::filesystem::path RestartLog(const std::filesystem::path& log, int k);

/// Runs tuning.restarts searches of options.controller (options.restart ignored), each
/// logged at RestartLog(options.log, k), and judges their agreement.
/// @throws as Autotune.
TuningRestarts AutotuneRestarts(const StudyConfig& config,
                                const AutotuneOptions& options);

/// The spread and agreement of `restarts` (best, spread, converged) under `margin`.
TuningRestarts JudgeRestarts(std::vector<AutotuneResult> restarts, double margin);

/// `config` with `result.tuned` in place of its section, as YAML loadable by
/// `ampc study paper --config`, headed by comments that record the costs reached.
std::string TunedConfigYaml(const StudyConfig& config, const AutotuneResult& result);

}  // namespace ampc
