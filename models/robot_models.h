#pragma once

/// @file
/// The plant in three fidelities (docs/plant.md, "Three fidelities of one plant"), as
/// types of one model concept:
///   - `static constexpr const char* kName` — "full", "rigid" or "pendulum";
///   - `static int StateSize(const PlantParameters&)` — nx; the state is (q, q̇);
///   - `template <T> static ModelVector<T> Derivative(double t, const ModelVector<T>& x,
///      const T& u, const PlantParameters& p)` — ẋ = f(t, x, u) with u = τ_w, the total
///      wheel torque in N·m (no saturation here: the simulator saturates);
///   - `template <T> static T ThetaCog(const ModelVector<T>& x, const PlantParameters&)`;
///   - `static double Energy(const ModelVector<double>& x, const PlantParameters&)` — the
///      mechanical energy (servo springs included), J;
///   - `static JointState ToJoints(x, p)` / `static ModelVector<double> FromJoints(j, p)`
///      — conversion to and from the full model's coordinates.
/// The payload and the servo set points are read from `p`; t is unused by the plant
/// itself (it is autonomous) and kept for integrators and time-varying wrappers.

#include <cmath>
#include <string>

#include <Eigen/Dense>

#include "ampc/models/cog.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/serial_chain.h"

namespace ampc {

/// Most states of any model: (q, q̇) of the longest chain.
inline constexpr int kMaxModelStates = 2 * kMaxChainCoordinates;

/// A model state or derivative of at most kMaxModelStates entries, on the stack.
template <typename T>
using ModelVector = Eigen::Matrix<T, Eigen::Dynamic, 1, 0, kMaxModelStates, 1>;

/// A state in the full model's coordinates: q = (x, θ₀, …, θ_{n−1}) and its rate, SI.
struct JointState {
  Eigen::VectorXd q;   ///< 1+n: x in m, then relative joint angles in rad.
  Eigen::VectorXd qd;  ///< 1+n: ẋ in m/s, then joint rates in rad/s.
};

/// The full model: x, θ₀ and the n−1 arm joints with their PD servos,
/// @f[ M(q)\ddot q + h(q,\dot q) = Q,\quad Q = (\tau_w/R - b_x\dot x,\;
/// -b_0\dot\theta_0,\;
///     K_{p,i}(\theta_{i,set}-\theta_i) - K_{d,i}\dot\theta_i) @f]
/// with M and h of serial_chain.h. State (q, q̇), size 2(1+n) (10 for the spec's robot).
struct FullModel {
  static constexpr const char* kName = "full";  ///< Fidelity name.
  /// nx = 2 (1 + n).
  static int StateSize(const PlantParameters& p) { return 2 * p.num_coordinates(); }

  /// ẋ = (q̇, M⁻¹ (Q − h)).
  template <typename T>
  static ModelVector<T> Derivative(double /*t*/, const ModelVector<T>& x, const T& u,
                                   const PlantParameters& p) {
    const int nq = p.num_coordinates();
    const ChainConstants c = MakeChainConstants(p);
    const ChainVector<T> q = x.head(nq);
    const ChainVector<T> qd = x.segment(nq, nq);
    ChainMatrix<T> M;
    ChainVector<T> rhs;
    ComputeChainDynamics<T>(c, q, qd, &M, &rhs);
    rhs = -rhs;
    rhs(0) = rhs(0) + u / p.wheel_radius - p.friction_x * qd(0);
    rhs(1) = rhs(1) - p.friction_theta0 * qd(1);
    for (int i = 2; i < nq; ++i) {
      rhs(i) = rhs(i) + p.servo_kp[i - 2] * (p.arm_setpoint[i - 2] - q(i)) -
               p.servo_kd[i - 2] * qd(i);
    }
    ModelVector<T> xdot(2 * nq);
    xdot.head(nq) = qd;
    xdot.tail(nq) = SolveSymmetricPositiveDefinite<T>(M, rhs);
    return xdot;
  }

  /// θ_cog of paper eq. 2 at the state's joint angles, rad.
  template <typename T>
  static T ThetaCog(const ModelVector<T>& x, const PlantParameters& p) {
    return ComputeCenterOfGravity(p, x.segment(1, p.num_links())).angle;
  }

