#pragma once

/// @file
/// core/loops/: single control loops (PID, LQG with integral action) and the closed-loop
/// performance figures they are judged by.
///
/// One loop of an LQG cascade (paper §V, eq. 5–7): a steady-state Kalman filter on a
/// single-input single-output design model, LQR state feedback, and integral action on
/// the tracking error (LQI, eq. 6), all at one sample time.

#include <limits>

#include <Eigen/Dense>

#include "ampc/core/design/lqr.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {

/// Weights and noise covariances of an LqgLoop (paper Table 3 names them).
struct LqgLoopSettings {
  /// State weights (diagonal of Q, one per design-model state); one value applies to all.
  Eigen::VectorXd q = Eigen::VectorXd::Constant(1, 0.01);
  double qi = 0.8;  ///< Weight of the integral of the tracking error, ≥ 0.
  double r = 1e-5;  ///< Input weight, > 0.
  /// Process-noise variances (diagonal of Qn, noise entering every state); one value
  /// applies to all.
  Eigen::VectorXd qn = Eigen::VectorXd::Constant(1, 1.0);
  double rn = 1.0;  ///< Measurement-noise variance, > 0.
  double output_limit = std::numeric_limits<double>::infinity();  ///< |u| bound, > 0.

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// A discrete LQG loop with integral action. Design: the continuous SISO model is
/// discretized by ZOH at ts; K = dlqr on the model augmented with
/// @f[ z_{k+1} = z_k + T_s (r_k - y_k) @f] (Lqi); the Kalman gains from Dlqe with G = I.
/// Each Step: correct the estimate with y_k, u_k = sat(−K [x̂_{k|k}; z_k]), integrate the
/// error (conditionally: not while saturated in the direction of the error), predict
/// with the applied u_k.
class LqgLoop {
 public:
  /// @param model continuous single-input single-output design model (ts = 0).
  /// @param ts sample time, s, > 0.
  /// @param settings weights, noise covariances and the output limits.
  /// @throws std::invalid_argument for a model that is not SISO or continuous, invalid
  ///         settings, or a design that fails (not stabilizable / detectable).
  LqgLoop(const StateSpace& model, double ts, const LqgLoopSettings& settings);

  /// One sample: reference r_k and measurement y_k; returns u_k (within the limit).
  double Step(double reference, double measurement);

  void Reset();  ///< Estimate and integrator back to zero.

  const LqrResult& lqr() const { return lqr_; }  ///< The feedback design.
  const SteadyStateKalmanFilter& filter() const { return filter_; }  ///< The estimator.
  const StateSpace& discrete_model() const { return discrete_; }     ///< Model at ts.
  const LqgLoopSettings& settings() const { return settings_; }      ///< As constructed.
  double ts() const { return ts_; }                                  ///< Sample time, s.

 private:
  StateSpace discrete_;
  LqgLoopSettings settings_;
  double ts_;
  LqrResult lqr_;
  SteadyStateKalmanFilter filter_;
  double integral_ = 0.0;
  Eigen::VectorXd u_;  // 1-vector for the filter, no per-step allocation
  Eigen::VectorXd y_;
};

}  // namespace ampc
