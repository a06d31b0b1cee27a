#pragma once

/// @file
/// NMPC/LQG: the inner (lean) loop as a nonlinear MPC on the virtual inverted pendulum
/// or the rigid model (core/mpc/nmpc.h: multiple shooting, RK4 per interval, exact sparse
/// derivatives by automatic differentiation, Ipopt warm-started every sample or one
/// real-time iteration), with an extended Kalman filter on the same model for the state
/// and an input disturbance; an LQG position loop makes θ_ref. Scheduled on the measured
/// ρ: the pendulum's m_cog and l_cog are those of the locked arm at ρ.

#include <memory>
#include <optional>
#include <string_view>

#include <Eigen/Dense>

#include "ampc/core/estimation/extended_kalman_filter.h"
#include "ampc/core/loops/lqg_loop.h"
#include "ampc/core/mpc/nmpc.h"
#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// The locked arm on its wheel in θ_cog coordinates as a right-hand side for
/// AutoDiffRk4Dynamics: states s = (x, θ, ẋ, θ̇) with θ = θ_cog, input τ (N·m),
/// parameters p = (M_e, m, l, R, g, d, I, b_x, b_0) with d an input disturbance (N·m)
/// added to τ:
/// @f[ (M_e + m)\ddot x + m l \cos\theta\,\ddot\theta = (\tau + d)/R - b_x \dot x +
///     m l \sin\theta\,\dot\theta^2,\quad
///     m l \cos\theta\,\ddot x + (I + m l^2) \ddot\theta = m g l \sin\theta -
///     b_0 \dot\theta. @f]
/// With I = b_x = b_0 = 0 it is the virtual inverted pendulum (docs/plant.md, fidelity 3;
/// `model: pendulum`); with the locked arm's inertia about its centre of gravity and the
/// plant's frictions it is the rigid model (fidelity 2, RigidBodyDerivative with
/// θ_cog = θ₀ + β; `model: rigid`).
struct PendulumRhs {
  /// Number of parameters in p.
  static constexpr int kNumParameters = 9;

  /// ṡ = f(s, τ; p).
  /// @param s (x, θ, ẋ, θ̇).
  /// @param u (τ).
  /// @param p (M_e, m, l, R, g, d, I, b_x, b_0).
  /// @return (ẋ, θ̇, ẍ, θ̈).
  template <typename T>
  Eigen::Matrix<T, 4, 1> operator()(const Eigen::Matrix<T, 4, 1>& s,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    using std::cos;
    using std::sin;
    const double me = p(0), m = p(1), l = p(2), r = p(3), g = p(4), d = p(5);
    const double inertia = p(6), bx = p(7), b0 = p(8);
    const T sn = sin(s(1));
    const T cs = cos(s(1));
    // The rigid model's terms enter only when present, so that the pendulum's
    // arithmetic (and its results) is that of the pendulum alone.
    T r1 = (u(0) + T(d)) * T(1.0 / r) + T(m * l) * sn * s(3) * s(3);
    if (bx != 0.0) r1 = r1 - T(bx) * s(2);
    T r2 = T(m * g * l) * sn;
    if (b0 != 0.0) r2 = r2 - T(b0) * s(3);
    T det = T(m * l * l) * (T(me + m) - T(m) * cs * cs);
    if (inertia != 0.0) det = det + T(inertia * (me + m));
    Eigen::Matrix<T, 4, 1> out;
    out(0) = s(2);
    out(1) = s(3);
    out(2) = (T(m * l * l + inertia) * r1 - T(m * l) * cs * r2) / det;
    out(3) = (T(me + m) * r2 - T(m * l) * cs * r1) / det;
    return out;
  }
};

/// The pendulum's discrete dynamics over `interval` (RK4, `substeps` steps).
using PendulumDynamics = AutoDiffRk4Dynamics<PendulumRhs, 4, 1>;

/// Settings of NmpcCascade.
struct NmpcCascadeSettings {
  /// The design plant: its arm posture and masses give m_cog, l_cog at each ρ.
  PlantParameters plant;
  /// The prediction (and EKF) model: false the virtual pendulum, true the rigid model
  /// (the locked arm's inertia and the plant's frictions; PendulumRhs).
  bool rigid = false;
  double interval = 0.04;  ///< Shooting interval h, s (the NMPC's grid).
  int substeps = 1;        ///< RK4 steps per interval.
  /// The NLP (its bounds set from torque_limit; soft_state is θ).
  NmpcSettings nmpc;
  EkfSettings ekf;             ///< Over (x, θ, ẋ, θ̇, d), measuring (x, θ).
  StateSpace outer_model;      ///< θ_ref (rad) → x (m), continuous.
  LqgLoopSettings outer;       ///< Outer loop weights; output_limit bounds |θ_ref|.
  double torque_limit = 15.0;  ///< |τ| bound, N·m.
  double ts = 0.01;            ///< Sample time, s.
};

/// NMPC/LQG cascade controller (the file comment).
class NmpcCascade final : public CascadeController {
 public:
  /// @param settings the cascade's settings.
  /// @throws std::invalid_argument for invalid settings or a failed design.
  explicit NmpcCascade(const NmpcCascadeSettings& settings);

  std::string_view name() const override { return "nmpc_lqg"; }
  CascadeOutput Step(const CascadeMeasurement& measurement) override;
  void Reset() override;

  /// The inner nonlinear MPC.
  /// @return the controller.
  const NonlinearMpc& nmpc() const { return *nmpc_; }
  /// The inner nonlinear MPC, mutable (e.g. to change its time limit).
  /// @return the controller.
  NonlinearMpc& mutable_nmpc() { return *nmpc_; }
  /// The state estimator.
  /// @return the EKF.
  const InputDisturbanceEkf& ekf() const { return ekf_; }
  /// The pendulum parameters p = (M_e, m, l, R, g, d = 0) at ρ.
  /// @param rho mass of the last link with the payload, kg.
  /// @return p.
  Eigen::VectorXd PendulumParametersAt(double rho) const;

 private:
  NmpcCascadeSettings settings_;
  std::shared_ptr<const PendulumDynamics> sample_dynamics_;  // over ts, for the EKF
  std::unique_ptr<NonlinearMpc> nmpc_;
  InputDisturbanceEkf ekf_;
  LqgLoop outer_;
  bool started_ = false;
  double last_torque_ = 0.0;
  std::optional<double> cached_rho_;
  Eigen::VectorXd cached_p_;
  Eigen::VectorXd p_, s_ref_, u_;  // Step's parameters, reference and input (kept)
};

}  // namespace ampc
