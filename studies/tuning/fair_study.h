#pragma once

/// @file
/// `ampc study fair`: every cascade tuned with the same budget, cost and seeds
/// (Autotune), then the hand-tuned and the autotuned sets evaluated over noise seeds on
/// the tuning scenario and on a scenario the tuning never saw, with the paper's claims
/// judged under both.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/tuning/autotune.h"

namespace ampc {

/// The held-out scenario of the built-in configuration (HeldOutScenarioOf of the
/// defaults): other references (backwards first, a longer trip), another payload
/// schedule (picked up and put down), another initial tilt.
Scenario HeldOutScenario();

/// Refuses evaluation seeds (tuning.evaluation_seeds, held_out.seeds) that share a seed
/// with the tuning seeds (tuning.seeds): an evaluation on a noise realization the tuning
/// saw is not an evaluation.
/// @throws InputError naming the evaluation field (`seeds_field` / `held_out_field`)
///         and the shared seed.
void CheckFairSeeds(const StudyConfig& config,
                    const std::string& seeds_field = "tuning.evaluation_seeds",
                    const std::string& held_out_field = "held_out.seeds");

/// Options of RunFairStudy.
struct FairStudyOptions {
  std::filesystem::path
      out_dir;          ///< DIR: tuned/NAME.yaml and logs, fair.json, report.md.
  int threads = 1;      ///< Searches (and runs evaluated) in parallel.
  bool resume = false;  ///< Continue the tunings of an interrupted run in DIR.
  bool figures = true;  ///< Render figures/tuning_curves.png (scripts/plot_fair.py).
  /// Where the seed lists came from, for CheckFairSeeds' message.
  ///@{
  std::string seeds_field = "tuning.evaluation_seeds";
  std::string held_out_seeds_field = "held_out.seeds";
  ///@}
  std::string budget_field;  ///< Where the budget came from ("": the tuning: fields).
  /// Also run the whole study at twice the budget (in DIR/budget_2x) and compare every
  /// verdict of the tuned sets: a claim whose verdict changes is "not converged".
  bool check_budget = false;
  std::function<void(const std::string&)> progress;  ///< One line per finished step.
};

/// One cascade's results.
struct FairCascade {
  std::string name;       ///< Controller name.
  AutotuneResult tuning;  ///< The search whose tuned section is used (best restart).
  /// Scenario cost J of each evaluation run: hand / tuned on the tuning scenario (full
  /// plant, evaluation seeds) and on the held-out one.
  ///@{
  SampleStats hand_cost, tuned_cost, hand_held_out, tuned_held_out;
  ///@}
  TuningRestarts restarts;  ///< The restarts in the controller's own box.
  /// The restarts in the widened box (tuning.widen > 1 and parameters at a bound).
  std::optional<TuningRestarts> widened;
  /// The restarts that decided `tuning`: `widened` when run, else `restarts`.
  const TuningRestarts& Final() const { return widened ? *widened : restarts; }
};

/// The adaptation compared without the confound of tuning: AMPC/LQG and the fixed MPC/LQG
/// run with the same tuned parameters (the fields both sections have), paired by seed.
struct CrossTunedComparison {
  std::string parameters;  ///< Whose tuned parameters both ran with (ampc_lqg, mpc_lqg).
  std::string scenario;    ///< "tuning" or "held_out".
  /// The runs of AMPC/LQG and of the fixed MPC/LQG, seed by seed.
  ///@{
  ControllerSamples ampc, mpc;
  ///@}
  /// AMPC − MPC, paired by seed over the seeds both completed.
  ///@{
  SampleStats payload_iae_x, cost;
  ///@}
  /// payload_iae_x's mean in percent of MPC/LQG's mean payload IAE_x over those seeds.
  double payload_iae_x_percent = 0.0;
  ClaimCheck claim;  ///< The adaptation claim judged on these runs (JudgeAdaptation).
};

/// The adaptation claim ("AMPC/LQG below the fixed-model MPC/LQG in payload IAE_x")
/// judged on `ampc` and `mpc` paired by seed, with the claim rules of the report
/// (JudgeClaim) and `margins`.
ClaimCheck JudgeAdaptation(const ControllerSamples& ampc, const ControllerSamples& mpc,
                           const ClaimMargins& margins = {});

/// `target` with every field that `source`'s section also has (same key and kind) taken
/// from `source`: e.g. the fixed MPC with AMPC's tuned weights and horizons.
ControllerSettings WithSharedFields(ControllerSettings target,
                                    const ControllerSettings& source);

/// One verdict of the tuned sets at the budget B and at 2B
/// (FairStudyOptions::check_budget).
struct BudgetCheck {
  std::string where;  ///< "tuning", "held_out" or "same parameters: NAME, SCENARIO".
  std::string claim;  ///< The claim.
  Verdict at_b = Verdict::kNotComparable;      ///< At the budget B.
  Verdict at_2b = Verdict::kNotComparable;     ///< At 2B.
  bool same() const { return at_b == at_2b; }  ///< Else: not converged.
};

/// Result of RunFairStudy.
struct FairStudyResult {
  std::vector<FairCascade> cascades;  ///< One per controller, in configured order.
  ///@{
  std::vector<ClaimCheck> hand_claims, tuned_claims;  ///< Tuning scenario.
  ///@}
  ///@{
  std::vector<ClaimCheck> hand_claims_held_out, tuned_claims_held_out;  ///< Held out.
  ///@}
  /// The toolkit's own claims (CheckBeyondPaperClaims), on the same runs.
  ///@{
  std::vector<ClaimCheck> hand_beyond, tuned_beyond, hand_beyond_held_out,
      tuned_beyond_held_out;
  ///@}
  /// The evaluation runs of every controller, hand-tuned and tuned, on both scenarios.
  ///@{
  std::vector<ControllerSamples> hand, tuned, hand_held_out, tuned_held_out;
  ///@}
  /// With ampc_lqg and mpc_lqg both configured: each one's tuned parameters run on both,
  /// on both scenarios (empty otherwise).
  std::vector<CrossTunedComparison> cross_tuned;
  Scenario held_out;  ///< The held-out scenario evaluated (HeldOutScenarioOf).
  /// With FairStudyOptions::check_budget: every tuned verdict at B and 2B.
  std::vector<BudgetCheck> budget_check;
};

/// Runs the fair comparison of `config`'s controllers and writes DIR/tuned/NAME.yaml
/// (each loads with `study --config`), their evaluation logs (one per restart),
/// DIR/fair.json, DIR/report.md and DIR/figures/tuning_curves.png.
/// @throws InputError for a DIR that holds another run (without resume), evaluation
///         seeds shared with the tuning seeds, a budget too small for a cascade, or bad
///         settings.
FairStudyResult RunFairStudy(const StudyConfig& config, const FairStudyOptions& options);

}  // namespace ampc
