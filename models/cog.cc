#include "ampc/models/cog.h"

#include <stdexcept>
#include <string>

namespace ampc {

CenterOfGravity<double> ComputeCenterOfGravity(const PlantParameters& p,
                                               const std::vector<double>& joint_angles) {
  if (static_cast<int>(joint_angles.size()) != p.num_links()) {
    throw std::invalid_argument(
        "ComputeCenterOfGravity: " + std::to_string(joint_angles.size()) +
        " joint angles given, expected " + std::to_string(p.num_links()));
  }
  return ComputeCenterOfGravity(
      p, Eigen::Map<const Eigen::VectorXd>(
             joint_angles.data(), static_cast<Eigen::Index>(joint_angles.size())));
}

CenterOfGravity<double> LockedArmCenterOfGravity(const PlantParameters& p) {
  Eigen::VectorXd angles(p.num_links());
  angles(0) = 0.0;
  for (int i = 1; i < p.num_links(); ++i) angles(i) = p.arm_setpoint[i - 1];
  return ComputeCenterOfGravity(p, angles);
}

}  // namespace ampc
