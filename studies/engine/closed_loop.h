#pragma once

/// @file
/// The closed loop of a study: plant (any fidelity) + sensors + a cascade controller at
/// Ts with zero-order hold, events exact, one logged row per control sample, and the
/// metrics of docs/paper-study.md ("Metrics") computed from the true plant signals.

#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ampc/models/plant_parameters.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/engine/scenario.h"

namespace ampc {

/// One control sample of a closed-loop run (the trace CSV row).
struct ClosedLoopRow {
  double t = 0.0;            ///< s.
  Eigen::VectorXd q;         ///< x (m) and the joint angles θ₀…θ_{n−1} (rad).
  Eigen::VectorXd qd;        ///< Their rates.
  double theta_cog = 0.0;    ///< True θ_cog, rad.
  double payload = 0.0;      ///< kg.
  double rho = 0.0;          ///< True ρ = m_{n−1} + payload, kg.
  double u = 0.0;            ///< Applied (saturated) torque, N·m.
  double x_ref = 0.0;        ///< m.
  double theta_ref = 0.0;    ///< rad.
  double x_meas = 0.0;       ///< m.
  double theta_meas = 0.0;   ///< rad.
  CascadeOutput controller;  ///< What the controller returned (QP diagnostics).
  /// Computation charged (simulation.compute ≠ none): the step's computation time, s
  /// (measured wall time or the stated model time), and the delay after t at which its
  /// move reached the plant, s (the time rounded up to the integrator's step; NaN for a
  /// late move, dropped). Both 0 when computation is not charged.
  ///@{
  double compute_s = 0.0, delay_s = 0.0;
  ///@}
  /// Wall time of the controller's step, s (measured in every mode; not deterministic).
  double step_wall_s = 0.0;

