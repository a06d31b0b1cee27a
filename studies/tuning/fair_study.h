#pragma once

/// @file
/// `ampc study fair`: every cascade tuned with the same budget, cost and seeds
/// (Autotune), then the hand-tuned and the autotuned sets evaluated over noise seeds on
/// the tuning scenario and on a scenario the tuning never saw, with the paper's claims
/// judged under both.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "ampc/studies/engine/study_config.h"
#include "ampc/studies/report/report.h"
#include "ampc/studies/tuning/autotune.h"

namespace ampc {

/// The held-out scenario: other references (backwards first, a longer trip), another
/// payload schedule (picked up and put down), another initial tilt; the noise seeds are
/// FairStudyOptions::held_out_seeds.
Scenario HeldOutScenario();

/// Options of RunFairStudy.
struct FairStudyOptions {
  std::filesystem::path
      out_dir;  ///< DIR: tuned/NAME.yaml and logs, fair.json, report.md.
  std::vector<std::uint64_t> seeds = {1, 2, 3, 4,
                                      5};  ///< Evaluation seeds (tuning scenario).
  std::vector<std::uint64_t> held_out_seeds = {101, 102, 103, 104, 105};  ///< Held out.
  int threads = 1;      ///< Cascades tuned (and runs evaluated) in parallel.
  bool resume = false;  ///< Continue the tunings of an interrupted run in DIR.
  std::function<void(const std::string&)> progress;  ///< One line per finished step.
};

/// One cascade's results.
struct FairCascade {
  std::string name;       ///< Controller name.
  AutotuneResult tuning;  ///< Costs on the tuning plant.
  /// Scenario cost J of each evaluation run: hand / tuned on the tuning scenario (full
  /// plant, `seeds`) and on the held-out one.
  ///@{
  SampleStats hand_cost, tuned_cost, hand_held_out, tuned_held_out;
  ///@}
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
  /// The evaluation runs of every controller, hand-tuned and tuned, on both scenarios.
  ///@{
  std::vector<ControllerSamples> hand, tuned, hand_held_out, tuned_held_out;
  ///@}
};

/// Runs the fair comparison of `config`'s controllers and writes DIR/tuned/NAME.yaml
/// (each loads with `study --config`), their evaluation logs, DIR/fair.json and
/// DIR/report.md.
/// @throws InputError for a DIR that holds another run (without resume) or bad settings.
FairStudyResult RunFairStudy(const StudyConfig& config, const FairStudyOptions& options);

}  // namespace ampc
