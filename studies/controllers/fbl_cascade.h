#pragma once

/// @file
/// The paper's FBL/LQG cascade (§VI): feedback linearization of the lean dynamics of a
/// cart–pendulum design model (eq. 8–17), with the error dynamics
/// @f[ \ddot e + \alpha \dot e + k e = 0 @f], and an LQG position loop.

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// A point-mass pendulum on a wheeled cart (the virtual inverted pendulum, with the
/// wheels' inertia in the cart mass):
/// @f[ (M_e + m)\ddot x + m l \cos\theta\,\ddot\theta - m l \sin\theta\,\dot\theta^2 =
///     \tau / R,\quad m l \cos\theta\,\ddot x + m l^2 \ddot\theta - m g l \sin\theta = 0
///     @f]
/// No defaults: the values come from the plant (MakeDesignModels in cascade_design.h).
struct CartPendulumParameters {
  double cart_mass = 0.0;     ///< M_e = M + J_w / R², kg, > 0.
  double mass = 0.0;          ///< m, kg, > 0.
  double length = 0.0;        ///< l, m, > 0.
  double wheel_radius = 0.0;  ///< R, m, > 0.
  double gravity = 0.0;       ///< g, m/s², > 0.

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// The lean dynamics with the cart eliminated, θ̈ = f(θ, θ̇) + b(θ) τ:
/// @f[ D(\theta) = l\,(m\cos^2\theta - (M_e + m))/\cos\theta,\quad
///     f = \frac{-(M_e+m) g \tan\theta + m l \sin\theta\,\dot\theta^2}{D},\quad
///     b = \frac{1}{R\,D} @f]
struct LeanDynamics {
  double f = 0.0;  ///< Drift term, rad/s².
  double b = 0.0;  ///< Input gain, rad/s² per N·m.
};

/// Evaluates LeanDynamics at (θ, θ̇); valid for |θ| < π/2.
LeanDynamics EvaluateLeanDynamics(const CartPendulumParameters& p, double theta,
                                  double theta_dot);

/// The linearization of the lean dynamics at upright as a continuous model with states
/// (θ, θ̇), input τ and output θ: the inner design model of the cascades.
StateSpace LinearLeanModel(const CartPendulumParameters& p);

/// Settings of FblCascade (paper Tables 5–6).
struct FblCascadeSettings {
  CartPendulumParameters pendulum;  ///< The design model.
  double k = 10.0;                  ///< Error stiffness k > 0, 1/s² (paper Table 5).
  double alpha = 0.1;               ///< Error damping α > 0, 1/s (paper Table 5).
  /// Kalman filter of (θ, θ̇) on LinearLeanModel: process-noise variances (one value or
  /// one per state) and measurement variance.
  Eigen::VectorXd qn = Eigen::VectorXd::Constant(1, 1.0);
  double rn = 1e-6;        ///< Measurement variance, rad².
  StateSpace outer_model;  ///< Outer design model: θ_ref (rad) → x (m), continuous.
  LqgLoopSettings outer;   ///< Outer loop weights; output_limit bounds |θ_ref|.
  double torque_limit = 15.0;  ///< |τ| bound, N·m.
  double ts = 0.01;            ///< Sample time, s.

  /// @throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// FBL/LQG cascade: θ_ref from the LQG position loop, then (eq. 9, 15, 17 for this
/// model) τ = (v − f(θ̂, θ̂̇)) / b(θ̂), v = θ̈_ref − α ė − k e, e = θ̂ − θ_ref, with θ̈_ref
/// and θ̇_ref taken as 0 (θ_ref is not differentiated) and θ̂, θ̂̇ from a steady-state
/// Kalman filter on the linear lean model.
class FblCascade final : public CascadeController {
 public:
  /// @throws std::invalid_argument for invalid settings or a failed filter design.
  explicit FblCascade(const FblCascadeSettings& settings);

  std::string_view name() const override { return "fbl_lqg"; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;

 private:
  FblCascadeSettings settings_;
  SteadyStateKalmanFilter filter_;
  LqgLoop outer_;
  Eigen::VectorXd u_;
  Eigen::VectorXd y_;
};

}  // namespace ampc