  double x() const { return q(0); }  ///< Position, m.
};

/// The response to one payload change at t: over the window from t to t + kPayloadWindowS
/// or the next event (reference or payload change), whichever comes first.
struct PayloadResponse {
  double t = 0.0;               ///< Time of the change, s.
  double window_s = 0.0;        ///< Length of the window scored, s.
  double peak_excursion_x = 0;  ///< max |x_ref − x| in the window, m.
  double iae_x = 0.0;           ///< Σ |x_ref − x| Ts over the window, m·s.
  double iae_theta = 0.0;       ///< Σ |θ_ref − θ_cog| Ts over the window, rad·s.
  /// Secondary: time until |e_x| ≤ 2 cm and |e_θ| ≤ 1° hold to the window's end (a
  /// threshold figure: a run just inside the bands "recovers" at once).
  std::optional<double> recovery_s;
};

/// Length of the window after a payload change that its response is scored over, s.
inline constexpr double kPayloadWindowS = 20.0;

/// Metrics of one run, over the samples until the end or the fall. Definitions, and
/// where they depart from the paper's, are stated in the report.
struct RunMetrics {
  ///@{
  double iae_x = 0, ise_x = 0, mae_x = 0;  ///< On e_x = x_ref − x.
  ///@}
  ///@{
  double iae_theta = 0, ise_theta = 0, mae_theta = 0;  ///< On e_θ = θ_ref − θ_cog.
  ///@}
  double isci = 0;                ///< Σ u² Ts.
  bool fell = false;              ///< |θ_cog| passed the limit.
  std::optional<double> fell_at;  ///< s.
  /// The run stopped on numerical trouble: a non-finite torque from the controller, or
  /// a plant state the integrator could not advance (NaN/Inf). The metrics cover the
  /// samples before it; `divergence` says at which step, why, and the last state.
  bool diverged = false;
  std::optional<double> diverged_at;  ///< s (the sample whose step failed).
  std::string divergence;  ///< "step K (t = T s): WHY; state q = […], q̇ = […]".
  double peak_theta =
      0;  ///< max |θ_cog| over the whole run (the initial tilt included), rad.
  /// max |θ_cog| after the initial transient: from the first event (reference or
  /// payload change) on, rad (0 when there is none).
  double peak_theta_after_start = 0;
  double peak_u = 0;               ///< max |u|, N·m.
  double saturation_fraction = 0;  ///< Share of samples with |u| at the limit.
  /// 2 % settling time of each position step (in order), over the window until the next
  /// event of any kind (reference or payload change); empty if not settled in it.
  std::vector<std::optional<double>> settling_s;
  /// The response to each payload change, in order.
  std::vector<PayloadResponse> payload;
  /// Over all payload changes: the largest excursion, m, and the summed IAE_x, m·s.
  ///@{
  double payload_peak_x = 0, payload_iae_x = 0;
  ///@}
  /// Recovery after the first payload change (secondary; see PayloadResponse).
  std::optional<double> payload_recovery_s;
  std::size_t samples = 0;  ///< Samples evaluated.
  // MPC controllers only (qp_steps = 0 otherwise).
  std::size_t qp_steps = 0;  ///< Samples that solved a QP.
  /// Samples per QP status (to_string names), in first-seen order.
  std::vector<std::pair<std::string, std::size_t>> qp_status_counts;
  std::size_t fallbacks = 0;            ///< Samples that applied the MPC's fallback.
  std::size_t rho_clamped_samples = 0;  ///< Samples scheduled on a ρ clamped to the grid.
  /// Median, 99th percentile and largest QP solve time, µs.
  ///@{
  double qp_time_median_us = 0, qp_time_p99_us = 0, qp_time_max_us = 0;
  ///@}
  /// Computation charged as delay (simulation.compute ≠ none); the fields below are 0
  /// otherwise.
  bool compute_charged = false;
  /// Samples whose move came at or after the next sample (held previous torque).
  std::size_t deadline_misses = 0;
  /// Median, 99th percentile and largest computation time charged per step, µs (the
  /// measured wall times with `measured`, the stated time with `model`).
  ///@{
  double compute_median_us = 0, compute_p99_us = 0, compute_max_us = 0;
  ///@}
  /// Median, 99th percentile and largest delay of the moves applied, µs (the charged
  /// time rounded up to the integrator's step; late moves left out).
  ///@{
  double delay_median_us = 0, delay_p99_us = 0, delay_max_us = 0;
  ///@}
  /// Median, 99th percentile and largest wall time of the controller's step, µs, in
  /// every mode (machine-dependent: the report and timing.json, never metrics.json).
  ///@{
  double step_wall_median_us = 0, step_wall_p99_us = 0, step_wall_max_us = 0;
  ///@}
  /// Empty for a run that completed. A run of RunStudyOverSeeds that threw is kept as
  /// an error instead: "noise seed S: MESSAGE", every other field left at its default;
  /// it is no data point (the statistics and claims leave it out and count it).
  std::string error;
};

/// Which QPs of a run to keep (`--dump-qps DIR --dump-steps N --dump-every K`): those of
/// the controller steps 0, K, 2K, … that solved a QP, at most `steps` of them.
struct QpCapture {
  int steps = 0;  ///< At most this many QPs, ≥ 0 (0: none kept).
  int every = 1;  ///< Every K-th control step, ≥ 1.
  bool operator==(const QpCapture&) const = default;  ///< Field by field.
};

/// A QP kept from a run (QpCapture): the step and the problem as the backend got it.
struct CapturedQp {
  std::size_t step = 0;  ///< Control step k (t = k·Ts).
  QpProblem problem;     ///< The QP of that step, as the backend solved it.
};

/// Result of one closed-loop run.
struct ClosedLoopResult {
  int num_links = 0;  ///< Links of the plant (the rows' q holds x and n joint angles).
  std::vector<ClosedLoopRow> rows;  ///< One per control sample.
  std::vector<CapturedQp> qps;      ///< The QPs kept (QpCapture), in step order.
  RunMetrics metrics;               ///< Computed from rows.
  double wall_time_s = 0.0;         ///< Wall time of the run.
};

/// How a controller's computation is charged in the closed loop (`simulation.compute`).
enum class ComputeMode {
  kNone,      ///< Not charged: each move is applied at its sample instant.
  kMeasured,  ///< Each move after the measured wall time of its step.
  kModel,     ///< Each move after a stated time per step (ComputeSettings::times).
};

/// "none", "measured" or "model".
const char* ToString(ComputeMode mode);

/// Parses "none", "measured" or "model". @throws std::invalid_argument for another name.
ComputeMode ParseComputeMode(const std::string& name);

/// Section `simulation`'s `compute` and `compute_time`: what a controller's step costs.
struct ComputeSettings {
  ComputeMode mode = ComputeMode::kNone;  ///< `compute`.
  /// `compute_time` (model only): the time of a controller's step, s, ≥ 0, by
  /// controller name; "default" for every controller without an entry of its own.
  std::map<std::string, double> times;

