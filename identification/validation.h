#pragma once

/// @file
/// Validation of an identified predictor on held-out data: the one-step and k-step
/// prediction fits and a whiteness test of the one-step residuals.
///
/// The predictor @f$ \hat x_{t+1} = A \hat x_t + B u_t + K (y_t - C \hat x_t) @f$ starts
/// at @f$ \hat x_0 = C^+ (y_0 - D u_0) @f$ (the measured part of the state) and the
/// first `burn_in` samples are not scored (A − KC stable forgets the rest of the
/// unknown initial state). The k-step prediction ŷ(t | t−k) runs the
/// predictor to t−k and the model open loop, with the measured inputs, for k steps.
/// Fit: @f$ 100 (1 - \|y - \hat y\| / \|y - \bar y\|) @f$ % (NRMSE fit, as MATLAB's
/// compare). Whiteness: the normalized autocorrelation
/// @f$ r_\tau = \sum_t e_t e_{t+\tau} / \sum_t e_t^2 @f$ at lags 1…L lies within
/// @f$ \pm 1.96/\sqrt{N} @f$ for white residuals; the test passes when at most 5 % of the
/// lags fall outside (plus one lag, for short L).

#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"
#include "ampc/identification/fit_local_model.h"

namespace ampc {

/// Options of ValidatePredictor.
struct ValidationSettings {
  int k_steps = 20;   ///< Horizon of the k-step prediction, samples, ≥ 1.
  int burn_in = 100;  ///< Samples not scored at the start, ≥ 0.
  int lags = 25;      ///< Autocorrelation lags of the whiteness test, ≥ 1.
};

/// The validation figures of one output.
struct OutputValidation {
  double one_step_fit = 0.0;         ///< %, 100 is perfect.
  double k_step_fit = 0.0;           ///< %.
  double residual_rms = 0.0;         ///< RMS of the one-step residuals.
  double max_autocorrelation = 0.0;  ///< max |r_τ| over the lags.
  double bound = 0.0;                ///< 1.96/√N.
  int lags_outside = 0;              ///< Lags with |r_τ| > bound.
  bool white = false;                ///< The test passed.
};

/// The validation of a predictor on one data set, with the series for a figure.
struct ValidationResult {
  std::vector<OutputValidation> outputs;  ///< One per output.
  int samples = 0;                        ///< Samples scored.
  int k_steps = 0;                        ///< As used.
  Eigen::MatrixXd one_step;               ///< N × ny one-step predictions (all samples).
  Eigen::MatrixXd k_step;           ///< N × ny k-step predictions (NaN for the first k).
  Eigen::MatrixXd autocorrelation;  ///< lags × ny, r_1…r_L.
};

/// Scores the predictor (sys discrete, K nx × ny) on `data`.
/// @throws std::invalid_argument on inconsistent sizes, bad settings, or fewer than
///         burn_in + k_steps + 10 samples.
ValidationResult ValidatePredictor(const StateSpace& sys, const Eigen::MatrixXd& K,
                                   const IoSegment& data,
                                   const ValidationSettings& settings = {});

}  // namespace ampc
