#pragma once

// Shared by the mpc_*_test.cc files: random problems, a brute-force evaluation of the
// MPC cost by simulation, and a test-only dense KKT solve for QPs whose only finite
// rows are equalities.

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/qp/qp_problem.h"

namespace ampc::testing {

inline Eigen::MatrixXd RandomMatrix(std::mt19937* rng, int rows, int cols,
                                    double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) m(i, j) = n(*rng);
  }
  return m;
}

/// A random stage model with spectral radius `radius` (scaled A).
inline MpcStageModel RandomStage(std::mt19937* rng, int nx, int nu, int nv, int ny,
                                 double radius = 0.95) {
  MpcStageModel s;
  s.A = RandomMatrix(rng, nx, nx);
  const double rho = s.A.eigenvalues().cwiseAbs().maxCoeff();
  s.A *= radius / rho;
  s.Bu = RandomMatrix(rng, nx, nu);
  s.Bv = RandomMatrix(rng, nx, nv, 0.3);
  s.C = RandomMatrix(rng, ny, nx);
  s.Dv = RandomMatrix(rng, ny, nv, 0.1);
  return s;
}

/// Evaluates J of mpc_problem.h by simulating the stage models under the input
/// trajectory u (nu × p), and returns the predicted outputs in *y (ny × p).
inline double SimulateCost(const MpcProblem& pr, const MpcStepData& d,
                           const Eigen::MatrixXd& u, const Eigen::VectorXd& slack,
                           Eigen::MatrixXd* y_out = nullptr) {
  const int p = pr.prediction_horizon;
  const auto col = [](const Eigen::MatrixXd& m, int i) -> Eigen::VectorXd {
    return m.col(m.cols() == 1 ? 0 : i);
  };
  const auto w = [](const Eigen::MatrixXd& m, int j, int i) {
    return m.size() == 0 ? 0.0 : m(j, m.cols() == 1 ? 0 : i);
  };
  Eigen::VectorXd x = d.x0;
  Eigen::VectorXd u_last = d.u_prev;
  Eigen::MatrixXd y(pr.ny, p);
  double J = 0.0;
  for (int i = 0; i < p; ++i) {
    const MpcStageModel& m = d.models.size() == 1 ? d.models[0] : d.models[i];
    Eigen::VectorXd vi = pr.nv > 0 ? col(d.v, i) : Eigen::VectorXd();
    Eigen::VectorXd vn = pr.nv > 0 ? col(d.v, i + 1) : Eigen::VectorXd();
    x = m.A * x + m.Bu * u.col(i) +
        (pr.nv > 0 ? Eigen::VectorXd(m.Bv * vi) : Eigen::VectorXd::Zero(pr.nx));
    y.col(i) =
        m.C * x + (pr.nv > 0 ? Eigen::VectorXd(m.Dv * vn) : Eigen::VectorXd::Zero(pr.ny));
    for (int j = 0; j < pr.ny; ++j) {
      const double e = w(pr.output_weight, j, i) * (y(j, i) - col(d.y_ref, i)(j));
      J += e * e;
    }
    for (int j = 0; j < pr.nu; ++j) {
      const double ur = d.u_ref.size() == 0 ? 0.0 : col(d.u_ref, i)(j);
      const double eu = w(pr.input_weight, j, i) * (u(j, i) - ur);
      const double ed = w(pr.input_rate_weight, j, i) * (u(j, i) - u_last(j));
      J += eu * eu + ed * ed;
    }
    u_last = u.col(i);
  }
  for (int s = 0; s < slack.size(); ++s) {
    J += pr.slack_weight * slack(s) * slack(s) + pr.slack_linear_weight * slack(s);
  }
  if (y_out != nullptr) *y_out = y;
  return J;
}

/// Test-only solve of a QP whose finite rows are all equalities (l = u): the KKT
/// system [P Aᵀ; A 0] by full-pivot LU. Fails the test on a finite inequality row.
inline Eigen::VectorXd SolveEqualityQp(const QpProblem& qp) {
  const Eigen::MatrixXd P = qp.P.ToDense();
  const Eigen::MatrixXd A = qp.A.ToDense();
  std::vector<int> eq;
  for (int i = 0; i < qp.m(); ++i) {
    const bool lo = qp.l(i) > -kQpInfinity, hi = qp.u(i) < kQpInfinity;
    if (lo && hi && qp.l(i) == qp.u(i)) {
      eq.push_back(i);
    } else if (lo || hi) {
      ADD_FAILURE() << "SolveEqualityQp: row " << i << " is a finite inequality";
    }
  }
  const int n = qp.n(), me = static_cast<int>(eq.size());
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + me, n + me);
  Eigen::VectorXd rhs(n + me);
  K.topLeftCorner(n, n) = P;
  rhs.head(n) = -qp.q;
  for (int k = 0; k < me; ++k) {
    K.block(n + k, 0, 1, n) = A.row(eq[k]);
    K.block(0, n + k, n, 1) = A.row(eq[k]).transpose();
    rhs(n + k) = qp.l(eq[k]);
  }
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  return sol.head(n);
}

/// The three MPC formulations, in the order of MpcFormulation.
inline const std::vector<MpcFormulation>& AllFormulations() {
  static const std::vector<MpcFormulation> kAll = {
      MpcFormulation::kCondensed, MpcFormulation::kSparse, MpcFormulation::kStagewise};
  return kAll;
}

/// Every backend of the registry the MPC tests run through: listed explicitly, so a
/// missing one fails instead of being skipped.
inline const std::vector<const char*>& MpcTestBackends() {
  static const std::vector<const char*> kBackends = {"active_set", "admm", "ipm",
                                                     "ipopt"};
  return kBackends;
}

}  // namespace ampc::testing