  /// The model time of `controller`'s step, s: its entry, else "default".
  /// @throws std::invalid_argument when it has neither.
  double TimeOf(const std::string& controller) const;

  bool operator==(const ComputeSettings&) const = default;  ///< Field by field.
};

/// How the plant is integrated.
struct PlantIntegration {
  IntegratorKind integrator = IntegratorKind::kRk4;  ///< rk4 (fixed step) or rk45.
  double dt = 1e-3;         ///< RK4 step (rk45: largest step), s, in (0, ts].
  double rtol = 1e-9;       ///< rk45 relative tolerance (absolute: rtol / 1000).
  ComputeSettings compute;  ///< Computation charged as delay (none by default).

  bool operator==(const PlantIntegration&) const = default;  ///< Field by field.
};

/// Runs `controller` on the plant of `scenario` from its initial state. The controller is
/// Reset first. With integration.compute charged, the move of the sample at t reaches
/// the plant at t + d, d the step's time (measured or integration.compute.TimeOf the
/// controller's name) rounded up to the integrator's step Ts/⌈Ts/dt⌉; the torque applied
/// before (0 at the start) holds over [t, t + d). A move with d ≥ Ts is late: dropped,
/// the previous torque held over the whole sample, a deadline miss counted; the next
/// sample starts at t + Ts all the same (a loop that skips an overrun move). A row's u
/// is the torque applied at its sample's start. The run stops early (as data, not an
/// error) when the robot falls or the simulation diverges (RunMetrics::diverged). Polls
/// ThrowIfInterrupted every sample.
/// @param params plant parameters (payload taken from the scenario's schedule, torque
///        limit from the scenario).
/// @param scenario what is run (validated here).
/// @param controller the cascade, Reset first.
/// @param integration how the plant is integrated and computation charged.
/// @param capture which of the controller's QPs to keep in ClosedLoopResult::qps.
/// @throws std::invalid_argument for an invalid scenario, initial angles that are
///         not one per link of the plant, or a model compute time missing for the
///         controller; Interrupted on SIGINT/SIGTERM.
ClosedLoopResult RunClosedLoop(const PlantParameters& params, const Scenario& scenario,
                               CascadeController& controller,
                               const PlantIntegration& integration = {},
                               const QpCapture& capture = {});

/// How well a controller's estimate of ρ (CascadeOutput::rho_hat) followed the truth
/// over one stretch of constant payload, from `settle_s` after its start (the run's
/// start or a payload change) to the next change or the end of the run.
struct RhoEstimateWindow {
  double from = 0.0;                 ///< Start of the scored stretch, s.
  double to = 0.0;                   ///< Its end (the last sample scored), s.
  double rho = 0.0;                  ///< True ρ over it, kg.
  double max_relative_error = 0.0;   ///< max |ρ̂ − ρ| / ρ over it.
  double mean_relative_error = 0.0;  ///< mean |ρ̂ − ρ| / ρ over it.
  /// The earliest time from which |ρ̂ − ρ| / ρ ≤ 10 % holds to its end, s (none when
  /// the last sample is off by more).
  std::optional<double> within_10_percent_from;
};

/// Time after a payload change (or the start) from which an estimate of ρ is scored, s.
inline constexpr double kRhoEstimateSettleS = 5.0;

/// The windows of RhoEstimateWindow for `rows`: one per stretch of constant payload
/// that has samples `settle_s` after its start; empty when the controller estimated
/// nothing (rho_hat NaN).
std::vector<RhoEstimateWindow> RhoEstimateErrors(const std::vector<ClosedLoopRow>& rows,
                                                 double settle_s);

/// The metrics of a run from its rows (also used on traces read back).
RunMetrics ComputeRunMetrics(const std::vector<ClosedLoopRow>& rows,
                             const Scenario& scenario, bool fell,
                             std::optional<double> fell_at);

}  // namespace ampc
