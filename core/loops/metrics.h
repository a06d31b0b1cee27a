#pragma once

/// @file
/// Closed-loop performance figures of the paper study (docs/paper-study.md, "Metrics"):
/// IAE, ISE, MAE and ISCI over the control samples, and the extra figures of a run.

#include <optional>
#include <vector>

namespace ampc {

/// Error integrals of one signal e_k sampled at Ts over N samples.
struct ErrorMetrics {
  double iae = 0.0;  ///< Σ |e_k| · Ts.
  double ise = 0.0;  ///< Σ e_k² · Ts.
  double mae = 0.0;  ///< (1/N) Σ |e_k|.
};

/// IAE, ISE and MAE of `error` sampled every `ts` seconds; zeros for an empty signal.
/// @throws std::invalid_argument when ts ≤ 0.
ErrorMetrics ComputeErrorMetrics(const std::vector<double>& error, double ts);

/// ISCI = Σ u_k² · Ts of the applied (saturated) input.
/// @throws std::invalid_argument when ts ≤ 0.
double ComputeIsci(const std::vector<double>& u, double ts);

/// The 2 % settling time of a step of the reference from `before` to `after` at sample
/// `step_index`, looking at y up to sample `end_index` (exclusive): the time from the
/// step to the last sample outside after ± 2 %·|after − before|. Empty when y never stays
/// inside the band before end_index (or the step has zero size).
/// @throws std::invalid_argument for indices outside y or ts ≤ 0.
std::optional<double> SettlingTime(const std::vector<double>& y, double ts,
                                   std::size_t step_index, std::size_t end_index,
                                   double before, double after, double band = 0.02);

/// Time after `event_index` until |e| stays within `tolerance` up to end_index
/// (exclusive); empty if it never does. Used for the recovery after the payload step.
/// @throws std::invalid_argument for indices outside e or ts ≤ 0.
std::optional<double> RecoveryTime(const std::vector<double>& e, double ts,
                                   std::size_t event_index, std::size_t end_index,
                                   double tolerance);

/// The q-quantile (0 ≤ q ≤ 1, linear interpolation between order statistics) of values;
/// NaN for an empty vector.
double Quantile(std::vector<double> values, double q);

}  // namespace ampc
