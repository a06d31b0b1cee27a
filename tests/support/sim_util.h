#pragma once

// Data generators for the identification tests: known discrete models driven by seeded
// random inputs, with seeded measurement noise.

#include <random>

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"

namespace ampc::testing_util {

// ARMAX coefficients of a SISO discrete model with D = 0, from its characteristic
// polynomial and Markov parameters (independent of the code under test):
// det(zI − A) = z^n + a_1 z^{n−1} + … + a_n, and for the observer form
// h_i = b_i − Σ_{j<i} a_j h_{i−j}, so b_i = h_i + Σ_{j<i} a_j h_{i−j}.
struct Coefficients {
  Eigen::VectorXd a;
  Eigen::VectorXd b;
};

inline Coefficients CoefficientsOf(const StateSpace& sys) {
  const int n = sys.nx();
  // Characteristic polynomial by the Faddeev–LeVerrier recursion.
  Eigen::VectorXd a(n);
  Eigen::MatrixXd M = Eigen::MatrixXd::Identity(n, n);
  for (int k = 1; k <= n; ++k) {
    const Eigen::MatrixXd AM = sys.A * M;
    a(k - 1) = -AM.trace() / k;
    M = AM + a(k - 1) * Eigen::MatrixXd::Identity(n, n);
  }
  Eigen::VectorXd h(n);
  Eigen::MatrixXd AkB = sys.B;
  for (int i = 0; i < n; ++i) {
    h(i) = (sys.C * AkB)(0, 0);
    AkB = sys.A * AkB;
  }
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    b(i) = h(i);
    for (int j = 0; j < i; ++j) b(i) += a(j) * h(i - 1 - j);
  }
  return {a, b};
}

// Simulates x_{k+1} = A x + B u_k, y_k = C x_k + D u_k from x0; y is N × ny.
inline Eigen::MatrixXd Simulate(const StateSpace& sys, const Eigen::MatrixXd& u,
                                Eigen::VectorXd* x) {
  Eigen::MatrixXd y(u.rows(), sys.ny());
  for (int k = 0; k < u.rows(); ++k) {
    const Eigen::VectorXd uk = u.row(k).transpose();
    y.row(k) = (sys.C * *x + sys.D * uk).transpose();
    *x = sys.A * *x + sys.B * uk;
  }
  return y;
}

inline Eigen::MatrixXd GaussianMatrix(int rows, int cols, double sigma,
                                      std::mt19937* rng) {
  std::normal_distribution<double> d(0.0, sigma);
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = d(*rng);
  }
  return m;
}

}  // namespace ampc::testing_util
