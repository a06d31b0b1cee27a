#pragma once

/// @file
/// core/design/: Riccati equations (DARE, CARE) and the LQR designs built on them.
///
/// Algebraic Riccati equations (discrete DARE and continuous CARE) with cross term.

#include <Eigen/Dense>

namespace ampc {

/// Solution of an algebraic Riccati equation and how well it satisfies it.
struct RiccatiResult {
  Eigen::MatrixXd X;  ///< nx × nx symmetric positive semidefinite stabilizing solution.
  /// ‖res(X)‖_F divided by the sum of the Frobenius norms of the terms of the equation
  /// (DARE: ‖X‖ + ‖AᵀXA‖ + ‖(AᵀXB+N)(R+BᵀXB)⁻¹(BᵀXA+Nᵀ)‖ + ‖Q‖; CARE: 2‖AᵀX‖ +
  /// ‖(XB+N)R⁻¹(BᵀX+Nᵀ)‖ + ‖Q‖), res being the equation's left minus right side; 0 when
  /// every term vanishes. Scale invariant, so meaningful for badly scaled weights.
  double relative_residual = 0.0;
  int iterations = 0;  ///< Doubling iterations plus Newton refinement steps.
};

/// Stabilizing solution of the discrete algebraic Riccati equation
/// @f[ X = A^T X A - (A^T X B + N)(R + B^T X B)^{-1}(B^T X A + N^T) + Q @f]
/// by the structure-preserving doubling algorithm after removing the cross term
/// (@f$ \bar A = A - B R^{-1} N^T,\ \bar Q = Q - N R^{-1} N^T @f$), followed by Newton
/// (Hewer) refinement steps while they reduce the residual.
/// @param A nx × nx. @param B nx × nu. @param Q nx × nx symmetric.
/// @param R nu × nu symmetric positive definite. @param N nx × nu, or empty for zero.
/// @throws std::invalid_argument when sizes disagree, matrices are not finite, Q or R is
/// not symmetric (relative 1e-10), R is not positive definite, (A, B) is not stabilizable
/// (PBH, see IsStabilizable), or (Ā, Q̄) has an unobservable mode on the unit circle
/// (| |λ| − 1 | ≤ 1e-8, PBH with relative tolerance 1e-9).
/// @throws std::runtime_error when the iteration does not give a stabilizing solution
/// with relative residual ≤ 1e-8 (e.g. Q̄ indefinite without a stabilizing solution).
RiccatiResult SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N = {});

/// Stabilizing solution of the continuous algebraic Riccati equation
/// @f[ A^T X + X A - (X B + N) R^{-1} (B^T X + N^T) + Q = 0 @f]
/// by a Cayley transform to an equivalent DARE solved by doubling, followed by Newton
/// (Kleinman) refinement steps while they reduce the residual.
/// @param A nx × nx. @param B nx × nu. @param Q nx × nx symmetric.
/// @param R nu × nu symmetric positive definite. @param N nx × nu, or empty for zero.
/// @throws std::invalid_argument as SolveDare, with the imaginary axis
/// (|Re λ| ≤ 1e-8 (1 + |λ|)) in place of the unit circle.
/// @throws std::runtime_error as SolveDare.
RiccatiResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N = {});

}  // namespace ampc
