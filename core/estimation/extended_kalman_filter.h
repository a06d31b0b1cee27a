#pragma once

/// @file
/// An extended Kalman filter on discrete ShootingDynamics, augmented with a constant
/// (random-walk) input disturbance d that enters like the input (offset-free tracking):
/// @f[ s_{k+1} = F(s_k, u_k + d_k; p) + w_k,\quad d_{k+1} = d_k + w^d_k,\quad
///     y_k = C s_k + v_k @f]
/// with w, w^d, v white and Gaussian of diagonal covariances. The Jacobians are
/// ShootingDynamics::Evaluate's (exact, by automatic differentiation).

#include <memory>

#include <Eigen/Dense>

#include "ampc/core/mpc/shooting_dynamics.h"

namespace ampc {

/// Settings of InputDisturbanceEkf.
struct EkfSettings {
  Eigen::MatrixXd C;                  ///< ny × nx output matrix of the measurements.
  Eigen::VectorXd state_noise;        ///< Variances of w per interval (nx), ≥ 0.
  Eigen::VectorXd disturbance_noise;  ///< Variances of w^d per interval (nu), ≥ 0.
  Eigen::VectorXd measurement_noise;  ///< Variances of v (ny), > 0.
  Eigen::VectorXd initial_variance;   ///< Diagonal of P₀ over [s; d] (nx + nu), > 0.

  /// @param nx number of states.
  /// @param nu number of inputs.
  /// @throws std::invalid_argument naming the first bad field.
  void Validate(int nx, int nu) const;
};

/// The extended Kalman filter of the file comment. Step order per sample: Update with
/// the measurement, use state() and disturbance(), Predict with the applied input.
class InputDisturbanceEkf {
 public:
  /// @param dynamics F over one sample (its interval is the sample time).
  /// @param settings the noise model.
  /// @throws std::invalid_argument for invalid settings or no dynamics.
  InputDisturbanceEkf(std::shared_ptr<const ShootingDynamics> dynamics,
                      const EkfSettings& settings);

  /// Starts at s = s0, d = 0, P = diag(initial_variance).
  /// @param s0 the initial state (nx).
  /// @throws std::invalid_argument for a wrong size.
  void Initialize(const Eigen::VectorXd& s0);

  /// The measurement update with y = C s + v.
  /// @param y the measurement (ny).
  /// @throws std::invalid_argument for a wrong size.
  void Update(const Eigen::VectorXd& y);

  /// The time update over one sample with the applied input u held.
  /// @param u the applied input (nu).
  /// @param p the parameters of F.
  void Predict(const Eigen::VectorXd& u, const Eigen::VectorXd& p);

  /// The state estimate ŝ (nx).
  /// @return ŝ.
  Eigen::VectorXd state() const { return z_.head(nx_); }
  /// The disturbance estimate d̂ (nu).
  /// @return d̂.
  Eigen::VectorXd disturbance() const { return z_.tail(nu_); }
  /// The covariance P of [s; d].
  /// @return P ((nx + nu) × (nx + nu)).
  const Eigen::MatrixXd& covariance() const { return P_; }

 private:
  std::shared_ptr<const ShootingDynamics> f_;
  EkfSettings settings_;
  int nx_, nu_;
  Eigen::VectorXd z_;
  Eigen::MatrixXd P_;
};

}  // namespace ampc
