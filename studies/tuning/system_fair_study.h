#pragma once

/// @file
/// `ampc study fair` on any plant: every listed controller autotuned on the plant with
/// the same budget rule, cost and seeds (AutotuneSystem), then the hand-tuned and tuned
/// sets evaluated over the evaluation seeds on the tuning scenario and, when configured,
/// on the held-out one, and ranked by the cost J with paired differences to the best and
/// their confidence intervals (ComparePair's rules). The paper's claims concern the robot
/// and are not judged here.

#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/report/claims.h"
#include "ampc/studies/tuning/fair_study.h"
#include "ampc/studies/tuning/system_tuning.h"

namespace ampc {

/// One controller of a fair study on any plant.
struct SystemFairController {
  std::string name;         ///< Controller name.
  AutotuneResult tuning;    ///< The search whose tuned section is used (best restart).
  TuningRestarts restarts;  ///< The restarts in the controller's own box.
  /// The restarts in the widened box (tuning.widen > 1 and parameters at a bound).
  std::optional<TuningRestarts> widened;
  /// The evaluation runs' metrics, one per seed: hand-tuned and tuned, on the tuning
  /// scenario (tuning.evaluation_seeds) and on the held-out one (held_out.seeds).
  ///@{
  std::vector<SystemMetrics> hand, tuned, hand_held_out, tuned_held_out;
  ///@}
  /// The restarts that decided `tuning`: `widened` when run, else `restarts`.
  const TuningRestarts& Final() const { return widened ? *widened : restarts; }
};

/// One row of a ranking: a controller's cost over the seeds and how it compares with
/// the first.
struct SystemRankingRow {
  std::string name;          ///< Controller name.
  SampleStats cost;          ///< J over the runs that completed.
  std::size_t runs = 0;      ///< Runs (seeds).
  std::size_t failures = 0;  ///< Runs the failure predicate ended.
  std::size_t errors = 0;    ///< Runs that diverged or threw.
  /// "first below this one" on J paired by seed (ComparePair; empty for the first).
  std::optional<PairComparison> versus_first;
};

/// The controllers of one set on one scenario, best first: fewest failed or errored
/// runs, then lowest mean J.
struct SystemRanking {
  std::string set;                     ///< "hand" or "tuned".
  std::string scenario;                ///< "tuning" or "held_out".
  std::vector<SystemRankingRow> rows;  ///< Best first.
};

/// Result of RunSystemFairStudy.
struct SystemFairResult {
  std::vector<SystemFairController> controllers;  ///< In configured order.
  std::vector<SystemRanking> rankings;  ///< tuned/tuning, hand/tuning, then held out.
};

/// The ranking of `samples` (J per run in iae_x, a failure as fell, an error as error:
/// see SystemCostSamples) under the relative `margin`.
SystemRanking RankByCost(const std::vector<ControllerSamples>& samples,
                         const std::string& set, const std::string& scenario,
                         double margin);

/// The cost J of each run of `metrics` as a ControllerSamples for ComparePair: iae_x =
/// J, fell = the run failed, error = why it diverged or threw.
ControllerSamples SystemCostSamples(const std::string& name,
                                    const std::vector<SystemMetrics>& metrics,
                                    double duration, const TuningSettings& t);

/// Runs the fair comparison of `config`'s controllers and writes DIR/tuned/NAME.yaml
/// (each loads with `ampc study run --config`), their evaluation logs, DIR/fair.json,
/// DIR/report.md, DIR/config.yaml and (options.figures) DIR/figures/tuning_curves.png.
/// options.check_budget is not supported on any plant.
/// @throws InputError for a DIR that holds another run (without resume), evaluation
///         seeds shared with the tuning seeds, a budget too small, a controller without
///         an any-plant form, or bad settings.
SystemFairResult RunSystemFairStudy(const SystemTuningConfig& config,
                                    const FairStudyOptions& options);

}  // namespace ampc
