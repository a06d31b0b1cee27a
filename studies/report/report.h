#pragma once

/// @file
/// studies/report/: what a study's numbers become: the statistics over seeds, the
/// paper's claims judged on them (claims.h), metrics.json, statistics.json, timing.json
/// and the Markdown report (this file).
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
#include "ampc/studies/report/claims.h"

namespace ampc {

/// The samples of single runs.
std::vector<ControllerSamples> SamplesOf(const std::vector<StudyRun>& runs);

/// metrics.json: {"scenario": {...}, "controllers": {NAME: {...}}} with the keys of
/// docs/file-formats.md ("metrics.json"). Deterministic for a given scenario and seed.
std::string MetricsJson(const Scenario& scenario, const std::vector<StudyRun>& runs);

/// statistics.json: the seeds; per controller its falls, the messages of its runs that
/// failed ("errors", RunMetrics::error) and per metric the mean, standard deviation and
/// 95 % confidence interval over the runs that completed; and the paired differences of
/// every two controllers (same noise sequences) on every metric the claims use (iae_x,
/// ise_x, payload_iae_x, isci), over the seeds both completed, with the second's mean
/// there and the difference in percent of it. With `uncertainty`, also what the intervals
/// cover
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

/// timing.json: per controller the run's wall time, its step times (median, p99, max of
/// the controller's Step, µs) and the QP solve times.
std::string TimingJson(const std::vector<StudyRun>& runs);

/// report.md text. `figures` are file names relative to the report's folder; `seeds`,
/// when given, the runs over noise seeds the statistics and claims are judged on, with
/// `uncertainty` what they draw (StatisticsMarkdown); `margins` the claims' margins of
/// practical equivalence; `noise_free`, when given, one run per controller with the
/// sensor noise off, shown beside the control effort; `compute` how computation was
/// charged (ComputeMarkdown).
std::string ReportMarkdown(const Scenario& scenario, const std::string& config_source,
                           const std::vector<StudyRun>& runs,
                           const std::vector<std::string>& figures,
                           const std::vector<ControllerSamples>* seeds = nullptr,
                           const ClaimMargins& margins = {},
                           const std::vector<StudyRun>* noise_free = nullptr,
                           const UncertaintySettings* uncertainty = nullptr,
                           const ComputeSettings& compute = {});

/// The report's section on computation in the loop: with `compute` none, that it is
/// not charged and each controller's measured step time; else per controller the
/// charged time, the delay of the moves applied, the deadline misses and the measured
/// step time (marked machine-dependent).
std::string ComputeMarkdown(const ComputeSettings& compute,
                            const std::vector<StudyRun>& runs);

/// The report's section on the control effort without sensor noise: per controller the
/// ISCI of the configured runs (their mean over seeds), of the noise-free run, and the
/// share of ISCI that the noise adds.
std::string NoiseFreeEffortMarkdown(const std::vector<ControllerSamples>& noisy,
                                    const std::vector<StudyRun>& noise_free);

/// The definitions of the metrics and of the claim rules, as the report states them.
std::string MetricDefinitions();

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
