#pragma once

/// @file
/// core/estimation/: Kalman gains and recursive Kalman filters.
///
/// Kalman gains (steady-state, discrete and continuous) and recursive Kalman filters:
/// steady-state and time-varying (paper eq. 26).

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"

namespace ampc {

/// Steady-state Kalman gains and covariances (MATLAB kalman / Octave dlqe conventions).
struct KalmanGainResult {
  Eigen::MatrixXd
      L;  ///< nx × ny predictor gain: x_{k+1|k} = A x_{k|k-1} + B u_k + L e_k.
  Eigen::MatrixXd
      M;  ///< nx × ny innovation gain: x_{k|k} = x_{k|k-1} + M e_k (empty if continuous).
  Eigen::MatrixXd
      P;  ///< nx × nx a priori error covariance (steady covariance if continuous).
  Eigen::MatrixXd Z;  ///< nx × nx a posteriori error covariance (empty if continuous).
};

/// Steady-state discrete Kalman filter for @f$ x_{k+1} = A x_k + B u_k + G w_k @f$,
/// @f$ y_k = C x_k + D u_k + v_k @f$, @f$ E[w w^T] = Q_n,\ E[v v^T] = R_n,\ E[w v^T] =
/// N_n @f$: P solves the DARE @f$ P = A P A^T - (A P C^T + G N_n)(C P C^T + R_n)^{-1}(C P
/// A^T + N_n^T G^T)
/// + G Q_n G^T @f$, @f$ L = (A P C^T + G N_n)(C P C^T + R_n)^{-1} @f$,
/// @f$ M = P C^T (C P C^T + R_n)^{-1} @f$, @f$ Z = (I - M C) P @f$ (paper eq. 26 with a
/// constant model). With e_k = y_k − C x_{k|k-1} − D u_k.
/// @param A nx × nx. @param G nx × nw. @param C ny × nx. @param Qn nw × nw.
/// @param Rn ny × ny positive definite. @param Nn nw × ny or empty.
/// @throws std::invalid_argument on size mismatch or as SolveDare on the dual problem
/// (e.g. (A, C) not detectable).
KalmanGainResult Dlqe(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                      const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qn,
                      const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn = {});

/// Steady-state continuous Kalman–Bucy filter for @f$ \dot x = A x + B u + G w @f$,
/// @f$ y = C x + D u + v @f$: P solves @f$ A P + P A^T - (P C^T + G N_n) R_n^{-1}
/// (C P + N_n^T G^T) + G Q_n G^T = 0 @f$ and @f$ L = (P C^T + G N_n) R_n^{-1} @f$
/// (M and Z are left empty).
/// @param A nx × nx. @param G nx × nw. @param C ny × nx. @param Qn nw × nw.
/// @param Rn ny × ny positive definite. @param Nn nw × ny or empty.
/// @throws std::invalid_argument on size mismatch or as SolveCare on the dual problem.
KalmanGainResult Lqe(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                     const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qn,
                     const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn = {});

/// A recursive steady-state (static) Kalman filter with gains from Dlqe, in the
/// current-estimator form: Correct(y) then Predict(u) at each sample.
class SteadyStateKalmanFilter {
 public:
  /// Computes the gains for the discrete model and sets x_{0|-1} = x0 (zeros if empty).
  /// @param model a discrete model (nx, nu, ny). @param G nx × nw. @param Qn nw × nw.
  /// @param Rn ny × ny. @param Nn nw × ny or empty. @param x0 nx or empty.
  /// @throws std::invalid_argument when the model is continuous, sizes disagree, or as
  /// Dlqe.
  SteadyStateKalmanFilter(const StateSpace& model, const Eigen::MatrixXd& G,
                          const Eigen::MatrixXd& Qn, const Eigen::MatrixXd& Rn,
                          const Eigen::MatrixXd& Nn = {}, const Eigen::VectorXd& x0 = {});

  /// Measurement update @f$ e_k = y_k - C x_{k|k-1} - D u_k,\ x_{k|k} = x_{k|k-1} + M e_k
  /// @f$.
  /// @param y ny measurement. @param u_feedthrough the input u_k applied through D (nu),
  /// or empty for zero. @returns x_{k|k}.
  /// @throws std::invalid_argument on size mismatch.
  const Eigen::VectorXd& Correct(const Eigen::VectorXd& y,
                                 const Eigen::VectorXd& u_feedthrough = {});

  /// Time update @f$ x_{k+1|k} = A x_{k|k-1} + B u_k + L e_k @f$ with the innovation of
  /// the last Correct (zero if Correct was not called since the last Predict).
  /// @param u nu input. @throws std::invalid_argument on size mismatch.
  void Predict(const Eigen::VectorXd& u);

