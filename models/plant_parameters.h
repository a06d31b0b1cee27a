#pragma once

/// @file
/// Physical parameters of the two-wheeled robot manipulator (docs/plant.md,
/// "Parameters"), with the spec's values as defaults, validation and loading from YAML.

#include <string>
#include <vector>

namespace ampc {

/// The robot: a rolling base carrying a planar serial chain of links. Link 0 hangs on
/// the axle through a passive joint; links 1…n−1 are driven by PD servos that are part
/// of the plant; the payload is a point mass at the tip of the last link. A different
/// arm is a different set of these values (any number of links from 1 to kMaxLinks).
struct PlantParameters {
  static constexpr int kMaxLinks = 7;  ///< Most links a chain may have.

  double base_mass = 18.0;  ///< M: base mass incl. wheels, kg, > 0.
  double wheel_inertia =
      0.0225;  ///< J_w: inertia of both wheels about the axle, kg·m², ≥ 0.
  double wheel_radius = 0.15;  ///< R: wheel radius, m, > 0.
  double track_width = 0.65;   ///< W: track width, m, > 0 (unused by the planar model).
  double gravity = 9.81;       ///< g, m/s², ≥ 0.
  double friction_x = 0.0;     ///< b_x: viscous friction on x, N·s/m, ≥ 0.
  double friction_theta0 =
      0.0;  ///< b₀: viscous friction of the passive joint, N·m·s/rad, ≥ 0.
  double torque_limit = 15.0;  ///< τ_max: wheel torque saturation, N·m, > 0.
  double payload = 0.0;        ///< m_p: point mass at the gripper, kg, ≥ 0.
  std::vector<double> link_masses{1.5, 0.7, 0.4, 0.2};   ///< m_i, kg, each > 0.
  std::vector<double> link_lengths{0.2, 0.2, 0.2, 0.1};  ///< l_i, m, each > 0.
  std::vector<double> servo_kp{140.0, 30.0, 2.0};  ///< Kp of joints 1…n−1, N·m/rad, ≥ 0.
  std::vector<double> servo_kd{7.0, 1.5, 0.1};  ///< Kd of joints 1…n−1, N·m·s/rad, ≥ 0.
  /// Posture set points θ_1…θ_{n−1} (relative joint angles), rad; default 10° each.
  std::vector<double> arm_setpoint{0.17453292519943295, 0.17453292519943295,
                                   0.17453292519943295};

  /// Number of links n (link 0 included).
  int num_links() const { return static_cast<int>(link_masses.size()); }
  /// Number of generalized coordinates of the full model, 1 + n (x and the joint angles).
  int num_coordinates() const { return 1 + num_links(); }
  /// The LPV scheduling parameter of this plant, ρ = RhoFor(payload), kg.
  double rho() const { return RhoFor(payload); }
  /// ρ with payload `m_p` at the gripper: ρ = m_{n−1} + m_p, the mass of the last link
  /// (whatever the number of links n) plus the payload, kg. The one payload → ρ
  /// conversion; PayloadFor is its inverse.
  double RhoFor(double m_p) const { return link_masses.back() + m_p; }
  /// The payload that gives `rho`: m_p = ρ − m_{n−1}, kg. Plain arithmetic, no guard: a
  /// ρ below the last link's mass gives a negative payload, which the payload
  /// estimator's tables and the controllers' pendulum models extend to smoothly. A caller
  /// that needs a physical plant (Validate: payload ≥ 0) checks ρ ≥ m_{n−1} itself
  /// (BuildLpvGrid, `ampc linearize`).
  double PayloadFor(double rho) const { return rho - link_masses.back(); }
  /// Effective translational mass of the base, M_e = M + J_w / R², kg.
  double effective_base_mass() const {
    return base_mass + wheel_inertia / (wheel_radius * wheel_radius);
  }

  /// Checks every field (finite, signs, list sizes, 1 ≤ n ≤ kMaxLinks).
  /// @throws std::invalid_argument whose message starts with the bad field's name.
  void Validate() const;

  bool operator==(const PlantParameters&) const = default;  ///< Field by field.
};

/// Reads parameters from a YAML file; every key is optional (the default stays) and an
/// unknown key is an error. Keys: base_mass, wheel_inertia, wheel_radius, track_width,
/// gravity, friction_x, friction_theta0, torque_limit, payload (scalars), link_masses,
/// link_lengths, servo_kp, servo_kd, arm_setpoint_deg (lists; the set points in degrees).
/// @throws InputError(path, field, problem) when the file cannot be read or parsed, a
///         value has the wrong type, or the result fails Validate().
PlantParameters LoadPlantParameters(const std::string& path);

/// The YAML of `p` in the keys LoadPlantParameters reads (every key, one per line),
/// numbers in their shortest round-trip form.
std::string PlantParametersYaml(const PlantParameters& p);

/// Parses the same YAML from a string; `source` names it in errors.
/// @throws InputError(source, field, problem) as LoadPlantParameters.
PlantParameters ParsePlantParameters(const std::string& yaml_text,
                                     const std::string& source = "<string>");

}  // namespace ampc
