#include "ampc/identification/validation.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ampc {
namespace {

double FitPercent(const Eigen::VectorXd& y, const Eigen::VectorXd& yhat) {
  const double mean = y.mean();
  const double dev = (y.array() - mean).matrix().norm();
  const double err = (y - yhat).norm();
  return dev > 0.0 ? 100.0 * (1.0 - err / dev) : (err == 0.0 ? 100.0 : 0.0);
}

}  // namespace

ValidationResult ValidatePredictor(const StateSpace& sys, const Eigen::MatrixXd& K,
                                   const IoSegment& data,
                                   const ValidationSettings& settings) {
  sys.Validate();
  if (!sys.IsDiscrete()) {
    throw std::invalid_argument("ValidatePredictor: the model must be discrete");
  }
  if (settings.k_steps < 1 || settings.burn_in < 0 || settings.lags < 1) {
    throw std::invalid_argument(
        "ValidatePredictor: k_steps and lags must be >= 1, burn_in >= 0");
  }
  const Eigen::Index N = data.y.rows();
  const int nx = sys.nx(), ny = sys.ny();
  if (K.rows() != nx || K.cols() != ny || data.u.cols() != sys.nu() ||
      data.y.cols() != ny || data.u.rows() != N) {
    throw std::invalid_argument(
        "ValidatePredictor: K is " + SizeString(K) + ", u is " + SizeString(data.u) +
        ", y is " + SizeString(data.y) + " for a model with nx=" + std::to_string(nx) +
        ", nu=" + std::to_string(sys.nu()) + ", ny=" + std::to_string(ny));
  }
  const int first = settings.burn_in + settings.k_steps;
  if (N < first + 10) {
    throw std::invalid_argument("ValidatePredictor: " + std::to_string(N) +
                                " samples; at least " + std::to_string(first + 10) +
                                " are needed (burn-in + k + 10)");
  }
  ValidationResult r;
  r.k_steps = settings.k_steps;
  r.one_step.resize(N, ny);
  r.k_step = Eigen::MatrixXd::Constant(N, ny, std::numeric_limits<double>::quiet_NaN());
  // x_pred(t) = x̂_{t|t−1}, kept for the k-step predictions.
  std::vector<Eigen::VectorXd> x_pred(static_cast<std::size_t>(N));
  // x̂_0 = C⁺ (y_0 − D u_0): the measured part of the state from the first sample.
  Eigen::VectorXd x = sys.C.completeOrthogonalDecomposition().solve(
      data.y.row(0).transpose() - sys.D * data.u.row(0).transpose());
  for (Eigen::Index t = 0; t < N; ++t) {
    x_pred[static_cast<std::size_t>(t)] = x;
    const Eigen::VectorXd u = data.u.row(t).transpose();
    const Eigen::VectorXd yp = sys.C * x + sys.D * u;
    r.one_step.row(t) = yp.transpose();
    x = sys.A * x + sys.B * u + K * (data.y.row(t).transpose() - yp);
  }
  const int k = settings.k_steps;
  for (Eigen::Index t = k; t < N; ++t) {
    // x̂_{t−k+1|t−k}, then k − 1 open-loop steps.
    Eigen::VectorXd z = x_pred[static_cast<std::size_t>(t - k + 1)];
    for (Eigen::Index s = t - k + 1; s < t; ++s) {
      z = sys.A * z + sys.B * data.u.row(s).transpose();
    }
    r.k_step.row(t) = (sys.C * z + sys.D * data.u.row(t).transpose()).transpose();
  }
  const Eigen::Index M = N - first;
  r.samples = static_cast<int>(M);
  r.autocorrelation.resize(settings.lags, ny);
  for (int o = 0; o < ny; ++o) {
    const Eigen::VectorXd y = data.y.col(o).tail(M);
    const Eigen::VectorXd e = y - r.one_step.col(o).tail(M);
    OutputValidation v;
    v.one_step_fit = FitPercent(y, r.one_step.col(o).tail(M));
    v.k_step_fit = FitPercent(y, r.k_step.col(o).tail(M));
    v.residual_rms = std::sqrt(e.squaredNorm() / static_cast<double>(M));
    const Eigen::VectorXd ec = e.array() - e.mean();
    const double r0 = ec.squaredNorm();
    v.bound = 1.96 / std::sqrt(static_cast<double>(M));
    for (int lag = 1; lag <= settings.lags; ++lag) {
      const double c = r0 > 0.0 ? ec.head(M - lag).dot(ec.tail(M - lag)) / r0 : 0.0;
      r.autocorrelation(lag - 1, o) = c;
      v.max_autocorrelation = std::max(v.max_autocorrelation, std::abs(c));
      if (std::abs(c) > v.bound) ++v.lags_outside;
    }
    v.white = v.lags_outside <= 1 + static_cast<int>(0.05 * settings.lags);
    r.outputs.push_back(v);
  }
  return r;
}

}  // namespace ampc
