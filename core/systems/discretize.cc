#include "ampc/core/systems/discretize.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <unsupported/Eigen/MatrixFunctions>

namespace ampc {

namespace {

void CheckContinuous(const StateSpace& sys, double ts, const char* who) {
  sys.Validate();
  if (sys.IsDiscrete()) {
    throw std::invalid_argument(std::string(who) + ": the model is already discrete");
  }
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw std::invalid_argument(std::string(who) + ": sample time ts must be > 0");
  }
}

}  // namespace

StateSpace DiscretizeZoh(const StateSpace& sys, double ts) {
  CheckContinuous(sys, ts, "DiscretizeZoh");
  const int nx = sys.nx();
  const int nu = sys.nu();
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(nx + nu, nx + nu);
  m.topLeftCorner(nx, nx) = sys.A * ts;
  m.topRightCorner(nx, nu) = sys.B * ts;
  const Eigen::MatrixXd e = m.exp();
  StateSpace d;
  d.A = e.topLeftCorner(nx, nx);
  d.B = e.topRightCorner(nx, nu);
  d.C = sys.C;
  d.D = sys.D;
  d.ts = ts;
  return d;
}

StateSpace DiscretizeTustin(const StateSpace& sys, double ts) {
  CheckContinuous(sys, ts, "DiscretizeTustin");
  const int nx = sys.nx();
  const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(nx, nx);
  Eigen::PartialPivLU<Eigen::MatrixXd> lu(eye - 0.5 * ts * sys.A);
  if (nx > 0 && !(lu.rcond() > 1e-14)) {
    throw std::invalid_argument(
        "DiscretizeTustin: I − A ts/2 is singular (A has an eigenvalue at 2/ts)");
  }
  const double root_ts = std::sqrt(ts);
  const Eigen::MatrixXd fb = lu.solve(sys.B);  // F B
  StateSpace d;
  d.A = lu.solve(eye + 0.5 * ts * sys.A);
  d.B = root_ts * fb;
  // C F = (Fᵀ Cᵀ)ᵀ.
  const Eigen::MatrixXd cf_t = lu.transpose().solve(Eigen::MatrixXd(sys.C.transpose()));
  d.C = root_ts * cf_t.transpose();
  d.D = sys.D + 0.5 * ts * sys.C * fb;
  d.ts = ts;
  return d;
}

DisturbanceAugmentedModel AugmentInputDisturbance(
    const StateSpace& sys, const std::vector<int>& disturbance_inputs) {
  sys.Validate();
  if (!sys.IsDiscrete()) {
    throw std::invalid_argument(
        "AugmentInputDisturbance: the model must be discrete (ts > 0)");
  }
  const int nx = sys.nx();
  const int nu = sys.nu();
  if (disturbance_inputs.empty()) {
    throw std::invalid_argument("AugmentInputDisturbance: disturbance_inputs is empty");
  }
  std::vector<bool> is_disturbance(nu, false);
  for (int j : disturbance_inputs) {
    if (j < 0 || j >= nu) {
      throw std::invalid_argument("AugmentInputDisturbance: disturbance input " +
                                  std::to_string(j) + " is outside [0, " +
                                  std::to_string(nu) + ")");
    }
    if (is_disturbance[j]) {
      throw std::invalid_argument("AugmentInputDisturbance: disturbance input " +
                                  std::to_string(j) + " is listed twice");
    }
    is_disturbance[j] = true;
  }
  DisturbanceAugmentedModel out;
  out.disturbance_inputs = disturbance_inputs;
  for (int j = 0; j < nu; ++j) {
    if (!is_disturbance[j]) out.manipulated_inputs.push_back(j);
  }
  const int nd = static_cast<int>(disturbance_inputs.size());
  const int nm = static_cast<int>(out.manipulated_inputs.size());
  const int ny = sys.ny();
  StateSpace& m = out.model;
  m.A = Eigen::MatrixXd::Zero(nx + nd, nx + nd);
  m.A.topLeftCorner(nx, nx) = sys.A;
  m.A.bottomRightCorner(nd, nd).setIdentity();
  m.B = Eigen::MatrixXd::Zero(nx + nd, nm);
  m.C = Eigen::MatrixXd::Zero(ny, nx + nd);
  m.C.leftCols(nx) = sys.C;
  m.D = Eigen::MatrixXd::Zero(ny, nm);
  for (int k = 0; k < nd; ++k) {
    const int j = disturbance_inputs[k];
    m.A.block(0, nx + k, nx, 1) = sys.B.col(j);
    m.C.col(nx + k) = sys.D.col(j);
  }
  for (int k = 0; k < nm; ++k) {
    const int j = out.manipulated_inputs[k];
    m.B.block(0, k, nx, 1) = sys.B.col(j);
    m.D.col(k) = sys.D.col(j);
  }
  m.ts = sys.ts;
  out.G = Eigen::MatrixXd::Zero(nx + nd, nd);
  out.G.bottomRows(nd).setIdentity();
  return out;
}

}  // namespace ampc
