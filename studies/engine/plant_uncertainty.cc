#include "ampc/studies/engine/plant_uncertainty.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <complex>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"
#include "ampc/common/yaml_fields_internal.h"
#include "ampc/models/robot_linearization.h"

namespace ampc {

namespace {

// SplitMix64: a small, fully specified generator, so that a draw is the same on every
// platform and standard library.
class PlantDrawRng {
 public:
  explicit PlantDrawRng(std::uint64_t state) : state_(state) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double Symmetric() {  // uniform on [−1, 1)
    return 2.0 * static_cast<double>(Next() >> 11) * 0x1.0p-53 - 1.0;
  }

 private:
  std::uint64_t state_;
};

std::vector<double*> SpreadParameterValues(PlantParameters& p, const std::string& name) {
  const auto all = [](std::vector<double>& v) {
    std::vector<double*> out;
    for (double& x : v) out.push_back(&x);
    return out;
  };
  if (name == "base_mass") return {&p.base_mass};
  if (name == "wheel_inertia") return {&p.wheel_inertia};
  if (name == "wheel_radius") return {&p.wheel_radius};
  if (name == "friction_x") return {&p.friction_x};
  if (name == "friction_theta0") return {&p.friction_theta0};
  if (name == "link_masses") return all(p.link_masses);
  if (name == "link_lengths") return all(p.link_lengths);
  if (name == "servo_kp") return all(p.servo_kp);
  if (name == "servo_kd") return all(p.servo_kd);
  return {};
}

bool IsListParameter(const std::string& name) {
  return name == "link_masses" || name == "link_lengths" || name == "servo_kp" ||
         name == "servo_kd";
}

}  // namespace

std::vector<std::string> PlantSpreadParameters() {
  return {"base_mass",   "wheel_inertia", "wheel_radius", "friction_x", "friction_theta0",
          "link_masses", "link_lengths",  "servo_kp",     "servo_kd"};
}

PlantParameters DrawPlant(const PlantParameters& nominal, const PlantSpread& spread,
                          std::uint64_t seed, std::uint64_t draw) {
  PlantParameters p = nominal;
  if (spread.empty()) return p;
  PlantDrawRng rng(seed * 0xD1B54A32D192ED03ULL + draw);
  rng.Next();
  for (const auto& [name, s] : spread) {
    for (double* x : SpreadParameterValues(p, name)) *x *= 1.0 + s * rng.Symmetric();
  }
  return p;
}

PlantSpread ParsePlantSpread(const YAML::Node& node, const std::string& file,
                             const std::string& field) {
  if (!node.IsMap() && !node.IsNull()) {
    throw InputError(file, field, "expected a mapping of parameter names to spreads");
  }
  PlantSpread spread;
  if (node.IsNull()) return spread;
  yaml::RejectUnknownKeys(node, PlantSpreadParameters(), file, field);
  for (const std::string& name : PlantSpreadParameters()) {  // a fixed order
    if (!node[name]) continue;
    const std::string f = field + "." + name;
    const double s = yaml::Number(node[name], file, f);
    if (!(s >= 0.0 && s < 1.0)) {
      throw InputError(file, f, "a relative spread must be in [0, 1)");
    }
    spread.emplace_back(name, s);
  }
  return spread;
}

std::string PlantSpreadYaml(const PlantSpread& spread) {
  std::string out = "{";
  for (std::size_t i = 0; i < spread.size(); ++i) {
    if (i > 0) out += ", ";
    out += spread[i].first + ": " + NumberText(spread[i].second);
  }
  return out + "}";
}

std::string PlantSpreadText(const PlantSpread& spread) {
  std::string out;
  for (const auto& [name, s] : spread) {
    std::string words = name;
    std::replace(words.begin(), words.end(), '_', ' ');
    if (words == "friction theta0") words = "friction on θ₀";
    if (words == "servo kp") words = "servo Kp";
    if (words == "servo kd") words = "servo Kd";
    out +=
        (out.empty() ? "" : ", ") + words + " ±" + SignificantText(100.0 * s, 6) + " %";
  }
  return out;
}

std::vector<std::pair<std::string, double>> SpreadValues(const PlantParameters& plant,
                                                         const PlantSpread& spread) {
  PlantParameters p = plant;
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [name, s] : spread) {
    const std::vector<double*> values = SpreadParameterValues(p, name);
    for (std::size_t i = 0; i < values.size(); ++i) {
      out.emplace_back(IsListParameter(name) ? name + "." + std::to_string(i) : name,
                       *values[i]);
    }
  }
  return out;
}

void CheckRk4Stable(const PlantParameters& plant, const Scenario& scenario,
                    const PlantIntegration& integration) {
  if (integration.integrator != IntegratorKind::kRk4) return;
  const double dt = integration.dt;
  const PlantFidelity fidelity = ParsePlantFidelity(scenario.plant);
  for (const auto& [time, kg] : scenario.payload.points) {
    PlantParameters p = plant;
    p.payload = kg;
    const RobotLinearization lin = LinearizeUpright(fidelity, p, scenario.ts);
    const Eigen::VectorXcd poles =
        Eigen::EigenSolver<Eigen::MatrixXd>(lin.continuous.A, false).eigenvalues();
    for (Eigen::Index i = 0; i < poles.size(); ++i) {
      const std::complex<double> z = poles(i) * dt;
      const std::complex<double> r =
          1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)));
      // An unstable pole of the plant itself (the upright's) is not RK4's doing.
      if (poles(i).real() >= 0.0 || std::abs(r) <= 1.0) continue;
      throw std::invalid_argument(
          "the plant's pole " + SignificantText(poles(i).real(), 5) +
          (poles(i).imag() != 0.0
               ? (poles(i).imag() > 0 ? " + " : " - ") +
                     SignificantText(std::abs(poles(i).imag()), 5) + "i"
               : std::string()) +
          " 1/s (payload " + NumberText(kg) +
          " kg) is outside RK4's stability region at dt = " + NumberText(dt) +
          " s (|λ|·dt = " + SignificantText(std::abs(z), 4) +
          "): the run would not be the plant's; use simulation: {integrator: rk45} or a "
          "smaller dt");
    }
  }
}

}  // namespace ampc
