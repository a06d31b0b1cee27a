#pragma once

/// @file
/// Fitting one local linear model to data taken at a constant scheduling value, by
/// prediction-error minimization with Ceres (automatic differentiation).
///
/// Model structure, per output y (one MISO model per output column, stacked
/// block-diagonally for several outputs): the ARMAX model of order n with one sample of
/// input delay
/// @f[ y_k + \sum_{i=1}^n a_i y_{k-i} = \sum_{i=1}^n b_i^T u_{k-i} + e_k +
///     \sum_{i=1}^n c_i e_{k-i}, @f]
/// realized in observer canonical form with the innovation (Kalman predictor) gain K:
/// @f[ \hat x_{k+1} = A \hat x_k + B u_k + K e_k,\ \hat y_k = C \hat x_k,
///     \ e_k = y_k - \hat y_k, @f]
/// @f$ A = [-a \mid [I_{n-1}; 0]] @f$, @f$ B_{i,:} = b_i^T @f$, @f$ C = e_1^T @f$,
/// D = 0, @f$ K_i = c_i - a_i @f$.
///
/// Why a predictor: the robot is open-loop unstable, so the simulation (output) error
/// of a candidate model diverges over any window longer than a few time constants and
/// its cost is useless for optimization. The one-step prediction error feeds the
/// measured output back through K; the predictor matrix A − K C is stable near the
/// optimum even for unstable A (it is the steady-state Kalman filter of the model), so
/// the cost is well defined over long closed-loop records. The ARX least-squares fit
/// (K = −a, a finite-memory predictor, always stable) is the initial guess. The
/// initial predictor state of every segment is estimated too. The output-error form
/// (K = 0) is available for stable systems.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"

namespace ampc {

/// Which prediction error is minimized.
enum class PredictorForm {
  kInnovation,   ///< One-step prediction error with estimated K (ARMAX); the default.
  kArx,          ///< ARX predictor, K = −a tied (equation error, finite memory).
  kOutputError,  ///< Simulation error, K = 0 (only for stable models / short records).
};

/// "innovation", "arx" or "output_error".
const char* to_string(PredictorForm form);

/// Options of FitLocalModel.
struct FitSettings {
  int order = 2;  ///< Model order n per output, in [1, 20].
  PredictorForm form = PredictorForm::kInnovation;  ///< Cost minimized.
  int max_iterations = 200;                         ///< Ceres iteration limit, ≥ 1.
  double function_tolerance = 1e-12;   ///< Ceres relative cost decrease to stop, > 0.
  double parameter_tolerance = 1e-12;  ///< Ceres relative step size to stop, > 0.
  bool compute_covariance = true;      ///< Estimate parameter standard deviations.

