#include "ampc/core/systems/state_space.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace ampc {

std::string SizeString(const Eigen::MatrixXd& m) {
  std::ostringstream s;
  s << m.rows() << "×" << m.cols();
  return s.str();
}

namespace {

void CheckSize(const char* name, const Eigen::MatrixXd& m, Eigen::Index rows,
               Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    std::ostringstream s;
    s << "StateSpace: " << name << " is " << SizeString(m) << ", expected " << rows << "×"
      << cols;
    throw std::invalid_argument(s.str());
  }
  if (!m.allFinite()) {
    throw std::invalid_argument(std::string("StateSpace: ") + name +
                                " has a NaN or infinite entry");
  }
}

}  // namespace

void StateSpace::Validate() const {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument("StateSpace: A is " + SizeString(A) +
                                ", expected a square matrix");
  }
  const Eigen::Index n = A.rows();
  CheckSize("A", A, n, n);
  CheckSize("B", B, n, B.cols());
  CheckSize("C", C, C.rows(), n);
  CheckSize("D", D, C.rows(), B.cols());
  if (!(ts >= 0.0) || !std::isfinite(ts)) {
    throw std::invalid_argument("StateSpace: sample time ts must be finite and >= 0");
  }
}

StateSpace MakeStateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C,
                          Eigen::MatrixXd D, double ts) {
  StateSpace sys;
  if (D.size() == 0) D = Eigen::MatrixXd::Zero(C.rows(), B.cols());
  sys.A = std::move(A);
  sys.B = std::move(B);
  sys.C = std::move(C);
  sys.D = std::move(D);
  sys.ts = ts;
  sys.Validate();
  return sys;
}

}  // namespace ampc
