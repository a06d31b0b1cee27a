#pragma once

/// @file
/// The closed loop on any plant: the plant row's dynamics integrated (RK4 at the
/// scenario's step, parameter events exact), sampled outputs with seeded noise, a
/// SystemController at Ts with zero-order hold, inputs saturated to the row's limits,
/// one logged row per sample, and metrics from the true outputs. The run stops as data
/// when the row's failure predicate fires or the state diverges.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plants/plant.h"
#include "ampc/studies/controllers/system_controller.h"
#include "ampc/studies/engine/system_scenario.h"

namespace ampc {

/// One control sample of a run on any plant (the trace CSV row).
struct SystemRow {
  double t = 0.0;              ///< s.
  Eigen::VectorXd x;           ///< True state (nx).
  Eigen::VectorXd y;           ///< True outputs (ny).
  Eigen::VectorXd y_meas;      ///< Measured outputs, noise included (ny).
  Eigen::VectorXd r;           ///< References (ny).
  Eigen::VectorXd u;           ///< Applied (saturated) input (nu), disturbance excluded.
  Eigen::VectorXd scheduling;  ///< The stepping parameters' values.
  bool at_limit = false;       ///< Some applied input is at one of its limits.
  SystemControlOutput controller;  ///< What the controller returned (diagnostics).
};

/// Metrics of one run on any plant, over the samples until the end or the failure.
struct SystemMetrics {
  std::vector<std::string> outputs;  ///< Output names (the order of the vectors below).
  /// Per output: Σ|r − y| Ts, Σ(r − y)² Ts, max |r − y|.
  ///@{
  std::vector<double> iae, ise, mae;
  ///@}
  double iae_total = 0;  ///< Σ over outputs of iae / (output scale): the tuning figure.
  double isci = 0;       ///< Σ ‖u − u_eq‖² Ts over inputs.
  bool failed = false;   ///< The row's failure predicate fired.
  std::optional<double> failed_at;    ///< s.
  std::string failure;                ///< Why (the predicate's text).
  bool diverged = false;              ///< A non-finite input or state stopped the run.
  std::optional<double> diverged_at;  ///< s.
  std::string divergence;             ///< Why.
  double peak_u = 0;                  ///< max over inputs of max |u − u_eq|.
  double saturation_fraction = 0;     ///< Share of samples with an input at its limit.
  /// 2 % settling time of each reference step per output ("OUTPUT@t" → s), none if not
  /// settled before the next event.
  std::vector<std::pair<std::string, std::optional<double>>> settling_s;
  std::size_t samples = 0;    ///< Samples evaluated.
  std::size_t qp_steps = 0;   ///< Samples that solved a QP.
  std::size_t fallbacks = 0;  ///< Samples that applied a fallback.
  /// Median, 99th percentile and largest solve time, µs.
  ///@{
  double qp_time_median_us = 0, qp_time_p99_us = 0, qp_time_max_us = 0;
  ///@}
  std::string error;  ///< Empty for a run that completed (else a run that threw).
};

/// Result of one run on any plant.
struct SystemRunResult {
  std::vector<SystemRow> rows;  ///< One per control sample.
  SystemMetrics metrics;        ///< From rows.
  double wall_time_s = 0.0;     ///< Wall time of the run.
};

/// Runs `controller` (Reset first) on `plant` at parameters `p0` over `scenario`.
/// Polls ThrowIfInterrupted every sample.
/// @throws std::invalid_argument for a scenario that fails Validate(plant) or p0 of the
///         wrong size; Interrupted on SIGINT/SIGTERM.
SystemRunResult RunSystemLoop(const Plant& plant, const Eigen::VectorXd& p0,
                              const SystemScenario& scenario,
                              SystemController& controller);

/// The metrics of a run from its rows.
SystemMetrics ComputeSystemMetrics(const Plant& plant, const std::vector<SystemRow>& rows,
                                   const SystemScenario& scenario,
                                   const Eigen::VectorXd& u_eq);

}  // namespace ampc
