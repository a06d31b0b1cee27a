#pragma once

/// @file
/// Algebraic Riccati equations (discrete DARE and continuous CARE) with cross term.

#include <Eigen/Dense>

namespace ampc {

/// Solution of an algebraic Riccati equation and how well it satisfies it.
struct RiccatiResult {
  Eigen::MatrixXd X;  ///< nx × nx symmetric positive semidefinite stabilizing solution.
  /// ‖res(X)‖_F / max(1, ‖Q‖_F, ‖X‖_F·max(1, ‖A‖_F²)) where res is the left-hand side
  /// minus the right-hand side of the equation solved (see SolveDare / SolveCare).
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
/// @throws std::invalid_argument when sizes disagree, matrices are not finite, R is not
/// positive definite, @f$ [Q\ N; N^T\ R] @f$ gives @f$ \bar Q @f$ not positive
/// semidefinite, (A, B) is not stabilizable, (Ā, Q̄^½) has an unobservable mode on the
/// unit circle, or the iteration fails to reach a relative residual ≤ 1e-8.
RiccatiResult SolveDare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N = {});

/// Stabilizing solution of the continuous algebraic Riccati equation
/// @f[ A^T X + X A - (X B + N) R^{-1} (B^T X + N^T) + Q = 0 @f]
/// by a Cayley transform to an equivalent DARE solved by doubling, followed by Newton
/// (Kleinman) refinement steps while they reduce the residual.
/// @param A nx × nx. @param B nx × nu. @param Q nx × nx symmetric.
/// @param R nu × nu symmetric positive definite. @param N nx × nu, or empty for zero.
/// @throws std::invalid_argument as SolveDare, with "imaginary axis" in place of
/// "unit circle".
RiccatiResult SolveCare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                        const Eigen::MatrixXd& N = {});

}  // namespace ampc
