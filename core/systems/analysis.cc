#include "ampc/core/systems/analysis.h"

#include <cmath>
#include <complex>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "ampc/core/systems/analysis_internal.h"

namespace ampc {

namespace {

void CheckPair(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool b_is_input,
               const char* who) {
  if (A.rows() != A.cols() || A.rows() == 0) {
    throw std::invalid_argument(std::string(who) +
                                ": A must be square and non-empty, got " + SizeString(A));
  }
  if (b_is_input ? B.rows() != A.rows() : B.cols() != A.rows()) {
    throw std::invalid_argument(
        std::string(who) + ": " + (b_is_input ? "B" : "C") + " is " + SizeString(B) +
        ", expected " +
        (b_is_input ? std::to_string(A.rows()) + "×m" : "p×" + std::to_string(A.rows())));
  }
}

// Smallest singular value of [A − λI, B].
double PbhSigmaMin(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                   std::complex<double> l) {
  const Eigen::Index n = A.rows();
  Eigen::MatrixXcd m(n, n + B.cols());
  m.leftCols(n) = A.cast<std::complex<double>>();
  m.leftCols(n).diagonal().array() -= l;
  m.rightCols(B.cols()) = B.cast<std::complex<double>>();
  Eigen::JacobiSVD<Eigen::MatrixXcd> svd(m);
  return svd.singularValues()(n - 1);
}

bool IsUnstableMode(std::complex<double> l, bool discrete) {
  return discrete ? std::abs(l) >= 1.0 - 1e-9 : l.real() >= -1e-9 * (1.0 + std::abs(l));
}

}  // namespace

namespace internal {

bool PbhModesControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                          int mode_filter, bool discrete) {
  // Controllability does not change when B is scaled, so B is scaled to the size of A
  // first: the test is then invariant to the units of the inputs.
  const double a_norm = A.norm();
  const double b_norm = B.norm();
  if (b_norm == 0.0) return false;
  const Eigen::MatrixXd b_scaled = B * ((a_norm > 0.0 ? a_norm : 1.0) / b_norm);
  const double scale = std::hypot(a_norm, b_scaled.norm());
  const Eigen::VectorXcd eig = A.eigenvalues();
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    const std::complex<double> l = eig(i);
    if (mode_filter == 1 && !IsUnstableMode(l, discrete)) continue;
    // A defective eigenvalue on the boundary (an integrator chain) is computed only to
    // about eps^(1/k) for a block of size k: growing means beyond 1e-5.
    if (mode_filter == 3 &&
        !(discrete ? std::abs(l) > 1.0 + 1e-5 : l.real() > 1e-5 * (1.0 + std::abs(l)))) {
      continue;
    }
    if (mode_filter == 2) {
      const bool on_boundary = discrete
                                   ? std::abs(std::abs(l) - 1.0) <= 1e-8
                                   : std::abs(l.real()) <= 1e-8 * (1.0 + std::abs(l));
      if (!on_boundary) continue;
    }
    if (PbhSigmaMin(A, b_scaled, l) <= tol * scale) return false;
  }
  return true;
}

}  // namespace internal

Eigen::MatrixXd ControllabilityMatrix(const Eigen::MatrixXd& A,
                                      const Eigen::MatrixXd& B) {
  CheckPair(A, B, true, "ControllabilityMatrix");
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  Eigen::MatrixXd c(n, n * m);
  Eigen::MatrixXd block = B;
  for (Eigen::Index k = 0; k < n; ++k) {
    c.middleCols(k * m, m) = block;
    block = A * block;
  }
  return c;
}

Eigen::MatrixXd ObservabilityMatrix(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  CheckPair(A, C, false, "ObservabilityMatrix");
  return ControllabilityMatrix(A.transpose(), C.transpose()).transpose();
}

bool IsControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol) {
  CheckPair(A, B, true, "IsControllable");
  if (!(tol > 0.0)) throw std::invalid_argument("IsControllable: tol must be > 0");
  return internal::PbhModesControllable(A, B, tol, 0, true);
}

bool IsObservable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, double tol) {
  CheckPair(A, C, false, "IsObservable");
  if (!(tol > 0.0)) throw std::invalid_argument("IsObservable: tol must be > 0");
  return internal::PbhModesControllable(A.transpose(), C.transpose(), tol, 0, true);
}

bool IsStabilizable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool discrete) {
  CheckPair(A, B, true, "IsStabilizable");
  return internal::PbhModesControllable(A, B, 1e-9, 1, discrete);
}

bool IsDetectable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, bool discrete) {
  CheckPair(A, C, false, "IsDetectable");
  return internal::PbhModesControllable(A.transpose(), C.transpose(), 1e-9, 1, discrete);
}

bool GrowingModesObservable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                            bool discrete) {
  CheckPair(A, C, false, "GrowingModesObservable");
  return internal::PbhModesControllable(A.transpose(), C.transpose(), 1e-9, 3, discrete);
}

Eigen::VectorXcd Poles(const StateSpace& sys) {
  sys.Validate();
  if (sys.nx() == 0) return {};
  return sys.A.eigenvalues();
}

StateSpace AssembleLqg(const StateSpace& plant, const LqrResult& lqr,
                       const KalmanGainResult& kalman) {
  plant.Validate();
  if (!plant.IsDiscrete()) {
    throw std::invalid_argument("AssembleLqg: the plant must be discrete (ts > 0)");
  }
  const int nx = plant.nx();
  const int nu = plant.nu();
  const int ny = plant.ny();
  if (lqr.K.rows() != nu || lqr.K.cols() != nx) {
    throw std::invalid_argument("AssembleLqg: K is " + SizeString(lqr.K) + ", expected " +
                                std::to_string(nu) + "×" + std::to_string(nx));
  }
  for (const auto* g : {&kalman.L, &kalman.M}) {
    if (g->rows() != nx || g->cols() != ny) {
      throw std::invalid_argument(
          std::string("AssembleLqg: ") + (g == &kalman.L ? "L" : "M") + " is " +
          SizeString(*g) + ", expected " + std::to_string(nx) + "×" + std::to_string(ny));
    }
  }
  const Eigen::MatrixXd& K = lqr.K;
  const Eigen::MatrixXd& L = kalman.L;
  const Eigen::MatrixXd& M = kalman.M;
  const Eigen::MatrixXd i_kmd = Eigen::MatrixXd::Identity(nu, nu) - K * M * plant.D;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(i_kmd);
  if (!lu.isInvertible()) {
    throw std::invalid_argument("AssembleLqg: I − K M D is singular (algebraic loop)");
  }
  StateSpace c;
  c.C = -lu.solve(K * (Eigen::MatrixXd::Identity(nx, nx) - M * plant.C));
  c.D = -lu.solve(K * M);
  const Eigen::MatrixXd b_ld = plant.B - L * plant.D;
  c.A = plant.A - L * plant.C + b_ld * c.C;
  c.B = L + b_ld * c.D;
  c.ts = plant.ts;
  return c;
}

}  // namespace ampc
