#include "ampc/models/plants/plant_simulation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ampc {

namespace {

void CheckPlantSizes(const Plant& plant, const Eigen::VectorXd& x,
                     const Eigen::VectorXd& u, const Eigen::VectorXd& p) {
  if (x.size() != plant.nx() || u.size() != plant.nu() ||
      p.size() != static_cast<Eigen::Index>(plant.parameters().size())) {
    throw std::invalid_argument(
        "plant " + plant.name() + ": expected x of " + std::to_string(plant.nx()) +
        ", u of " + std::to_string(plant.nu()) + " and p of " +
        std::to_string(plant.parameters().size()) + ", got " + std::to_string(x.size()) +
        ", " + std::to_string(u.size()) + " and " + std::to_string(p.size()));
  }
}

Eigen::VectorXd Rk4Steps(const Plant& plant, Eigen::VectorXd x, const Eigen::VectorXd& u,
                         const Eigen::VectorXd& p, double h, int substeps) {
  const double d = h / substeps;
  for (int i = 0; i < substeps; ++i) {
    const Eigen::VectorXd k1 = plant.Derivative(x, u, p);
    const Eigen::VectorXd k2 = plant.Derivative(x + 0.5 * d * k1, u, p);
    const Eigen::VectorXd k3 = plant.Derivative(x + 0.5 * d * k2, u, p);
    const Eigen::VectorXd k4 = plant.Derivative(x + d * k3, u, p);
    x += (d / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return x;
}

}  // namespace

Eigen::VectorXd StepPlantRk4(const Plant& plant, const Eigen::VectorXd& x,
                             const Eigen::VectorXd& u, const Eigen::VectorXd& p, double h,
                             int substeps) {
  if (!(h >= 0.0) || !std::isfinite(h)) {
    throw std::invalid_argument("StepPlantRk4: h must be finite and >= 0");
  }
  if (substeps < 1) throw std::invalid_argument("StepPlantRk4: substeps must be >= 1");
  CheckPlantSizes(plant, x, u, p);
  return Rk4Steps(plant, x, u, p, h, substeps);
}

std::vector<Eigen::VectorXd> SimulatePlant(
    const Plant& plant, const Eigen::VectorXd& x0,
    const std::vector<Eigen::VectorXd>& u_per_sample, const Eigen::VectorXd& p, double ts,
    double dt) {
  if (!(ts > 0.0) || !std::isfinite(ts) || !(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("SimulatePlant: ts and dt must be finite and > 0");
  }
  const int substeps = std::max(1, static_cast<int>(std::ceil(ts / dt - 1e-9)));
  std::vector<Eigen::VectorXd> states;
  states.reserve(u_per_sample.size() + 1);
  states.push_back(x0);
  for (const Eigen::VectorXd& u : u_per_sample) {
    CheckPlantSizes(plant, states.back(), u, p);
    states.push_back(Rk4Steps(plant, states.back(), u, p, ts, substeps));
  }
  if (u_per_sample.empty())
    CheckPlantSizes(plant, x0, Eigen::VectorXd::Zero(plant.nu()), p);
  return states;
}

}  // namespace ampc
