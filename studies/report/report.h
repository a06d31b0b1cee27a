#pragma once

/// @file
/// studies/report/: what a study's numbers become: the statistics over seeds, the
/// paper's claims judged on them, metrics.json, statistics.json, timing.json and the
/// Markdown report (this file).
///
/// The outputs of a study: metrics.json (deterministic: the same seed gives the same
/// bytes, so wall-clock figures are kept out of it), timing.json (solve and run times),
/// and report.md (the metrics beside the paper's Tables 2, 4, 7, 9, the paper's orderings
/// checked, the figures).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/scenario.h"
#include "ampc/studies/engine/study_engine.h"

namespace ampc {

/// Mean, standard deviation and 95 % confidence interval of the mean (Student t) of a
/// sample; for one value the interval is that value.
struct SampleStats {
  std::size_t n = 0;  ///< Number of values.
  /// The sample mean, the standard deviation (n − 1) and the 95 % interval
  /// mean ± t·std/√n as [ci_low, ci_high].
  ///@{
  double mean = 0.0, std = 0.0, ci_low = 0.0, ci_high = 0.0;
  ///@}
};
/// The statistics of `values` (all zero when empty).
SampleStats ComputeStats(const std::vector<double>& values);

/// The verdict on a claim.
enum class Verdict {
  kHolds,          ///< Every comparison it makes goes the claimed way.
  kFails,          ///< At least one goes the other way.
  kTie,            ///< None goes the other way, at least one is a tie.
  kNotComparable,  ///< A controller it concerns fell or did not run.
};
/// "holds", "fails", "tie" or "not comparable".
const char* ToString(Verdict v);

/// Relative tolerance within which two single-run values tie: |a − b| ≤ tol·max(|a|,
/// |b|). Over seeds, a paired difference ties when its 95 % confidence interval holds 0.
inline constexpr double kTieTolerance = 1e-3;

/// One of the paper's claims checked on the study's numbers.
struct ClaimCheck {
  std::string claim;     ///< The claim as the paper makes it.
  std::string observed;  ///< What this study measured, in words and numbers.
  Verdict verdict = Verdict::kNotComparable;  ///< How it fared.
};

/// The paper's claims: position IAE and ISE ordered AMPC < LQG < FBL < PID; the AMPC
/// responding to the payload changes best (IAE_x over their windows, against every other
/// cascade and the fixed-model MPC); the adaptive MPC below the fixed-model one there;
/// PID/PID needing the most control effort (ISCI). Never decided by name: equal values
/// are a tie, a controller that fell or has a run that failed (RunMetrics::error) makes
/// the claim not comparable.
std::vector<ClaimCheck> CheckPaperClaims(const std::vector<ControllerSamples>& samples);

/// The samples of single runs.
std::vector<ControllerSamples> SamplesOf(const std::vector<StudyRun>& runs);

/// metrics.json: {"scenario": {...}, "controllers": {NAME: {...}}} with the keys of
/// docs/file-formats.md ("metrics.json"). Deterministic for a given scenario and seed.
std::string MetricsJson(const Scenario& scenario, const std::vector<StudyRun>& runs);

/// statistics.json: the seeds; per controller its falls, the messages of its runs that
/// failed ("errors", RunMetrics::error) and per metric the mean, standard deviation and
/// 95 % confidence interval over the runs that completed; and the paired differences of
/// every two controllers (same noise sequences) on the metrics the claims use, over the
/// seeds both completed. With `uncertainty`, also what the intervals cover
/// ("uncertainty": the sensor noise, the plant spread per parameter and its text).
std::string StatisticsJson(const std::vector<std::uint64_t>& seeds,
                           const std::vector<ControllerSamples>& samples,
                           const UncertaintySettings* uncertainty = nullptr);

/// per_seed.csv: one row per controller and seed (samples in order, seeds[k] the seed of
/// runs[k]): `controller`, `seed`, every scalar metric of metrics.json by its key
/// (round-trip numbers; bools 1/0; empty for a time never reached, for the MPC-only
/// counts of other controllers and for every metric of a run that failed), then `error`
/// (RunMetrics::error, empty when the run completed).
std::string PerSeedCsv(const std::vector<std::uint64_t>& seeds,
                       const std::vector<ControllerSamples>& samples);

/// timing.json: per controller the run's wall time and the QP solve times.
std::string TimingJson(const std::vector<StudyRun>& runs);

/// report.md text. `figures` are file names relative to the report's folder; `seeds`,
/// when given, the runs over noise seeds the statistics and claims are judged on, with
/// `uncertainty` what they draw (StatisticsMarkdown).
std::string ReportMarkdown(const Scenario& scenario, const std::string& config_source,
                           const std::vector<StudyRun>& runs,
                           const std::vector<std::string>& figures,
                           const std::vector<ControllerSamples>* seeds = nullptr,
                           const UncertaintySettings* uncertainty = nullptr);

/// The definitions of the metrics and of the claim rules, as the report states them.
std::string MetricDefinitions();

/// A Markdown table of claim verdicts.
std::string ClaimsMarkdown(const std::vector<ClaimCheck>& checks);

/// A Markdown table of the metrics' means and confidence intervals over seeds (over the
/// runs that completed), with the runs that failed counted and listed below it. A metric
/// over fewer than 2 runs shows its mean alone ("n = 1: no interval", said above it).
/// With `uncertainty`, the section says which uncertainty the intervals cover (sensor
/// noise only, or sensor noise and plant draws with their spreads).
std::string StatisticsMarkdown(const std::vector<ControllerSamples>& seeds,
                               const UncertaintySettings* uncertainty = nullptr);

/// The runs of `samples` that failed (RunMetrics::error set), one "LABEL, noise seed S:
/// MESSAGE" each, in controller then seed order; empty when every run completed.
std::vector<std::string> FailedRuns(const std::vector<ControllerSamples>& samples);

}  // namespace ampc
