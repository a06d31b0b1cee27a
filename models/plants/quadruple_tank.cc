// The quadruple-tank process of Johansson (2000): four tanks, two pumps whose flows are
// split between a lower and an upper tank by two valves (γ1, γ2). In the paper's units:
// levels in cm, areas in cm², time in s, pump voltages in V.

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ampc/models/plants/autodiff_plant.h"
#include "ampc/models/plants/builtin_plants_internal.h"

namespace ampc {

namespace {

// Parameter indices of the quadruple tank (the order of QuadrupleTankParameters()).
enum QuadrupleTankParameter {
  kQtA1,
  kQtA2,
  kQtA3,
  kQtA4,
  kQtOutlet1,
  kQtOutlet2,
  kQtOutlet3,
  kQtOutlet4,
  kQtK1,
  kQtK2,
  kQtGamma1,
  kQtGamma2,
  kQtGravity,
  kQtV1Op,
  kQtV2Op,
  kQtVoltageMax,
  kQtHeight,
  kQtNumParameters
};

// a √(2 g h) for h > 0, 0 for h ≤ 0 (an empty tank does not drain). Exact, with its
// derivatives, wherever h > 0.
template <typename T>
T QtOutflow(const T& h, double a, double g) {
  using std::sqrt;
  if (!(h > 0.0)) return h * 0.0;
  return T(a) * sqrt(T(2.0 * g) * h);
}

// Johansson (2000), eq. 1:
//   dh1/dt = −a1/A1 √(2 g h1) + a3/A1 √(2 g h3) + γ1 k1/A1 v1
//   dh2/dt = −a2/A2 √(2 g h2) + a4/A2 √(2 g h4) + γ2 k2/A2 v2
//   dh3/dt = −a3/A3 √(2 g h3) + (1 − γ2) k2/A3 v2
//   dh4/dt = −a4/A4 √(2 g h4) + (1 − γ1) k1/A4 v1
struct QuadrupleTankRhs {
  template <typename T>
  Eigen::Matrix<T, 4, 1> operator()(const Eigen::Matrix<T, 4, 1>& h,
                                    const Eigen::Matrix<T, 2, 1>& v,
                                    const Eigen::VectorXd& p) const {
    const double g = p(kQtGravity);
    const T q1 = QtOutflow(h(0), p(kQtOutlet1), g);
    const T q2 = QtOutflow(h(1), p(kQtOutlet2), g);
    const T q3 = QtOutflow(h(2), p(kQtOutlet3), g);
    const T q4 = QtOutflow(h(3), p(kQtOutlet4), g);
    const double k1 = p(kQtK1), k2 = p(kQtK2), g1 = p(kQtGamma1), g2 = p(kQtGamma2);
    Eigen::Matrix<T, 4, 1> out;
    out(0) = (q3 - q1 + T(g1 * k1) * v(0)) * T(1.0 / p(kQtA1));
    out(1) = (q4 - q2 + T(g2 * k2) * v(1)) * T(1.0 / p(kQtA2));
    out(2) = (T((1.0 - g2) * k2) * v(1) - q3) * T(1.0 / p(kQtA3));
    out(3) = (T((1.0 - g1) * k1) * v(0) - q4) * T(1.0 / p(kQtA4));
    return out;
  }
};

// The two settings of Johansson's Table 2 (k1, k2 in cm³/(V s); v at the operating
// point).
struct QtSetting {
  double k1, k2, gamma1, gamma2, v_op;
};
constexpr QtSetting kQtMinimumPhase{3.33, 3.35, 0.70, 0.60, 3.00};     // P−
constexpr QtSetting kQtNonminimumPhase{3.14, 3.29, 0.43, 0.34, 3.15};  // P+

std::vector<PlantParameterSpec> QuadrupleTankParameters(const QtSetting& s) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<PlantParameterSpec> v(kQtNumParameters);
  v[kQtA1] = {"A1", 28.0, "cm^2", "cross-section of tank 1", 0.0, kInf, true};
  v[kQtA2] = {"A2", 32.0, "cm^2", "cross-section of tank 2", 0.0, kInf, true};
  v[kQtA3] = {"A3", 28.0, "cm^2", "cross-section of tank 3", 0.0, kInf, true};
  v[kQtA4] = {"A4", 32.0, "cm^2", "cross-section of tank 4", 0.0, kInf, true};
  v[kQtOutlet1] = {"a1", 0.071, "cm^2", "outlet of tank 1", 0.0, kInf, true};
  v[kQtOutlet2] = {"a2", 0.057, "cm^2", "outlet of tank 2", 0.0, kInf, true};
  v[kQtOutlet3] = {"a3", 0.071, "cm^2", "outlet of tank 3", 0.0, kInf, true};
  v[kQtOutlet4] = {"a4", 0.057, "cm^2", "outlet of tank 4", 0.0, kInf, true};
  v[kQtK1] = {"k1", s.k1, "cm^3/(V*s)", "pump 1 flow per volt", 0.0, kInf, true};
  v[kQtK2] = {"k2", s.k2, "cm^3/(V*s)", "pump 2 flow per volt", 0.0, kInf, true};
  v[kQtGamma1] = {
      "gamma1", s.gamma1, "",    "share of pump 1 into tank 1 (the rest: tank 4)",
      0.0,      1.0,      false, true};
  v[kQtGamma2] = {
      "gamma2", s.gamma2, "",    "share of pump 2 into tank 2 (the rest: tank 3)",
      0.0,      1.0,      false, true};
  v[kQtGravity] = {"gravity", 981.0, "cm/s^2", "g", 0.0, kInf, true};
  v[kQtV1Op] = {"v1_op", s.v_op, "V", "pump 1 voltage of the equilibrium",
                0.0,     kInf,   true};
  v[kQtV2Op] = {"v2_op", s.v_op, "V", "pump 2 voltage of the equilibrium",
                0.0,     kInf,   true};
  v[kQtVoltageMax] = {"voltage_max", 10.0, "V", "pump voltages within [0, voltage_max]",
                      0.0,           kInf, true};
  v[kQtHeight] = {"height", 20.0, "cm", "tank height: a level above it overflows",
                  0.0,      kInf, true};
  return v;
}

// The levels at which the inputs v1_op, v2_op hold (f = 0), in closed form:
// √(2 g h3) = (1 − γ2) k2 v2 / a3, √(2 g h4) = (1 − γ1) k1 v1 / a4,
// √(2 g h1) = (γ1 k1 v1 + (1 − γ2) k2 v2) / a1, √(2 g h2) = (γ2 k2 v2 + (1 − γ1) k1 v1) /
// a2.
std::pair<Eigen::VectorXd, Eigen::VectorXd> QuadrupleTankEquilibrium(
    const Eigen::VectorXd& p) {
  const double g = p(kQtGravity);
  const double f1 = p(kQtK1) * p(kQtV1Op), f2 = p(kQtK2) * p(kQtV2Op);
  const double g1 = p(kQtGamma1), g2 = p(kQtGamma2);
  const auto level = [g](double flow, double a) {
    return flow * flow / (a * a * 2.0 * g);
  };
  Eigen::VectorXd h(4);
  h(0) = level(g1 * f1 + (1.0 - g2) * f2, p(kQtOutlet1));
  h(1) = level(g2 * f2 + (1.0 - g1) * f1, p(kQtOutlet2));
  h(2) = level((1.0 - g2) * f2, p(kQtOutlet3));
  h(3) = level((1.0 - g1) * f1, p(kQtOutlet4));
  for (int i = 0; i < 4; ++i) {
    if (!(h(i) > 0.0)) {
      throw std::invalid_argument(
          "quadruple_tank: tank " + std::to_string(i + 1) +
          " is empty at the operating voltages (gamma = 1 or v = 0)");
    }
  }
  Eigen::VectorXd v(2);
  v << p(kQtV1Op), p(kQtV2Op);
  return {h, v};
}

std::shared_ptr<const Plant> BuildQuadrupleTank(const std::string& fidelity) {
  const QtSetting* setting = nullptr;
  if (fidelity.empty() || fidelity == "minimum_phase") {
    setting = &kQtMinimumPhase;
  } else if (fidelity == "nonminimum_phase") {
    setting = &kQtNonminimumPhase;
  } else {
    throw std::invalid_argument("quadruple_tank has no fidelity '" + fidelity + "'");
  }
  PlantRowInfo info;
  info.name = "quadruple_tank";
  info.parameters = QuadrupleTankParameters(*setting);
  info.states = {{"h1", "cm", "level of tank 1 (lower left)"},
                 {"h2", "cm", "level of tank 2 (lower right)"},
                 {"h3", "cm", "level of tank 3 (upper left, drains into 1)"},
                 {"h4", "cm", "level of tank 4 (upper right, drains into 2)"}};
  info.inputs = {{"v1", "V", "pump 1 voltage (tanks 1 and 4)"},
                 {"v2", "V", "pump 2 voltage (tanks 2 and 3)"}};
  info.outputs = {{"h1", "cm", "level of tank 1"}, {"h2", "cm", "level of tank 2"}};
  info.output_states = {0, 1};
  info.input_limits = [](const Eigen::VectorXd& p, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Zero(2);
    *hi = Eigen::VectorXd::Constant(2, p(kQtVoltageMax));
  };
  info.equilibrium = QuadrupleTankEquilibrium;
  info.failure = [](const Eigen::VectorXd& h, const Eigen::VectorXd& p) -> std::string {
    for (int i = 0; i < 4; ++i) {
      const std::string tank = "tank " + std::to_string(i + 1);
      if (!std::isfinite(h(i))) return tank + " level not finite";
      if (h(i) <= 0.0) return tank + " empty";
      if (h(i) > p(kQtHeight)) return tank + " overflows";
    }
    return "";
  };
  return std::make_shared<AutoDiffPlant<QuadrupleTankRhs, 4, 2>>(std::move(info),
                                                                 QuadrupleTankRhs{});
}

}  // namespace

PlantDefinition QuadrupleTankPlantDefinition() {
  PlantDefinition d;
  d.name = "quadruple_tank";
  d.description =
      "quadruple-tank process: four coupled tanks, two pumps (stable, MIMO, minimum or "
      "non-minimum phase by the valves)";
  d.source =
      "Johansson 2000, The quadruple-tank process: a multivariable laboratory process "
      "with an adjustable zero, IEEE Trans. Control Syst. Technol. 8(3) (equations, "
      "Table 1 and Table 2)";
  d.fidelities = {"minimum_phase", "nonminimum_phase"};
  d.build = BuildQuadrupleTank;
  return d;
}

}  // namespace ampc
