// The cart-pole: a pole hinged on a cart driven by a horizontal force (Barto, Sutton &
// Anderson 1983; the equations as Florian 2007 derives them), with an optional point
// payload at the pole's tip.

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

// Parameter indices of the cart-pole (the order of CartPoleParameters()).
enum CartPoleParameter {
  kCpMassCart,
  kCpMassPole,
  kCpHalfLength,
  kCpGravity,
  kCpFriction,
  kCpPayload,
  kCpForceLimit,
  kCpTrackLimit,
  kCpFailureAngle,
  kCpNumParameters
};

// ẋ of the cart-pole, states (x, θ, ẋ, θ̇), θ = 0 upright, positive leaning towards +x.
// With S = m_p l + 2 l m_t (the pole's first moment about the hinge), J = (4/3) m_p l² +
// m_t (2l)² (its inertia about the hinge) and M = m_c + m_p + m_t:
//   M ẍ + S cos θ θ̈ = F − b ẋ + S sin θ θ̇²,   S cos θ ẍ + J θ̈ = S g sin θ.
// With m_t = 0 and b = 0 these are Florian's (2007) frictionless equations.
struct CartPoleRhs {
  template <typename T>
  Eigen::Matrix<T, 4, 1> operator()(const Eigen::Matrix<T, 4, 1>& s,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    using std::cos;
    using std::sin;
    const double mc = p(kCpMassCart), mp = p(kCpMassPole), l = p(kCpHalfLength);
    const double g = p(kCpGravity), b = p(kCpFriction), mt = p(kCpPayload);
    const double total = mc + mp + mt;
    const double first = mp * l + 2.0 * l * mt;
    const double inertia = 4.0 / 3.0 * mp * l * l + 4.0 * mt * l * l;
    const T sn = sin(s(1));
    const T cs = cos(s(1));
    const T r1 = u(0) - T(b) * s(2) + T(first) * sn * s(3) * s(3);
    const T r2 = T(first * g) * sn;
    const T a12 = T(first) * cs;
    const T det = T(total * inertia) - a12 * a12;
    Eigen::Matrix<T, 4, 1> out;
    out(0) = s(2);
    out(1) = s(3);
    out(2) = (T(inertia) * r1 - a12 * r2) / det;
    out(3) = (T(total) * r2 - a12 * r1) / det;
    return out;
  }
};

std::vector<PlantParameterSpec> CartPoleParameters() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<PlantParameterSpec> v(kCpNumParameters);
  v[kCpMassCart] = {"mass_cart", 1.0, "kg", "m_c: mass of the cart", 0.0, kInf, true};
  v[kCpMassPole] = {"mass_pole", 0.1,  "kg", "m_p: mass of the pole (a uniform rod)",
                    0.0,         kInf, true};
  v[kCpHalfLength] = {"half_length", 0.5,  "m", "l: hinge to the pole's centre of mass",
                      0.0,           kInf, true};
  v[kCpGravity] = {"gravity", 9.8, "m/s^2", "g", 0.0, kInf, false};
  v[kCpFriction] = {
      "friction_cart", 0.0, "N*s/m", "b: viscous friction of the cart", 0.0, kInf, false};
  v[kCpPayload] = {"payload", 0.0,  "kg",  "m_t: point mass at the pole's tip (2l)",
                   0.0,       kInf, false, true};
  v[kCpForceLimit] = {"force_limit", 10.0, "N", "|F| <= force_limit", 0.0, kInf, true};
  v[kCpTrackLimit] = {"track_limit", 2.4, "m", "|x| beyond it fails", 0.0, kInf, true};
  v[kCpFailureAngle] = {"failure_angle",
                        std::numbers::pi / 4.0,
                        "rad",
                        "|theta| beyond it fails (45 deg)",
                        0.0,
                        std::numbers::pi,
                        true};
  return v;
}

std::shared_ptr<const Plant> BuildCartPole(const std::string& fidelity) {
  if (!fidelity.empty()) {
    throw std::invalid_argument("cart_pole has no fidelity '" + fidelity + "'");
  }
  PlantRowInfo info;
  info.name = "cart_pole";
  info.parameters = CartPoleParameters();
  info.states = {{"x", "m", "cart position"},
                 {"theta", "rad", "pole angle from upright, positive towards +x"},
                 {"x_dot", "m/s", "cart velocity"},
                 {"theta_dot", "rad/s", "pole angular rate"}};
  info.inputs = {{"force", "N", "horizontal force on the cart"}};
  info.outputs = {{"x", "m", "cart position"}, {"theta", "rad", "pole angle"}};
  info.output_states = {0, 1};
  info.input_limits = [](const Eigen::VectorXd& p, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Constant(1, -p(kCpForceLimit));
    *hi = Eigen::VectorXd::Constant(1, p(kCpForceLimit));
  };
  info.equilibrium = [](const Eigen::VectorXd&) {
    return std::make_pair(Eigen::VectorXd::Zero(4).eval(),
                          Eigen::VectorXd::Zero(1).eval());
  };
  info.failure = [](const Eigen::VectorXd& x, const Eigen::VectorXd& p) -> std::string {
    if (!x.allFinite()) return "state not finite";
    if (std::abs(x(1)) > p(kCpFailureAngle)) return "|theta| > failure_angle";
    if (std::abs(x(0)) > p(kCpTrackLimit)) return "|x| > track_limit";
    return "";
  };
  return std::make_shared<AutoDiffPlant<CartPoleRhs, 4, 1>>(std::move(info),
                                                            CartPoleRhs{});
}

}  // namespace

PlantDefinition CartPolePlantDefinition() {
  PlantDefinition d;
  d.name = "cart_pole";
  d.description =
      "cart-pole: a pole balanced on a cart pushed by a force (unstable, one input)";
  d.source =
      "Barto, Sutton & Anderson 1983, Neuronlike adaptive elements that can solve "
      "difficult "
      "learning control problems (parameters); Florian 2007, Correct equations for the "
      "dynamics of the cart-pole system (equations)";
  d.build = BuildCartPole;
  return d;
}

}  // namespace ampc
