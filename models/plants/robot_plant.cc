// The paper's two-wheeled robot manipulator as one row of the plant table, in its three
// fidelities (models/robot_models.h): the full chain with its servos, the locked arm as
// one rigid body, and the virtual inverted pendulum.

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ampc/core/mpc/shooting_dynamics.h"
#include "ampc/core/systems/linearize.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/plants/builtin_plants_internal.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/models/robot_models.h"

namespace ampc {

namespace {

// Parameter indices of the robot (the order of RobotRowParameters()).
enum RobotRowParameter {
  kRbBaseMass,
  kRbWheelInertia,
  kRbWheelRadius,
  kRbGravity,
  kRbFrictionX,
  kRbFrictionTheta0,
  kRbLastLinkMass,
  kRbPayload,
  kRbTorqueLimit,
  kRbFallenAngle,
  kRbNumParameters
};

std::vector<PlantParameterSpec> RobotRowParameters() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const PlantParameters d;  // the built-in values (models/default_plant.yaml)
  std::vector<PlantParameterSpec> v(kRbNumParameters);
  v[kRbBaseMass] = {"base_mass", d.base_mass, "kg", "M: base mass incl. wheels",
                    0.0,         kInf,        true};
  v[kRbWheelInertia] = {"wheel_inertia",
                        d.wheel_inertia,
                        "kg*m^2",
                        "J_w: both wheels about the axle",
                        0.0,
                        kInf,
                        false};
  v[kRbWheelRadius] = {"wheel_radius", d.wheel_radius, "m", "R", 0.0, kInf, true};
  v[kRbGravity] = {"gravity", d.gravity, "m/s^2", "g", 0.0, kInf, false};
  v[kRbFrictionX] = {"friction_x", d.friction_x, "N*s/m", "b_x: viscous friction on x",
                     0.0,          kInf,         false};
  v[kRbFrictionTheta0] = {"friction_theta0",
                          d.friction_theta0,
                          "N*m*s/rad",
                          "b_0: viscous friction of the passive joint",
                          0.0,
                          kInf,
                          false};
  v[kRbLastLinkMass] = {"last_link_mass",
                        d.link_masses.back(),
                        "kg",
                        "m_{n-1}: mass of the last link (rho = last_link_mass + payload)",
                        0.0,
                        kInf,
                        true,
                        true};
  v[kRbPayload] = {"payload", d.payload, "kg",  "m_p: point mass at the gripper",
                   0.0,       kInf,      false, true};
  v[kRbTorqueLimit] = {
      "torque_limit", d.torque_limit, "N*m", "|tau_w| <= torque_limit", 0.0, kInf, true};
  v[kRbFallenAngle] = {"fallen_angle",
                       1.0471975511965976,
                       "rad",
                       "|theta_cog| beyond it has fallen (60 deg)",
                       0.0,
                       3.141592653589793,
                       true};
  return v;
}

// The robot's PlantParameters at p: the built-in arm (link masses but the last, lengths,
// servos, posture) with the row's values.
PlantParameters RobotParametersAt(const Eigen::VectorXd& p) {
  PlantParameters r;
  r.base_mass = p(kRbBaseMass);
  r.wheel_inertia = p(kRbWheelInertia);
  r.wheel_radius = p(kRbWheelRadius);
  r.gravity = p(kRbGravity);
  r.friction_x = p(kRbFrictionX);
  r.friction_theta0 = p(kRbFrictionTheta0);
  r.link_masses.back() = p(kRbLastLinkMass);
  r.payload = p(kRbPayload);
  r.torque_limit = p(kRbTorqueLimit);
  return r;
}

// The fidelity's ẋ = f(x, τ_w) in the form AutoDiffRk4Dynamics takes.
template <typename Model, int NX>
struct RobotRowRhs {
  template <typename T>
  Eigen::Matrix<T, NX, 1> operator()(const Eigen::Matrix<T, NX, 1>& s,
                                     const Eigen::Matrix<T, 1, 1>& u,
                                     const Eigen::VectorXd& p) const {
    const PlantParameters params = RobotParametersAt(p);
    const ModelVector<T> x = s;
    const ModelVector<T> xdot = Model::template Derivative<T>(0.0, x, u(0), params);
    return xdot;
  }
};

template <typename Model, int NX>
class RobotRowPlant final : public Plant {
 public:
  RobotRowPlant(PlantFidelity fidelity) : fidelity_(fidelity) {
    name_ = "robot";
    parameters_ = RobotRowParameters();
    const PlantParameters d;
    for (const std::string& s : StateNames(fidelity, d)) {
      const bool rate = s.size() > 4 && s.compare(s.size() - 4, 4, "_dot") == 0;
      const bool position = s == "x" || s == "x_dot";
      const std::string unit = position ? (rate ? "m/s" : "m") : (rate ? "rad/s" : "rad");
      std::string doc;
      if (s == "x")
        doc = "wheel axle position";
      else if (s == "x_dot")
        doc = "wheel axle velocity";
      else if (s == "theta_cog")
        doc = "angle of the centre of gravity from upright";
      else if (s == "theta_cog_dot")
        doc = "its rate";
      else if (rate)
        doc = "rate of " + s.substr(0, s.size() - 4);
      else if (s == "theta0")
        doc = "passive joint angle of link 0 from upright";
      else
        doc = "relative joint angle of link " + s.substr(5);
      states_.push_back({s, unit, doc});
    }
    if (static_cast<int>(states_.size()) != NX) {
      throw std::logic_error("robot: state count of the fidelity changed");
    }
    inputs_ = {{"tau_w", "N*m", "total wheel torque"}};
    outputs_ = {{"x", "m", "wheel axle position"},
                {"theta_cog", "rad", "angle of the centre of gravity (paper eq. 2)"}};
  }

