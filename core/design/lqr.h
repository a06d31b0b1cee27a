#pragma once

/// @file
/// Linear-quadratic regulators (continuous, discrete, with integral action).

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"

namespace ampc {

/// A state-feedback gain u = −K x, its Riccati solution and the closed-loop poles.
struct LqrResult {
  Eigen::MatrixXd K;  ///< nu × nx feedback gain (u = −K x).
  Eigen::MatrixXd S;  ///< nx × nx Riccati solution (cost-to-go xᵀ S x).
  Eigen::VectorXcd closed_loop_poles;  ///< nx eigenvalues of A − B K.
};

/// Discrete LQR minimizing @f$ \sum_k x_k^T Q x_k + u_k^T R u_k + 2 x_k^T N u_k @f$ for
/// @f$ x_{k+1} = A x_k + B u_k @f$: @f$ K = (R + B^T S B)^{-1}(B^T S A + N^T) @f$ with S
/// from SolveDare (MATLAB/Octave dlqr).
/// @param A nx × nx. @param B nx × nu. @param Q nx × nx. @param R nu × nu.
/// @param N nx × nu or empty.
/// @throws std::invalid_argument as SolveDare.
LqrResult Dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
               const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
               const Eigen::MatrixXd& N = {});

/// Continuous LQR minimizing @f$ \int x^T Q x + u^T R u + 2 x^T N u\,dt @f$ for
/// @f$ \dot x = A x + B u @f$: @f$ K = R^{-1}(B^T S + N^T) @f$ with S from SolveCare
/// (MATLAB/Octave lqr).
/// @param A nx × nx. @param B nx × nu. @param Q nx × nx. @param R nu × nu.
/// @param N nx × nu or empty.
/// @throws std::invalid_argument as SolveCare.
LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
              const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
              const Eigen::MatrixXd& N = {});

/// LQR with integral action on the outputs (MATLAB lqi; paper eq. 6) on the augmented
/// state @f$ [x; x_i] @f$. Continuous (sys.ts == 0): @f$ \dot x_i = r - y = r - C x - D u
/// @f$,
/// @f[ A_a = \begin{bmatrix} A & 0 \\ -C & 0 \end{bmatrix},\;
///     B_a = \begin{bmatrix} B \\ -D \end{bmatrix} @f]; discrete: forward-Euler
///     integrator
/// @f$ x_{i,k+1} = x_{i,k} + T_s (r - y_k) @f$,
/// @f[ A_a = \begin{bmatrix} A & 0 \\ -T_s C & I \end{bmatrix},\;
///     B_a = \begin{bmatrix} B \\ -T_s D \end{bmatrix} @f].
/// The gain K (nu × (nx+ny)) acts as u = −K [x; x_i].
/// @param sys the plant (nx states, nu inputs, ny outputs).
/// @param Q (nx+ny) × (nx+ny). @param R nu × nu. @param N (nx+ny) × nu or empty.
/// @throws std::invalid_argument as Lqr/Dlqr (e.g. when an integrator is not
/// stabilizable because the plant has a zero at s = 0 / z = 1).
LqrResult Lqi(const StateSpace& sys, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
              const Eigen::MatrixXd& N = {});

}  // namespace ampc
