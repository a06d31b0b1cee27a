#include "ampc/core/design/lqr.h"

#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>

#include "ampc/core/design/riccati.h"

namespace ampc {

LqrResult Dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
               const Eigen::MatrixXd& N) {
  LqrResult r;
  r.S = SolveDare(A, B, Q, R, N).X;
  const Eigen::MatrixXd s = R + B.transpose() * r.S * B;
  Eigen::MatrixXd g = B.transpose() * r.S * A;
  if (N.size() != 0) g += N.transpose();
  r.K = Eigen::LDLT<Eigen::MatrixXd>(0.5 * (s + s.transpose())).solve(g);
  r.closed_loop_poles = (A - B * r.K).eigenvalues();
  return r;
}

LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
              const Eigen::MatrixXd& N) {
  LqrResult r;
  r.S = SolveCare(A, B, Q, R, N).X;
  Eigen::MatrixXd g = B.transpose() * r.S;
  if (N.size() != 0) g += N.transpose();
  r.K = Eigen::LLT<Eigen::MatrixXd>(0.5 * (R + R.transpose())).solve(g);
  r.closed_loop_poles = (A - B * r.K).eigenvalues();
  return r;
}

LqrResult Lqi(const StateSpace& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
              const Eigen::MatrixXd& N) {
  sys.Validate();
  const int nx = sys.nx();
  const int nu = sys.nu();
  const int ny = sys.ny();
  const int na = nx + ny;
  if (Q.rows() != na || Q.cols() != na) {
    throw std::invalid_argument("Lqi: Q is " + SizeString(Q) + ", expected " +
                                std::to_string(na) + "×" + std::to_string(na) +
                                " (nx + ny states)");
  }
  const double h = sys.IsDiscrete() ? sys.ts : 1.0;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(na, na);
  a.topLeftCorner(nx, nx) = sys.A;
  a.bottomLeftCorner(ny, nx) = -h * sys.C;
  if (sys.IsDiscrete()) a.bottomRightCorner(ny, ny).setIdentity();
  Eigen::MatrixXd b(na, nu);
  b.topRows(nx) = sys.B;
  b.bottomRows(ny) = -h * sys.D;
  return sys.IsDiscrete() ? Dlqr(a, b, Q, R, N) : Lqr(a, b, Q, R, N);
}

}  // namespace ampc