  /// Kinetic + gravity + servo spring energy, J.
  static double Energy(const ModelVector<double>& x, const PlantParameters& p);
  /// The state itself, split into q and q̇.
  static JointState ToJoints(const ModelVector<double>& x, const PlantParameters& p);
  /// (q, q̇) stacked. @throws std::invalid_argument on wrong sizes.
  static ModelVector<double> FromJoints(const JointState& j, const PlantParameters& p);
};

/// The locked arm (links and payload at the arm's set points) as one rigid body
/// hinged at the axle.
struct RigidBody {
  double mass = 0.0;         ///< m, kg.
  double length = 0.0;       ///< l: axle to centre of gravity, m.
  double offset = 0.0;       ///< β: θ_cog − θ₀, rad.
  double inertia_cog = 0.0;  ///< I_cog: inertia about the centre of gravity, kg·m².
};

/// The rigid body of the arm locked at p.arm_setpoint, with p.payload.
RigidBody LockedArmBody(const PlantParameters& p);

/// The rigid model's equations for a given body, with ψ = θ₀ + β:
/// @f[ (M_e+m)\ddot x + m l\cos\psi\,\ddot\theta_0 = \tau_w/R - b_x\dot x
///       + m l \sin\psi\,\dot\theta_0^2, @f]
/// @f[ m l\cos\psi\,\ddot x + (I_{cog}+m l^2)\ddot\theta_0 = m g l\sin\psi
///       - b_0\dot\theta_0. @f]
/// State (x, θ₀, ẋ, θ̇₀); b₀ = `joint_friction` (N·m·s/rad), the rest from p.
template <typename T>
ModelVector<T> RigidBodyDerivative(const RigidBody& body, const ModelVector<T>& x,
                                   const T& u, const PlantParameters& p,
                                   double joint_friction) {
  using std::cos;
  using std::sin;
  const double m = body.mass;
  const double l = body.length;
  const T psi = x(1) + body.offset;
  const T s = sin(psi);
  const T c = cos(psi);
  // Constants stay double: AutoDiff scalars without derivatives must not meet derivative
  // expressions of another size in one expression.
  const double a11 = p.effective_base_mass() + m;
  const T a12 = m * l * c;
  const double a22 = body.inertia_cog + m * l * l;
  const T b1 = u / p.wheel_radius - p.friction_x * x(2) + m * l * s * x(3) * x(3);
  const T b2 = m * p.gravity * l * s - joint_friction * x(3);
  const T det = a11 * a22 - a12 * a12;
  ModelVector<T> xdot(4);
  xdot(0) = x(2);
  xdot(1) = x(3);
  xdot(2) = (a22 * b1 - a12 * b2) / det;
  xdot(3) = (a11 * b2 - a12 * b1) / det;
  return xdot;
}

/// The rigid model (2 DOF: x, θ₀): the arm locked at its posture as one body with its
/// true mass, centre of gravity and inertia (RigidBodyDerivative with LockedArmBody).
struct RigidModel {
  static constexpr const char* kName = "rigid";  ///< Fidelity name.
  /// nx = 4: (x, θ₀, ẋ, θ̇₀).
  static int StateSize(const PlantParameters&) { return 4; }
  /// RigidBodyDerivative(LockedArmBody(p), x, u, p, p.friction_theta0).
  template <typename T>
  static ModelVector<T> Derivative(double /*t*/, const ModelVector<T>& x, const T& u,
                                   const PlantParameters& p) {
    return RigidBodyDerivative<T>(LockedArmBody(p), x, u, p, p.friction_theta0);
  }
  /// θ₀ + β, rad.
  template <typename T>
  static T ThetaCog(const ModelVector<T>& x, const PlantParameters& p) {
    return x(1) + LockedArmBody(p).offset;
  }
  /// Kinetic + gravity energy, J.
  static double Energy(const ModelVector<double>& x, const PlantParameters& p);
  /// Arm joints at their set points with zero rate.
  static JointState ToJoints(const ModelVector<double>& x, const PlantParameters& p);
  /// Takes x, θ₀ and their rates (the arm entries are ignored).
  /// @throws std::invalid_argument on wrong sizes.
  static ModelVector<double> FromJoints(const JointState& j, const PlantParameters& p);
};

/// The paper's virtual inverted pendulum (paper eq. 4 as corrected in docs/plant.md),
/// θ = θ_cog, m = m_cog, l = l_cog of the locked arm, M_e = M + J_w/R²:
/// @f[ (M_e+m)\ddot x + m l\cos\theta\,\ddot\theta - m l\sin\theta\,\dot\theta^2 =
///     \tau_w/R - b_x\dot x,\qquad m l\cos\theta\,\ddot x + m l^2\ddot\theta -
///     m g l\sin\theta = 0. @f]
/// State (x, θ_cog, ẋ, θ̇_cog).
struct PendulumModel {
  static constexpr const char* kName = "pendulum";  ///< Fidelity name.
  /// nx = 4: (x, θ_cog, ẋ, θ̇_cog).
  static int StateSize(const PlantParameters&) { return 4; }
  /// The virtual-pendulum equations above.
  template <typename T>
  static ModelVector<T> Derivative(double /*t*/, const ModelVector<T>& x, const T& u,
                                   const PlantParameters& p) {
    RigidBody point = LockedArmBody(p);
    point.offset = 0.0;
    point.inertia_cog = 0.0;
    return RigidBodyDerivative<T>(point, x, u, p, 0.0);  // No joint friction in eq. 4.
  }
  /// The state's θ_cog, rad.
  template <typename T>
  static T ThetaCog(const ModelVector<T>& x, const PlantParameters&) {
    return x(1);
  }
  /// Kinetic + gravity energy of the point mass and base, J.
  static double Energy(const ModelVector<double>& x, const PlantParameters& p);
  /// θ₀ = θ_cog − β (the link-0 angle of the locked arm with this θ_cog), arm at its
  /// set points with zero rate.
  static JointState ToJoints(const ModelVector<double>& x, const PlantParameters& p);
  /// θ_cog from the joint angles (paper eq. 2), θ̇_cog = θ̇₀ + … (the arm rates summed
  /// as if rigid); @throws std::invalid_argument on wrong sizes.
  static ModelVector<double> FromJoints(const JointState& j, const PlantParameters& p);
};

/// The three fidelities by name.
enum class PlantFidelity { kFull, kRigid, kPendulum };

/// "full", "rigid" or "pendulum".
const char* ToString(PlantFidelity fidelity);

/// Parses "full", "rigid" or "pendulum".
/// @throws std::invalid_argument for any other name.
PlantFidelity ParsePlantFidelity(const std::string& name);

}  // namespace ampc
