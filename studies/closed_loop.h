#pragma once

/// @file
/// The closed loop of a study: plant (any fidelity) + sensors + a cascade controller at
/// Ts with zero-order hold, events exact, one logged row per control sample, and the
/// metrics of spec/paper-study.md computed from the true plant signals.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ampc/models/plant_parameters.h"
#include "ampc/models/plant_simulator.h"
#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/scenario.h"

namespace ampc {

/// One control sample of a closed-loop run (the trace CSV row).
struct ClosedLoopRow {
  double t = 0.0;            ///< s.
  Eigen::VectorXd q;         ///< x (m) and the joint angles θ₀…θ_{n−1} (rad).
  Eigen::VectorXd qd;        ///< Their rates.
  double theta_cog = 0.0;    ///< True θ_cog, rad.
  double payload = 0.0;      ///< kg.
  double u = 0.0;            ///< Applied (saturated) torque, N·m.
  double x_ref = 0.0;        ///< m.
  double theta_ref = 0.0;    ///< rad.
  double x_meas = 0.0;       ///< m.
  double theta_meas = 0.0;   ///< rad.
  CascadeOutput controller;  ///< What the controller returned (QP diagnostics).

  double x() const { return q(0); }  ///< Position, m.
};

/// Metrics of one run (spec/paper-study.md, Metrics), over the samples until the end or
/// the fall.
struct RunMetrics {
  double iae_x = 0, ise_x = 0, mae_x = 0;              ///< On e_x = x_ref − x.
  double iae_theta = 0, ise_theta = 0, mae_theta = 0;  ///< On e_θ = θ_ref − θ_cog.
  double isci = 0;                                     ///< Σ u² Ts.
  bool fell = false;                                   ///< |θ_cog| passed the limit.
  std::optional<double> fell_at;                       ///< s.
  double peak_theta = 0;                               ///< max |θ_cog|, rad.
  double peak_u = 0;                                   ///< max |u|, N·m.
  double saturation_fraction = 0;  ///< Share of samples with |u| at the limit.
  /// 2 % settling time of each position step (in order), empty if not settled.
  std::vector<std::optional<double>> settling_s;
  /// Time after the payload step until |e_x| stays within 2 cm and |θ_cog − θ_ref|
  /// within 1°; empty if never (or no payload step).
  std::optional<double> payload_recovery_s;
  std::size_t samples = 0;  ///< Samples evaluated.
  // MPC controllers only (qp_steps = 0 otherwise).
  std::size_t qp_steps = 0;
  std::vector<std::pair<std::string, std::size_t>> qp_status_counts;
  std::size_t fallbacks = 0;
  std::size_t rho_clamped_samples = 0;  ///< Samples scheduled on a ρ clamped to the grid.
  double qp_time_median_us = 0, qp_time_p99_us = 0, qp_time_max_us = 0;
};

/// Result of one closed-loop run.
struct ClosedLoopResult {
  int num_links = 0;  ///< Links of the plant (the rows' q holds x and n joint angles).
  std::vector<ClosedLoopRow> rows;
  RunMetrics metrics;
  double wall_time_s = 0.0;  ///< Wall time of the run.
};

/// How the plant is integrated.
struct PlantIntegration {
  IntegratorKind integrator = IntegratorKind::kRk4;  ///< rk4 (fixed step) or rk45.
  double dt = 1e-3;    ///< RK4 step (rk45: largest step), s, in (0, ts].
  double rtol = 1e-9;  ///< rk45 relative tolerance (absolute: rtol / 1000).
};

/// Runs `controller` on the plant of `scenario` from its initial state. The controller is
/// Reset first. The run stops early (as data, not an error) when the robot falls.
/// @param params plant parameters (payload taken from the scenario's schedule, torque
///        limit from the scenario).
/// @throws std::invalid_argument for an invalid scenario, or initial angles that are
///         not one per link of the plant.
ClosedLoopResult RunClosedLoop(const PlantParameters& params, const Scenario& scenario,
                               CascadeController& controller,
                               const PlantIntegration& integration = {});

/// The metrics of a run from its rows (also used on traces read back).
RunMetrics ComputeRunMetrics(const std::vector<ClosedLoopRow>& rows,
                             const Scenario& scenario, bool fell,
                             std::optional<double> fell_at);

}  // namespace ampc
