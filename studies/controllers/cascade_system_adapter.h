#pragma once

/// @file
/// The robot's cascade controllers (cascade.h) run through the any-plant interface
/// (system_controller.h) on the plant row `robot`: y = (x, θ_cog), r's x entry is the
/// position reference, the scheduling values give ρ = last_link_mass + payload, and
/// u = (τ_w). Every row of the controller table with a cascade factory gets a
/// `build_system` that builds the cascade and wraps it (registry.cc).

#include <memory>
#include <string>

#include "ampc/studies/controllers/cascade.h"
#include "ampc/studies/controllers/controller_settings.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc {

/// A CascadeController as a SystemController of the plant row `robot`.
class CascadeSystemAdapter final : public SystemController {
 public:
  /// @param name the row's name. @param cascade the controller (owned).
  /// @param context the robot's context (its outputs x, theta_cog and the stepping
  ///        parameters last_link_mass and payload are looked up by name).
  /// @throws InputError for a plant other than robot.
  CascadeSystemAdapter(std::string name, std::unique_ptr<CascadeController> cascade,
                       const SystemContext& context);

  std::string_view name() const override { return name_; }

  /// One sample: the cascade's measurement from y, r and the scheduling values.
  const SystemControlOutput& Step(double t, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& scheduling) override;

  void Reset() override { cascade_->Reset(); }

  /// The wrapped cascade.
  const CascadeController& cascade() const { return *cascade_; }

 private:
  std::string name_;
  std::unique_ptr<CascadeController> cascade_;
  int x_ = -1, theta_ = -1;  // output indices
  // Scheduling indices of last_link_mass and payload (−1: not scheduled: nominal).
  int last_link_ = -1, payload_ = -1;
  double nominal_last_link_ = 0, nominal_payload_ = 0;
  SystemControlOutput out_;
};

/// The ControllerContext of the robot row at the context's parameters (PlantParameters
/// with the row's values, its torque limit, the context's ts).
/// @throws InputError("", "plant", ...) for a plant other than robot.
ControllerContext RobotControllerContext(const SystemContext& context);

/// The cascade of `settings` (a row with a cascade factory) built for the robot row and
/// wrapped. @throws InputError for a plant other than robot or as ControllerSettings.
std::unique_ptr<SystemController> BuildCascadeOnRobot(const ControllerSettings& settings,
                                                      const SystemContext& context);

}  // namespace ampc
