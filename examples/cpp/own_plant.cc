// A plant of your own in one file and one table row (docs/bring-your-own-system.md): a
// mass on a spring and damper whose mass changes while it runs, made from a right-hand
// side templated on the scalar (exact Jacobians by AutoDiff), registered with
// RegisterPlant, then studied with the generic `lqg` and the `ampc` scheduled on its
// mass, through the same study file `ampc study run` reads.
//
//   build/release/examples/cpp/own_plant

#include <cmath>
#include <iostream>
#include <limits>
#include <memory>
#include <stdexcept>

#include "ampc/models/plants/autodiff_plant.h"
#include "ampc/studies/engine/system_study.h"

namespace {

// States (position, velocity), input force F; p = (mass, stiffness, damping, force_max):
// m ẍ = F − k x − c ẋ.
struct SpringMassRhs {
  template <typename T>
  Eigen::Matrix<T, 2, 1> operator()(const Eigen::Matrix<T, 2, 1>& x,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    Eigen::Matrix<T, 2, 1> xdot;
    xdot(0) = x(1);
    xdot(1) = (u(0) - p(1) * x(0) - p(2) * x(1)) / p(0);
    return xdot;
  }
};

ampc::PlantDefinition SpringMassDefinition() {
  ampc::PlantRowInfo info;
  info.name = "spring_mass";
  info.parameters = {{"mass", 1.0, "kg", "moving mass", 0.0, 10.0, true, /*steps=*/true},
                     {"stiffness", 4.0, "N/m", "spring constant", 0.0, 1e3, true, false},
                     {"damping", 0.4, "N·s/m", "viscous damping", 0.0, 1e3, false, false},
                     {"force_max", 20.0, "N", "|F| limit", 0.0, 1e3, true, false}};
  info.states = {{"x", "m", "position"}, {"v", "m/s", "velocity"}};
  info.inputs = {{"F", "N", "force"}};
  info.outputs = {{"x", "m", "position"}};
  info.output_states = {0};
  info.input_limits = [](const Eigen::VectorXd& p, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Constant(1, -p(3));
    *hi = Eigen::VectorXd::Constant(1, p(3));
  };
  info.equilibrium = [](const Eigen::VectorXd&) {
    return std::make_pair(Eigen::VectorXd::Zero(2).eval(),
                          Eigen::VectorXd::Zero(1).eval());
  };
  info.failure = [](const Eigen::VectorXd& x, const Eigen::VectorXd&) {
    return std::abs(x(0)) > 5.0 ? std::string("|x| > 5 m") : std::string();
  };
  ampc::PlantDefinition row;
  row.name = info.name;
  row.description = "a mass on a spring and damper, its mass stepping";
  row.source = "examples/cpp/own_plant.cc";
  row.build = [info](const std::string&) -> std::shared_ptr<const ampc::Plant> {
    return std::make_shared<ampc::AutoDiffPlant<SpringMassRhs, 2, 1>>(info,
                                                                      SpringMassRhs{});
  };
  return row;
}

}  // namespace

int main() {
  ampc::RegisterPlant(SpringMassDefinition());
  // The mass triples at 6 s; the ampc's model follows it, the lqg keeps its design.
  const ampc::SystemStudyConfig config = ampc::ParseSystemStudyConfig(
      "plant: {model: spring_mass}\n"
      "controllers: [lqg, ampc]\n"
      "lqg: {output_weight: [100], integral_weight: [100], input_weight: [0.01]}\n"
      "ampc: {schedule: mass, grid: [0.5, 1, 2, 3, 4], grid_absolute: true}\n"
      "scenario:\n"
      "  duration: 16\n"
      "  ts: 0.02\n"
      "  references: {x: [[0, 0], [1, 0.5], [9, -0.5]]}\n"
      "  events: [[6, mass, 3.0]]\n"
      "  noise: {x: 0.001}\n",
      "own_plant.cc");
  const ampc::SystemStudyResult result = ampc::RunSystemStudy(config);
  for (const ampc::SystemControllerResult& c : result.results) {
    const ampc::SystemMetrics& m = c.runs.front().metrics;
    std::cout << c.controller << ": IAE_x " << m.iae.front() << " m·s, ISCI " << m.isci
              << (m.failed ? " (failed: " + m.failure + ")" : std::string()) << "\n";
    // Both must follow the last step: within 2 cm at the end.
    const ampc::SystemRow& last = c.runs.front().rows.back();
    std::cout << "  final error " << std::abs(last.r(0) - last.y(0)) << " m\n";
    if (m.failed || std::abs(last.r(0) - last.y(0)) > 0.02) return 1;
  }
  return 0;
}