  const Eigen::VectorXd& x_filtered() const { return x_filtered_; }    ///< x_{k|k}.
  const Eigen::VectorXd& x_predicted() const { return x_predicted_; }  ///< x_{k|k-1}.
  /// Restarts from x_{0|-1} = x0 (nx). @throws std::invalid_argument on size mismatch.
  void Reset(const Eigen::VectorXd& x0);
  const KalmanGainResult& gains() const { return gains_; }  ///< The steady-state gains.
  const StateSpace& model() const { return model_; }        ///< The model filtered.

 private:
  StateSpace model_;
  KalmanGainResult gains_;
  Eigen::VectorXd x_predicted_;
  Eigen::VectorXd x_filtered_;
  Eigen::VectorXd innovation_;
};

/// The time-varying Kalman filter of paper eq. 26, whose model may change every step:
/// @f[ L_k = (A_k P_{k|k-1} C_k^T + N)(C_k P_{k|k-1} C_k^T + R)^{-1},\quad
///     M_k = P_{k|k-1} C_k^T (C_k P_{k|k-1} C_k^T + R)^{-1}, @f]
/// @f[ P_{k+1|k} = A_k P_{k|k-1} A_k^T - (A_k P_{k|k-1} C_k^T + N) L_k^T + Q. @f]
/// Correct/Predict do not allocate after the first step at fixed sizes.
class TimeVaryingKalmanFilter {
 public:
  /// @param Q nx × nx process covariance on the state. @param R ny × ny measurement
  /// covariance, positive definite. @param N nx × ny cross covariance or empty (zero).
  /// @param x0 nx initial x_{0|-1}. @param P0 nx × nx initial P_{0|-1}.
  /// @throws std::invalid_argument on size mismatch or R not positive definite.
  TimeVaryingKalmanFilter(const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                          const Eigen::MatrixXd& N, const Eigen::VectorXd& x0,
                          const Eigen::MatrixXd& P0);

  /// Computes L_k, M_k from the current model and P_{k|k-1}, then
  /// @f$ e_k = y_k - C_k x_{k|k-1} - D_k u_k,\ x_{k|k} = x_{k|k-1} + M_k e_k @f$.
  /// @param model the current discrete model (sizes fixed at nx, ny by Q, R).
  /// @param y ny measurement. @param u_feedthrough nu input through D, or empty (zero).
  /// @returns x_{k|k}. @throws std::invalid_argument on size mismatch or when the
  /// innovation covariance is not positive definite.
  const Eigen::VectorXd& Correct(const StateSpace& model, const Eigen::VectorXd& y,
                                 const Eigen::VectorXd& u_feedthrough = {});

  /// @f$ x_{k+1|k} = A_k x_{k|k-1} + B_k u_k + L_k e_k @f$ and P_{k+1|k} by eq. 26; if
  /// Correct was not called since the last Predict, L_k is computed here and e_k = 0.
  /// @param model the current discrete model. @param u nu input.
  /// @throws std::invalid_argument on size mismatch.
  void Predict(const StateSpace& model, const Eigen::VectorXd& u);

  const Eigen::VectorXd& x_filtered() const { return x_filtered_; }    ///< x_{k|k}.
  const Eigen::VectorXd& x_predicted() const { return x_predicted_; }  ///< x_{k|k-1}.
  const Eigen::MatrixXd& P() const { return P_; }  ///< A priori covariance P_{k|k-1}.
  const Eigen::MatrixXd& L() const { return L_; }  ///< Last predictor gain L_k (nx × ny).
  const Eigen::MatrixXd& M() const {
    return M_;
  }  ///< Last innovation gain M_k (nx × ny).
  /// Restarts from x_{0|-1} = x0 (nx), P_{0|-1} = P0 (nx × nx).
  /// @throws std::invalid_argument on size mismatch.
  void Reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0);

 private:
  void ComputeGains(const StateSpace& model);
  void CheckModel(const StateSpace& model) const;

  Eigen::MatrixXd Q_;
  Eigen::MatrixXd R_;
  Eigen::MatrixXd N_;
  Eigen::VectorXd x_predicted_;
  Eigen::VectorXd x_filtered_;
  Eigen::VectorXd innovation_;
  Eigen::MatrixXd P_;
  Eigen::MatrixXd L_;
  Eigen::MatrixXd M_;
  // Workspace, sized on the first step.
  Eigen::MatrixXd pct_;   // P Cᵀ, nx × ny.
  Eigen::MatrixXd apct_;  // A P Cᵀ + N, nx × ny.
  Eigen::MatrixXd s_;     // C P Cᵀ + R, ny × ny.
  Eigen::MatrixXd ap_;    // A P, nx × nx.
  Eigen::MatrixXd p_next_;
  Eigen::VectorXd x_next_;
  Eigen::LLT<Eigen::MatrixXd> s_llt_;
  bool gains_current_ = false;
};

}  // namespace ampc
