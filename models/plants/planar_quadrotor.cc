// The planar quadrotor (a quadrotor in the vertical x–y plane: two rotors on an arm)
// with a payload at its centre of mass, the paper's varying-mass question in another
// body. Parameters of Tedrake's planar quadrotor (Underactuated Robotics).

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ampc/models/plants/autodiff_plant.h"
#include "ampc/models/plants/builtin_plants_internal.h"

namespace ampc {

namespace {

// Parameter indices of the planar quadrotor (the order of PlanarQuadrotorParameters()).
enum PlanarQuadrotorParameter {
  kPqMass,
  kPqArm,
  kPqInertia,
  kPqGravity,
  kPqPayload,
  kPqThrustMax,
  kPqFloor,
  kPqFailureAngle,
  kPqNumParameters
};

// ẋ of the planar quadrotor, states (x, y, φ, ẋ, ẏ, φ̇), thrusts u1, u2 (N) at ±r from
// the centre along the arm, m_t = m + payload (a point mass at the centre of mass adds
// mass, not inertia about it):
//   m_t ẍ = −(u1 + u2) sin φ,   m_t ÿ = (u1 + u2) cos φ − m_t g,   I φ̈ = r (u1 − u2).
struct PlanarQuadrotorRhs {
  template <typename T>
  Eigen::Matrix<T, 6, 1> operator()(const Eigen::Matrix<T, 6, 1>& s,
                                    const Eigen::Matrix<T, 2, 1>& u,
                                    const Eigen::VectorXd& p) const {
    using std::cos;
    using std::sin;
    const double mass = p(kPqMass) + p(kPqPayload);
    const T thrust = u(0) + u(1);
    Eigen::Matrix<T, 6, 1> out;
    out(0) = s(3);
    out(1) = s(4);
    out(2) = s(5);
    out(3) = -thrust * sin(s(2)) * T(1.0 / mass);
    out(4) = thrust * cos(s(2)) * T(1.0 / mass) - T(p(kPqGravity));
    out(5) = (u(0) - u(1)) * T(p(kPqArm) / p(kPqInertia));
    return out;
  }
};

std::vector<PlantParameterSpec> PlanarQuadrotorParameters() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<PlantParameterSpec> v(kPqNumParameters);
  v[kPqMass] = {"mass", 0.486, "kg", "m: mass of the body", 0.0, kInf, true};
  v[kPqArm] = {"arm", 0.25, "m", "r: centre to each rotor", 0.0, kInf, true};
  v[kPqInertia] = {"inertia", 0.00383, "kg*m^2", "I: inertia about the centre of mass",
                   0.0,       kInf,    true};
  v[kPqGravity] = {"gravity", 9.81, "m/s^2", "g", 0.0, kInf, false};
  v[kPqPayload] = {
      "payload", 0.0,  "kg",  "point mass at the centre of mass (adds no inertia)",
      0.0,       kInf, false, true};
  v[kPqThrustMax] = {"thrust_max", 6.0,  "N", "each thrust within [0, thrust_max]",
                     0.0,          kInf, true};
  v[kPqFloor] = {"floor", -2.0, "m", "y below it fails (the ground)"};
  v[kPqFailureAngle] = {"failure_angle",
                        80.0 * std::numbers::pi / 180.0,
                        "rad",
                        "|phi| beyond it fails (80 deg)",
                        0.0,
                        std::numbers::pi,
                        true};
  return v;
}

std::shared_ptr<const Plant> BuildPlanarQuadrotor(const std::string& fidelity) {
  if (!fidelity.empty()) {
    throw std::invalid_argument("planar_quadrotor has no fidelity '" + fidelity + "'");
  }
  PlantRowInfo info;
  info.name = "planar_quadrotor";
  info.parameters = PlanarQuadrotorParameters();
  info.states = {{"x", "m", "horizontal position"},
                 {"y", "m", "height"},
                 {"phi", "rad", "roll angle, positive tilting the thrust towards -x"},
                 {"x_dot", "m/s", "horizontal velocity"},
                 {"y_dot", "m/s", "vertical velocity"},
                 {"phi_dot", "rad/s", "roll rate"}};
  info.inputs = {{"u1", "N", "thrust of rotor 1 (at +r)"},
                 {"u2", "N", "thrust of rotor 2 (at -r)"}};
  info.outputs = {{"x", "m", "horizontal position"},
                  {"y", "m", "height"},
                  {"phi", "rad", "roll angle"}};
  info.output_states = {0, 1, 2};
  info.input_limits = [](const Eigen::VectorXd& p, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Zero(2);
    *hi = Eigen::VectorXd::Constant(2, p(kPqThrustMax));
  };
  info.equilibrium = [](const Eigen::VectorXd& p) {
    const double hover = 0.5 * (p(kPqMass) + p(kPqPayload)) * p(kPqGravity);
    if (hover > p(kPqThrustMax)) {
      throw std::invalid_argument("planar_quadrotor: hovering needs a thrust of " +
                                  std::to_string(hover) +
                                  " N per rotor, above thrust_max");
    }
    return std::make_pair(Eigen::VectorXd::Zero(6).eval(),
                          Eigen::VectorXd::Constant(2, hover).eval());
  };
  info.failure = [](const Eigen::VectorXd& x, const Eigen::VectorXd& p) -> std::string {
    if (!x.allFinite()) return "state not finite";
    if (std::abs(x(2)) > p(kPqFailureAngle)) return "|phi| > failure_angle";
    if (x(1) < p(kPqFloor)) return "y < floor";
    return "";
  };
  return std::make_shared<AutoDiffPlant<PlanarQuadrotorRhs, 6, 2>>(std::move(info),
                                                                   PlanarQuadrotorRhs{});
}

}  // namespace

PlantDefinition PlanarQuadrotorPlantDefinition() {
  PlantDefinition d;
  d.name = "planar_quadrotor";
  d.description =
      "planar quadrotor: two thrusts, six states, a payload that may change in flight "
      "(unstable, MIMO)";
  d.source =
      "Tedrake 2023, Underactuated Robotics: Algorithms for Walking, Running, Swimming, "
      "Flying, and Manipulation (MIT course notes), ch. 3, the planar quadrotor "
      "(m = 0.486 kg, r = 0.25 m, I = 0.00383 kg m^2)";
  d.build = BuildPlanarQuadrotor;
  return d;
}

}  // namespace ampc
