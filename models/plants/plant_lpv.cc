#include "ampc/models/plants/plant_lpv.h"

#include <stdexcept>
#include <utility>

#include "ampc/common/interrupt.h"

namespace ampc {

LpvPoint LinearizeAtEquilibrium(const Plant& plant, const Eigen::VectorXd& p,
                                double rho) {
  if (p.size() != static_cast<Eigen::Index>(plant.parameters().size())) {
    throw std::invalid_argument("plant " + plant.name() + ": expected " +
                                std::to_string(plant.parameters().size()) +
                                " parameters, got " + std::to_string(p.size()));
  }
  auto [x, u] = plant.Equilibrium(p);
  const Linearization lin = plant.Linearize(x, u, p);
  LpvPoint point;
  point.rho = rho;
  point.model = MakeStateSpace(lin.A, lin.B, plant.OutputJacobian(x, p));
  point.x_op = std::move(x);
  point.u_op = std::move(u);
  return point;
}

LpvModel LinearizeOverParameter(const Plant& plant, const Eigen::VectorXd& p,
                                const std::string& parameter,
                                const std::vector<double>& grid) {
  int index = -1;
  const auto& specs = plant.parameters();
  for (std::size_t i = 0; i < specs.size(); ++i) {
    if (specs[i].name == parameter) index = static_cast<int>(i);
  }
  if (index < 0) {
    throw std::invalid_argument("plant " + plant.name() + " has no parameter '" +
                                parameter + "'");
  }
  if (grid.empty()) throw std::invalid_argument("the LPV grid is empty");
  std::vector<LpvPoint> points;
  points.reserve(grid.size());
  for (double value : grid) {
    ThrowIfInterrupted();  // a linearization per grid point
    Eigen::VectorXd q = p;
    q(index) = value;
    points.push_back(LinearizeAtEquilibrium(plant, q, value));
  }
  return LpvModel(parameter, std::move(points));
}

}  // namespace ampc
