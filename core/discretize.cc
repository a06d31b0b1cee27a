#include "ampc/core/discretize.h"

#include <cmath>
#include <stdexcept>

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

}  // namespace ampc
