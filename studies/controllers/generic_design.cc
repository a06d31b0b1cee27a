#include "ampc/studies/controllers/generic_design.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "ampc/common/input_error.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/models/plants/plant_lpv.h"
#include "ampc/solvers/qp/qp_solver.h"

namespace ampc::generic {

LinearDesign MakeLinearDesign(const SystemContext& context) {
  if (!context.plant) throw std::invalid_argument("the system context has no plant");
  const Plant& plant = *context.plant;
  if (context.x_eq.size() != plant.nx() || context.u_eq.size() != plant.nu()) {
    throw std::invalid_argument("the context's equilibrium does not fit plant " +
                                plant.name());
  }
  if (!(context.ts > 0)) throw std::invalid_argument("the sample time must be > 0");
  LinearDesign d;
  d.x_eq = context.x_eq;
  d.u_eq = context.u_eq;
  d.y_eq = plant.Outputs(context.x_eq, context.parameters);
  const Linearization lin =
      plant.Linearize(context.x_eq, context.u_eq, context.parameters);
  d.continuous = MakeStateSpace(lin.A, lin.B,
                                plant.OutputJacobian(context.x_eq, context.parameters));
  d.discrete = DiscretizeZoh(d.continuous, context.ts);
  plant.InputLimits(context.parameters, &d.u_min, &d.u_max);
  const int nx = plant.nx(), nu = plant.nu(), ny = plant.ny();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(nx + ny, nx + nu);
  m.topLeftCorner(nx, nx) = d.continuous.A;
  m.topRightCorner(nx, nu) = d.continuous.B;
  m.bottomLeftCorner(ny, nx) = d.continuous.C;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nx + ny, ny);
  rhs.bottomRows(ny).setIdentity();
  d.target = m.completeOrthogonalDecomposition().solve(rhs);
  if (!d.target.allFinite()) {
    throw std::invalid_argument("the steady-state target of plant " + plant.name() +
                                " is not finite");
  }
  return d;
}

Eigen::VectorXd Expand(const ControllerSettings& s, const std::string& key, int n,
                       const std::string& channels) {
  const std::vector<double>& v = s.Numbers(key);
  if (v.size() == 1) return Eigen::VectorXd::Constant(n, v[0]);
  if (static_cast<int>(v.size()) == n) {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), n);
  }
  throw InputError("", key,
                   "expected 1 entry (for every " + channels + ") or " +
                       std::to_string(n) + " (one per " + channels + "), got " +
                       std::to_string(v.size()));
}

Eigen::VectorXd Saturate(const Eigen::VectorXd& u, const Eigen::VectorXd& u_min,
                         const Eigen::VectorXd& u_max) {
  Eigen::VectorXd out = u;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    out(i) = std::clamp(u(i), u_min(i), u_max(i));
  }
  return out;
}

int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

std::vector<std::string> OutputNames(const Plant& plant) {
  std::vector<std::string> names;
  for (const SignalSpec& s : plant.outputs()) names.push_back(s.name);
  return names;
}

Eigen::VectorXd ScheduledParameters(const SystemContext& context,
                                    const Eigen::VectorXd& scheduling) {
  Eigen::VectorXd p = context.parameters;
  if (scheduling.size() == 0) return p;
  const auto& specs = context.plant->parameters();
  for (std::size_t i = 0; i < context.scheduling_names.size(); ++i) {
    if (static_cast<Eigen::Index>(i) >= scheduling.size()) break;
    for (std::size_t j = 0; j < specs.size(); ++j) {
      if (specs[j].name == context.scheduling_names[i]) {
        p(static_cast<Eigen::Index>(j)) = scheduling(static_cast<Eigen::Index>(i));
      }
    }
  }
  return p;
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  const auto flush = [&] {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
    item.clear();
  };
  for (char c : text) {
    if (c == ',') {
      flush();
    } else {
      item += c;
    }
  }
  flush();
  return out;
}

std::vector<std::string> AvailableQpBackends() {
  std::vector<std::string> backends;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    if (info.available) backends.push_back(info.id);
  }
  return backends;
}

}  // namespace ampc::generic