  /// @throws std::invalid_argument naming the first field out of range.
  void Validate() const;
};

/// One segment of input/output data (consecutive samples, one scheduling value).
struct IoSegment {
  Eigen::MatrixXd u;  ///< N × nu inputs.
  Eigen::MatrixXd y;  ///< N × ny outputs.
};

/// The fit of one output's MISO model.
struct OutputFit {
  Eigen::VectorXd a;  ///< n denominator coefficients a_1…a_n.
  Eigen::MatrixXd b;  ///< n × nu numerator coefficients, row i = b_{i+1}^T.
  Eigen::VectorXd k;  ///< n innovation gains (K column of this output).
  /// Standard deviations of a, b, k from the Gauss–Newton covariance
  /// @f$ \hat\sigma^2 (J^T J)^{-1} @f$, @f$ \hat\sigma^2 = \|e\|^2/(N-p) @f$, with p
  /// the number of estimated parameters; empty when not available.
  Eigen::VectorXd a_std;
  Eigen::MatrixXd b_std;  ///< n × nu, or empty.
  Eigen::VectorXd k_std;  ///< n, or empty (also when K is not estimated).
  /// False when not asked for or when the Jacobian is rank deficient
  /// (σ_min/σ_max < 1e-7): e.g. an over-parameterized model, or K on noise-free data
  /// (then e ≡ 0 and K has no effect on the cost).
  bool covariance_available = false;
  std::vector<Eigen::VectorXd> x0;  ///< Estimated initial state, one per segment.
  double residual_rms = 0.0;        ///< RMS of the prediction errors e_k.
  /// Normalized fit of the one-step prediction, as MATLAB's compare(data, sys, 1):
  /// @f$ 100 (1 - \|y - \hat y\| / \|y - \bar y\|) @f$ in %.
  double fit_percent = 0.0;
  double initial_cost = 0.0;  ///< ½‖e‖² at the ARX initial guess.
  double final_cost = 0.0;    ///< ½‖e‖² at the solution.
  int iterations = 0;         ///< Ceres iterations (successful + unsuccessful steps).
  std::string termination;    ///< Ceres termination type ("CONVERGENCE", …).
  bool converged = false;     ///< Ceres reported convergence.
};

/// A fitted local model.
struct LocalModelFit {
  StateSpace model;   ///< Discrete model, nx = n·ny states, D = 0, ts as given.
  Eigen::MatrixXd K;  ///< nx × ny innovation gain (block diagonal over outputs).
  std::vector<OutputFit> outputs;  ///< One per output column.
  int samples = 0;                 ///< Total samples used, over all segments.
  int parameters = 0;              ///< Estimated parameters (incl. initial states).
};

/// Fits the model of the file comment to one or more segments taken at the same
/// scheduling value; each segment gets its own initial state.
/// @param segments at least one; all with the same nu, ny; each with at least
///        2·order + 1 samples; total samples more than the number of parameters.
/// @param ts sample time of the data, s (> 0), stored in the model.
/// @param settings model order, predictor form and solver options.
/// @throws std::invalid_argument on bad sizes, non-finite data or bad settings.
LocalModelFit FitLocalModel(const std::vector<IoSegment>& segments, double ts,
                            const FitSettings& settings = {});

/// The observer-canonical realization (A = [−a | [I; 0]], B = b, C = e₁ᵀ, D = 0) of one
/// output's coefficients (a: n, b: n × nu), as used by FitLocalModel.
/// @throws std::invalid_argument when n < 1 or b does not have n rows.
StateSpace ObserverCanonicalModel(const Eigen::VectorXd& a, const Eigen::MatrixXd& b,
                                  double ts);

/// One-step predictions ŷ (N × ny) of `sys` with innovation gain K (nx × ny) from
/// initial state x0 (nx) on one segment.
/// @throws std::invalid_argument on inconsistent sizes.
Eigen::MatrixXd PredictOneStep(const StateSpace& sys, const Eigen::MatrixXd& K,
                               const Eigen::VectorXd& x0, const IoSegment& data);

/// Impulse response (Markov parameters) C A^{i-1} B, i = 1…count, of a discrete model,
/// stacked as (count·ny) × nu; realization independent, for comparing models.
Eigen::MatrixXd MarkovParameters(const StateSpace& sys, int count);

/// Conversion of a ZOH-discretized model back to continuous time, through the
/// principal matrix logarithm @f[ \log \begin{bmatrix} A_d & B_d \\ 0 & I
/// \end{bmatrix} / T_s = \begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix}. @f]
struct ContinuousConversion {
  bool ok = false;     ///< The conversion exists and was verified.
  StateSpace model;    ///< Continuous model (ts = 0), same state coordinates; if ok.
  std::string reason;  ///< Why not, when !ok.
};

/// Converts a discrete model to continuous time (the inverse of DiscretizeZoh). It does
/// not exist when A_d has an eigenvalue on the closed negative real axis (including 0,
/// e.g. a pure delay); then ok is false with the reason. Verified by re-discretizing.
/// @throws std::invalid_argument when sys is continuous.
ContinuousConversion UndiscretizeZoh(const StateSpace& sys);

}  // namespace ampc
