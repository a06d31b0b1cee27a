#pragma once

/// @file
/// The controller interface for any plant of the plant table (models/plants/plant.h):
/// vectors cross it — measurement y (ny), reference r (ny), scheduling values (the
/// plant's stepping parameters, measured), input u (nu). The generic controllers `lqg`,
/// `mpc`, `ampc`, `nmpc` and `pid` implement it for any plant with a linearization; the
/// robot's cascades run through it by an adapter; Python controllers implement it from
/// `reset()` and `step(t, y, r, scheduling)`. A row of the controller table
/// (registry.h) builds one with its `build_system` factory.

#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plants/plant.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc {

/// What a system controller is designed for: the plant, its nominal parameters, the
/// loop's sample time and the names of the scheduling values it receives.
struct SystemContext {
  std::shared_ptr<const Plant> plant;  ///< The design plant (the simulated one's row).
  Eigen::VectorXd parameters;          ///< Nominal p (the run's values at t = 0).
  double ts = 0.01;                    ///< Control sample time, s.
  /// The plant's stepping parameters, in row order: what `scheduling` holds at Step.
  std::vector<std::string> scheduling_names;
  Eigen::VectorXd x_eq;  ///< The design's equilibrium state at `parameters`.
  Eigen::VectorXd u_eq;  ///< The design's equilibrium input at `parameters`.
};

/// What a system controller returns at each sample.
struct SystemControlOutput {
  Eigen::VectorXd u;  ///< Input (nu); the loop saturates it to the plant's limits.
  // Diagnostics of optimization-based controllers (has_qp false otherwise).
  bool has_qp = false;                        ///< A QP (or NLP) was solved this step.
  QpStatus qp_status = QpStatus::kNotSolved;  ///< Its status.
  int qp_iterations = 0;                      ///< Backend iterations.
  double qp_time_us = 0.0;                    ///< Wall time of the solve, µs.
  double cost = std::numeric_limits<double>::quiet_NaN();  ///< Optimal cost.
  double slack = 0.0;                                      ///< Largest slack.
  bool fallback = false;          ///< The solve failed and the fallback was applied.
  bool schedule_clamped = false;  ///< Scheduled on a value clamped to its grid.
};

/// A controller of any plant at a fixed sample time: an object with state; Reset returns
/// it to its initial state.
class SystemController {
 public:
  virtual ~SystemController() = default;

  /// The configuration name ("lqg", "mpc", ...).
  virtual std::string_view name() const = 0;

  /// One sample at time t: measured outputs y (ny), references r (ny), scheduling values
  /// (SystemContext::scheduling_names). @return the input and diagnostics.
  virtual const SystemControlOutput& Step(double t, const Eigen::VectorXd& y,
                                          const Eigen::VectorXd& r,
                                          const Eigen::VectorXd& scheduling) = 0;

  /// Back to the initial state (for a new run).
  virtual void Reset() = 0;
};

}  // namespace ampc
