#pragma once

/// @file
/// The centre-of-gravity reduction of paper eq. 2: links 0…n−1 and the payload seen
/// from the axle as one point mass, templated on the scalar type.

#include <cmath>
#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plant_parameters.h"

namespace ampc {

/// The centre of gravity of links and payload relative to the axle (docs/plant.md).
template <typename T>
struct CenterOfGravity {
  T mass;     ///< m_cog = Σ m_i + m_p, kg.
  T x;        ///< x_cog = Σ m_i x_i / m_cog, m (forward of the axle).
  T z;        ///< z_cog = Σ m_i z_i / m_cog, m (above the axle).
  T length;   ///< l_cog = √(x_cog² + z_cog²), m.
  T angle;    ///< θ_cog = atan2(x_cog, z_cog), rad from the upward vertical.
  T inertia;  ///< I_cog: inertia of rods and payload about the centre of gravity, kg·m².
};

/// Paper eq. 2 for the joint angles θ₀…θ_{n−1} (relative, rad; size n) and p.payload.
/// Link i is a uniform rod (centre at its midpoint, inertia m_i l_i²/12); the payload
/// sits at the tip of the last link.
template <typename Derived>
CenterOfGravity<typename Derived::Scalar> ComputeCenterOfGravity(
    const PlantParameters& p, const Eigen::MatrixBase<Derived>& joint_angles) {
  using T = typename Derived::Scalar;
  using std::atan2;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const int n = p.num_links();
  T phi = T(0.0);
  T px = T(0.0);  // Joint position relative to the axle.
  T pz = T(0.0);
  T mx = T(0.0);  // First moments.
  T mz = T(0.0);
  T second = T(0.0);  // Σ (I_i + m_i |r_i|²) about the axle.
  double mass = p.payload;
  for (int i = 0; i < n; ++i) {
    phi = phi + joint_angles(i);
    const T s = sin(phi);
    const T c = cos(phi);
    const double m = p.link_masses[i];
    const double l = p.link_lengths[i];
    const T cx = px + (l / 2.0) * s;
    const T cz = pz + (l / 2.0) * c;
    mx = mx + m * cx;
    mz = mz + m * cz;
    second = second + m * l * l / 12.0 + m * (cx * cx + cz * cz);
    px = px + l * s;
    pz = pz + l * c;
    mass += m;
  }
  mx = mx + p.payload * px;
  mz = mz + p.payload * pz;
  second = second + p.payload * (px * px + pz * pz);
  CenterOfGravity<T> cog;
  cog.mass = T(mass);
  cog.x = mx / mass;
  cog.z = mz / mass;
  cog.length = sqrt(cog.x * cog.x + cog.z * cog.z);
  cog.angle = atan2(cog.x, cog.z);
  // Parallel-axis theorem: I_axle = I_cog + m l².
  cog.inertia = second - mass * (cog.x * cog.x + cog.z * cog.z);
  return cog;
}

/// ComputeCenterOfGravity for a list of joint angles θ₀…θ_{n−1} (rad).
/// @throws std::invalid_argument when the list does not have p.num_links() entries.
CenterOfGravity<double> ComputeCenterOfGravity(const PlantParameters& p,
                                               const std::vector<double>& joint_angles);

/// The centre of gravity with link 0 upright (θ₀ = 0) and the arm at its set points:
/// the locked arm as one body. Its `angle` is the offset β with θ_cog = θ₀ + β for the
/// locked arm (rotating the whole chain by θ₀ rotates the centre of gravity by θ₀).
CenterOfGravity<double> LockedArmCenterOfGravity(const PlantParameters& p);

}  // namespace ampc