  const std::string& name() const override { return name_; }
  const std::vector<PlantParameterSpec>& parameters() const override {
    return parameters_;
  }
  const std::vector<SignalSpec>& states() const override { return states_; }
  const std::vector<SignalSpec>& inputs() const override { return inputs_; }
  const std::vector<SignalSpec>& outputs() const override { return outputs_; }

  void InputLimits(const Eigen::VectorXd& p, Eigen::VectorXd* u_min,
                   Eigen::VectorXd* u_max) const override {
    *u_min = Eigen::VectorXd::Constant(1, -p(kRbTorqueLimit));
    *u_max = Eigen::VectorXd::Constant(1, p(kRbTorqueLimit));
  }

  Eigen::VectorXd Derivative(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                             const Eigen::VectorXd& p) const override {
    const PlantParameters params = RobotParametersAt(p);
    const ModelVector<double> xm = x;
    return Model::template Derivative<double>(0.0, xm, u(0), params);
  }

  Linearization Linearize(const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                          const Eigen::VectorXd& p) const override {
    const PlantParameters params = RobotParametersAt(p);
    return ampc::Linearize(ModelFunction<Model>{&params}, x, u);
  }

  Eigen::VectorXd Outputs(const Eigen::VectorXd& x,
                          const Eigen::VectorXd& p) const override {
    const PlantParameters params = RobotParametersAt(p);
    const ModelVector<double> xm = x;
    Eigen::VectorXd y(2);
    y << x(0), Model::template ThetaCog<double>(xm, params);
    return y;
  }

  Eigen::MatrixXd OutputJacobian(const Eigen::VectorXd& x,
                                 const Eigen::VectorXd& p) const override {
    const PlantParameters params = RobotParametersAt(p);
    return ampc::Linearize(ModelOutput<Model>{&params}, x, Eigen::VectorXd::Zero(1)).A;
  }

  std::pair<Eigen::VectorXd, Eigen::VectorXd> Equilibrium(
      const Eigen::VectorXd& p) const override {
    const PlantParameters params = RobotParametersAt(p);
    UprightEquilibrium eq;
    try {
      eq = FindUprightEquilibrium(fidelity_, params);
    } catch (const std::runtime_error& e) {
      throw std::invalid_argument(std::string("robot: ") + e.what());
    }
    return {eq.x, Eigen::VectorXd::Zero(1)};
  }

  std::string Failure(const Eigen::VectorXd& x, const Eigen::VectorXd& p) const override {
    if (!x.allFinite()) return "state not finite";
    const PlantParameters params = RobotParametersAt(p);
    const ModelVector<double> xm = x;
    if (std::abs(Model::template ThetaCog<double>(xm, params)) > p(kRbFallenAngle)) {
      return "|theta_cog| > fallen_angle (fell)";
    }
    return "";
  }

  std::shared_ptr<const ShootingDynamics> Shooting(double interval,
                                                   int substeps) const override {
    return std::make_shared<AutoDiffRk4Dynamics<RobotRowRhs<Model, NX>, NX, 1>>(
        RobotRowRhs<Model, NX>{}, interval, substeps);
  }

 private:
  PlantFidelity fidelity_;
  std::string name_;
  std::vector<PlantParameterSpec> parameters_;
  std::vector<SignalSpec> states_, inputs_, outputs_;
};

// States of the full model of the built-in arm: 2 (1 + n) with n = 4 links.
constexpr int kRobotFullStates = 2 * (1 + 4);

std::shared_ptr<const Plant> BuildRobot(const std::string& fidelity) {
  if (fidelity.empty() || fidelity == "full") {
    if (PlantParameters{}.num_links() != 4) throw std::logic_error("robot: arm changed");
    return std::make_shared<RobotRowPlant<FullModel, kRobotFullStates>>(
        PlantFidelity::kFull);
  }
  if (fidelity == "rigid") {
    return std::make_shared<RobotRowPlant<RigidModel, 4>>(PlantFidelity::kRigid);
  }
  if (fidelity == "pendulum") {
    return std::make_shared<RobotRowPlant<PendulumModel, 4>>(PlantFidelity::kPendulum);
  }
  throw std::invalid_argument("robot has no fidelity '" + fidelity + "'");
}

}  // namespace

PlantDefinition RobotPlantDefinition() {
  PlantDefinition d;
  d.name = "robot";
  d.description =
      "the paper's two-wheeled robot manipulator: a balancing base with a four-link arm "
      "and a payload (unstable, one input)";
  d.source = "docs/plant.md (the spec's robot; models/default_plant.yaml values)";
  d.fidelities = {"full", "rigid", "pendulum"};
  d.build = BuildRobot;
  return d;
}

}  // namespace ampc
