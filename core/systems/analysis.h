#pragma once

/// @file
/// Structural analysis of linear systems (controllability, observability, poles) and
/// assembly of the LQG output-feedback controller.

#include <Eigen/Dense>

#include "ampc/core/design/lqr.h"
#include "ampc/core/estimation/kalman.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {

/// Kalman controllability matrix @f$ [B\ AB\ \cdots\ A^{n-1}B] @f$, nx × (nx·nu).
/// @param A nx × nx. @param B nx × nu. @throws std::invalid_argument on size mismatch.
Eigen::MatrixXd ControllabilityMatrix(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

/// Observability matrix @f$ [C; CA; \cdots; CA^{n-1}] @f$, (nx·ny) × nx.
/// @param A nx × nx. @param C ny × nx. @throws std::invalid_argument on size mismatch.
Eigen::MatrixXd ObservabilityMatrix(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/// True when (A, B) is controllable by the PBH test: for every eigenvalue λ of A the
/// smallest singular value of @f$ [A - \lambda I\ \ B] @f$ exceeds
/// tol · ‖[A B̂]‖_F, where B̂ is B scaled to ‖B̂‖_F = ‖A‖_F (or 1 if A = 0), so the test
/// does not depend on the units of the inputs (a zero B counts as uncontrollable). The
/// PBH form avoids the ill-conditioned powers of A; eigenvalues of defective A are
/// computed to about √ε, so a nearly defective uncontrollable mode may be missed.
/// @param A nx × nx. @param B nx × nu. @param tol relative tolerance, > 0.
/// @throws std::invalid_argument on size mismatch.
bool IsControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                    double tol = 1e-9);

/// True when (A, C) is observable: PBH test on @f$ [A - \lambda I;\ C] @f$ with the same
/// relative tolerance as IsControllable. @param A nx × nx. @param C ny × nx.
/// @param tol relative tolerance, > 0.
/// @throws std::invalid_argument on size mismatch.
bool IsObservable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, double tol = 1e-9);

/// True when every mode of A that is not asymptotically stable (|λ| ≥ 1 − 1e-9 discrete,
/// Re λ ≥ −1e-9 (1 + |λ|) continuous) passes the PBH controllability test with tolerance
/// 1e-9.
/// @param A nx × nx. @param B nx × nu. @param discrete unit circle (true) or imaginary
/// axis.
/// @throws std::invalid_argument on size mismatch.
bool IsStabilizable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool discrete);

/// True when every mode of A that is not asymptotically stable is observable through C
/// (the dual of IsStabilizable). @param A nx × nx. @param C ny × nx.
/// @param discrete unit circle (true) or imaginary axis.
/// @throws std::invalid_argument on size mismatch.
bool IsDetectable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C, bool discrete);

/// True when every growing mode of A (|λ| > 1 + 1e-5 discrete, Re λ > 1e-5 (1 + |λ|)
/// continuous) is observable through C: IsDetectable without the modes on the stability
/// boundary (an integrator such as a position the output does not show).
/// @param A nx × nx. @param C ny × nx. @param discrete unit circle (true) or imaginary
/// axis. @throws std::invalid_argument on size mismatch.
bool GrowingModesObservable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                            bool discrete);

/// Eigenvalues of sys.A (continuous or discrete). @throws std::invalid_argument if
/// invalid.
Eigen::VectorXcd Poles(const StateSpace& sys);

/// The discrete LQG output-feedback controller (MATLAB lqg with the current estimator
/// x_{k|k}), as one StateSpace with input y (ny), output u (nu) and state x_{k|k-1}:
/// @f[ e = y - C\hat x - D u,\quad u = -K(\hat x + M e),\quad
///     \hat x^+ = A \hat x + B u + L e. @f]
/// Solving for u with @f$ W = (I - K M D)^{-1} @f$:
/// @f$ C_c = -W K (I - M C),\ D_c = -W K M @f$, @f$ A_c = A - L C + (B - L D) C_c @f$,
/// @f$ B_c = L + (B - L D) D_c @f$; the controller is u = C_c x_c + D_c y (signs built
/// in, connect with positive feedback). K must act on the plant state (nu × nx).
/// @param plant a discrete plant. @param lqr its state feedback (K nu × nx).
/// @param kalman its discrete Kalman gains (L, M nx × ny).
/// @throws std::invalid_argument when the plant is continuous, sizes disagree, or I − K M
/// D is singular.
StateSpace AssembleLqg(const StateSpace& plant, const LqrResult& lqr,
                       const KalmanGainResult& kalman);

}  // namespace ampc
