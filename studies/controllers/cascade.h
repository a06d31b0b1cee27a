#pragma once

/// @file
/// The cascade structure all balance controllers share (docs/paper-study.md, "The
/// controllers"): an outer loop makes the lean reference θ_ref from the position error,
/// an inner loop makes the wheel torque from θ_ref − θ. Controllers see only noisy
/// measurements of the position and the lean angle, plus the scheduling parameter where
/// they use it.

#include <limits>
#include <string_view>

#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// What a cascade controller receives at each control sample.
struct CascadeMeasurement {
  double t = 0.0;      ///< Time, s.
  double x_ref = 0.0;  ///< Position reference, m.
  double x = 0.0;      ///< Measured position, m (noisy).
  double theta = 0.0;  ///< Measured lean angle θ, rad (noisy).
  double rho = 0.0;  ///< Scheduling parameter (for the robot: mass of the last link, kg).
};

/// What a cascade controller returns at each control sample.
struct CascadeOutput {
  double torque = 0.0;     ///< Command, N·m, already within the controller's limit.
  double theta_ref = 0.0;  ///< Inner-loop reference made by the outer loop, rad.
  // Diagnostics of optimization-based inner loops (has_qp false otherwise).
  bool has_qp = false;                        ///< The inner loop solved a QP this step.
  QpStatus qp_status = QpStatus::kNotSolved;  ///< Status of this step's QP.
  int qp_iterations = 0;                      ///< Backend iterations.
  double qp_time_us = 0.0;                    ///< Wall time of the solve, µs.
  double cost = std::numeric_limits<double>::quiet_NaN();  ///< Optimal MPC cost.
  double slack = 0.0;     ///< Largest output-constraint slack ε.
  bool fallback = false;  ///< The QP failed and the fallback was used.
  /// The LPV model was scheduled on a ρ clamped to its grid.
  bool rho_clamped = false;
  /// The controller's estimate of ρ, kg (NaN for one that uses the measured ρ or none).
  double rho_hat = std::numeric_limits<double>::quiet_NaN();
};

/// A cascade controller running at a fixed sample time. An object with state
/// (integrators, estimators, warm starts); Reset returns it to its initial state.
class CascadeController {
 public:
  virtual ~CascadeController() = default;

  /// The controller's configuration name ("pid_pid", "lqg_lqg", ...).
  virtual std::string_view name() const = 0;

  /// One control sample.
  virtual CascadeOutput Step(const CascadeMeasurement& measurement) = 0;

  /// Back to the initial state (for a new run).
  virtual void Reset() = 0;
  /// The QP of the last Step exactly as the backend was given it (optimization-based
  /// inner loops, after a Step with has_qp), else nullptr.
  virtual const QpProblem* last_qp() const { return nullptr; }
};

}  // namespace ampc
