#include "ampc/studies/controllers/cascade_system_adapter.h"

#include <utility>

#include "ampc/common/input_error.h"
#include "ampc/studies/controllers/generic_design.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

namespace {

void RequireRobot(const SystemContext& c, const std::string& controller) {
  if (!c.plant || c.plant->name() != "robot") {
    throw InputError("", "plant",
                     "controller " + controller +
                         " is a cascade of the robot and runs on the plant robot only (" +
                         (c.plant ? "got " + c.plant->name() : std::string("no plant")) +
                         "); the generic controllers lqg, mpc, ampc, nmpc, pid run on "
                         "any plant");
  }
}

// p's value of parameter `name` (the row's, by name).
double ParameterOf(const SystemContext& c, const std::string& name) {
  const auto& specs = c.plant->parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].name == name) return c.parameters(static_cast<Eigen::Index>(i));
  }
  throw std::invalid_argument("plant robot has no parameter '" + name + "'");
}

}  // namespace

ControllerContext RobotControllerContext(const SystemContext& c) {
  RequireRobot(c, "(cascade)");
  ControllerContext cc;
  PlantParameters& p = cc.plant;
  p.base_mass = ParameterOf(c, "base_mass");
  p.wheel_inertia = ParameterOf(c, "wheel_inertia");
  p.wheel_radius = ParameterOf(c, "wheel_radius");
  p.gravity = ParameterOf(c, "gravity");
  p.friction_x = ParameterOf(c, "friction_x");
  p.friction_theta0 = ParameterOf(c, "friction_theta0");
  p.link_masses.back() = ParameterOf(c, "last_link_mass");
  p.payload = ParameterOf(c, "payload");
  p.torque_limit = ParameterOf(c, "torque_limit");
  cc.torque_limit = p.torque_limit;
  cc.ts = c.ts;
  return cc;
}

CascadeSystemAdapter::CascadeSystemAdapter(std::string name,
                                           std::unique_ptr<CascadeController> cascade,
                                           const SystemContext& context)
    : name_(std::move(name)), cascade_(std::move(cascade)) {
  RequireRobot(context, name_);
  const std::vector<std::string> outputs = generic::OutputNames(*context.plant);
  x_ = generic::IndexOf(outputs, "x");
  theta_ = generic::IndexOf(outputs, "theta_cog");
  if (x_ < 0 || theta_ < 0) {
    throw std::invalid_argument("plant robot has no outputs x and theta_cog");
  }
  last_link_ = generic::IndexOf(context.scheduling_names, "last_link_mass");
  payload_ = generic::IndexOf(context.scheduling_names, "payload");
  nominal_last_link_ = ParameterOf(context, "last_link_mass");
  nominal_payload_ = ParameterOf(context, "payload");
  out_.u = Eigen::VectorXd::Zero(1);
}

const SystemControlOutput& CascadeSystemAdapter::Step(double t, const Eigen::VectorXd& y,
                                                      const Eigen::VectorXd& r,
                                                      const Eigen::VectorXd& scheduling) {
  CascadeMeasurement m;
  m.t = t;
  m.x_ref = r(x_);
  m.x = y(x_);
  m.theta = y(theta_);
  const auto value = [&](int i, double nominal) {
    return i >= 0 && i < scheduling.size() ? scheduling(i) : nominal;
  };
  m.rho = value(last_link_, nominal_last_link_) + value(payload_, nominal_payload_);
  const CascadeOutput c = cascade_->Step(m);
  out_.u(0) = c.torque;
  out_.has_qp = c.has_qp;
  out_.qp_status = c.qp_status;
  out_.qp_iterations = c.qp_iterations;
  out_.qp_time_us = c.qp_time_us;
  out_.cost = c.cost;
  out_.slack = c.slack;
  out_.fallback = c.fallback;
  out_.schedule_clamped = c.rho_clamped;
  return out_;
}

std::unique_ptr<SystemController> BuildCascadeOnRobot(const ControllerSettings& settings,
                                                      const SystemContext& context) {
  RequireRobot(context, settings.name());
  return std::make_unique<CascadeSystemAdapter>(
      settings.name(), settings.Build(RobotControllerContext(context)), context);
}

}  // namespace ampc
