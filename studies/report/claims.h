#pragma once

/// @file
/// The claims of a study judged on its numbers: each comparison "A below B" is a paired
/// difference A − B with its confidence intervals, set against a margin of practical
/// equivalence (a share of B's mean, per metric: ClaimMargins). The paper's claims are
/// judged on the paper's four cascades; the toolkit's own claims (its extra baselines)
/// apart, "beyond the paper". docs/paper-study.md, "Claims", states the rules.

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "ampc/studies/engine/closed_loop.h"
#include "ampc/studies/engine/study_config.h"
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

/// The Student t quantile t_{0.975, df} (two-sided 95 %) for df = 1 … 30, 1.96 beyond; 0
/// for df = 0.
double StudentT975(std::size_t df);

/// The Student t quantile t_{0.95, df} (one-sided 5 %, the 90 % interval of the two
/// one-sided tests) for df = 1 … 30, 1.645 beyond; 0 for df = 0.
double StudentT95(std::size_t df);

/// `metric` of the runs of `s` that completed (a run that threw is no data point).
std::vector<double> CompletedValues(const ControllerSamples& s,
                                    double RunMetrics::*metric);

/// The differences a − b of `metric` over the seeds both completed, in seed order.
std::vector<double> PairedDifferences(const ControllerSamples& a,
                                      const ControllerSamples& b,
                                      double RunMetrics::*metric);

/// The verdict on a comparison or a claim.
enum class Verdict {
  kHolds,       ///< The difference's 95 % interval lies beyond −margin (claimed side).
  kFails,       ///< The difference's 95 % interval lies beyond +margin (other side).
  kEquivalent,  ///< The 90 % interval lies inside ±margin (two one-sided tests).
  kInconclusive,   ///< None of these: the interval straddles a margin.
  kNotComparable,  ///< A controller it concerns fell, has a run that failed, or did not
                   ///< run.
};
/// "holds", "fails", "equivalent", "inconclusive" or "not comparable".
const char* ToString(Verdict v);

/// The metrics a claim can be judged on.
enum class ClaimMetric { kIaeX, kIseX, kPayloadIaeX, kIsci };
/// The metrics.json key of `m` ("iae_x", "ise_x", "payload_iae_x", "isci").
const char* MetricKey(ClaimMetric m);
/// The RunMetrics member `m` reads.
double RunMetrics::*MetricMember(ClaimMetric m);
/// The margin of `m` in `margins` (relative).
double MarginOf(const ClaimMargins& margins, ClaimMetric m);

/// One comparison of a claim: is `a` below `b` on `metric` (lower is better)?
struct PairComparison {
  /// The controllers compared: claimed, a below b.
  ///@{
  std::string a, b;
  ///@}
  ClaimMetric metric = ClaimMetric::kIaeX;    ///< The metric compared.
  Verdict verdict = Verdict::kNotComparable;  ///< How it fared.
  std::string reason;       ///< Why it is not comparable (empty otherwise).
  std::size_t n = 0;        ///< Paired runs (seeds both completed).
  double difference = 0.0;  ///< Mean of a − b.
  /// The 95 % interval of the mean difference, [ci95_low, ci95_high].
  ///@{
  double ci95_low = 0.0, ci95_high = 0.0;
  ///@}
  /// The 90 % interval (two one-sided tests at 5 %), [ci90_low, ci90_high].
  ///@{
  double ci90_low = 0.0, ci90_high = 0.0;
  ///@}
  double reference = 0.0;  ///< Mean of b: what percent and margin are shares of.
  double percent = 0.0;    ///< 100 · difference / |reference| (NaN when reference is 0).
  double margin = 0.0;     ///< The relative margin of the metric.
  double margin_abs = 0.0;  ///< margin · |reference|, in the metric's unit.
  std::string text;         ///< The comparison in words and numbers.
};

/// A claim checked on the study's numbers.
struct ClaimCheck {
  std::string claim;     ///< The claim as stated.
  std::string observed;  ///< What this study measured, in words and numbers.
  Verdict verdict = Verdict::kNotComparable;  ///< How it fared.
  std::vector<PairComparison> comparisons;    ///< Its comparisons, in order.
  /// The claim's metric of one run per controller without sensor noise (σ = 0), when
  /// AddNoiseFree gave them: beside the verdict, which is on the configured runs.
  std::vector<std::pair<std::string, double>> noise_free;
};

/// Judges "a below b" on `metric` against its margin: the paired difference over the
/// seeds (n ≥ 2: intervals; n = 1: the point difference against the margin).
PairComparison ComparePair(const std::vector<ControllerSamples>& all,
                           const std::string& a, const std::string& b, ClaimMetric metric,
                           const ClaimMargins& margins);

/// A claim made of comparisons "first below second" on one metric; its verdict is the
/// first present of not comparable, fails, inconclusive, equivalent, holds (so it holds
/// only when every comparison holds).
ClaimCheck JudgeClaim(const std::vector<ControllerSamples>& all, std::string claim,
                      const std::vector<std::pair<std::string, std::string>>& pairs,
                      ClaimMetric metric, const ClaimMargins& margins = {});

/// The paper's claims, on its four cascades only (PID/PID, LQG/LQG, FBL/LQG, AMPC/LQG):
/// position IAE and ISE ordered AMPC < LQG < FBL < PID; AMPC/LQG responding to the
/// payload changes best (payload IAE_x against the other three); PID/PID needing the
/// most control effort (ISCI). Never decided by name. `noise_free`, when given (one run
/// per controller with the sensor noise off), is shown beside the effort claim
/// (AddNoiseFree); the verdicts are on `samples`.
std::vector<ClaimCheck> CheckPaperClaims(
    const std::vector<ControllerSamples>& samples, const ClaimMargins& margins = {},
    const std::vector<StudyRun>* noise_free = nullptr);

/// The toolkit's own claims, beyond the paper: adaptation pays (AMPC/LQG below the
/// fixed-model MPC/LQG in payload IAE_x), and, when run, the scheduling on the estimated
/// payload (ampc_est_lqg) against the fixed model too; empty when mpc_lqg did not run.
std::vector<ClaimCheck> CheckBeyondPaperClaims(
    const std::vector<ControllerSamples>& samples, const ClaimMargins& margins = {});

/// Adds to `check` the values of its metric in `noise_free` (one run per controller with
/// the sensor noise off) for the controllers it names, and says them in `observed`; the
/// verdict is left as judged.
void AddNoiseFree(const std::vector<StudyRun>& noise_free, ClaimCheck* check);

/// A Markdown table of claim verdicts.
std::string ClaimsMarkdown(const std::vector<ClaimCheck>& checks);

/// The claim rules with these margins, in words (for the report).
std::string ClaimRulesText(const ClaimMargins& margins);

/// claims.json: the margins, the runs judged on, and per claim its verdict and every
/// comparison's numbers (docs/file-formats.md, "claims.json").
std::string ClaimsJson(const ClaimMargins& margins, const std::vector<ClaimCheck>& paper,
                       const std::vector<ClaimCheck>& beyond);

}  // namespace ampc
