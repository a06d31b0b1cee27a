#include "ampc/studies/controllers/payload_estimator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {

namespace {

void RequirePositiveField(double v, const char* field) {
  if (!(std::isfinite(v) && v > 0.0)) {
    throw std::invalid_argument(std::string("PayloadEstimatorSettings.") + field +
                                ": must be a finite number > 0, got " +
                                std::to_string(v));
  }
}

// Least-squares line through the points (x_i, y_i): slope, and its value at x0.
void FitLine(const std::vector<double>& x, const std::vector<double>& y, double x0,
             double* value, double* slope) {
  double mx = 0.0, my = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= static_cast<double>(x.size());
  my /= static_cast<double>(x.size());
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (y[i] - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  *slope = sxy / sxx;
  *value = my + *slope * (x0 - mx);
}

// How many standard deviations of its noise the compensated Σφ² must reach before the
// ratio is taken as an estimate.
constexpr double kSignificance = 3.0;

}  // namespace

void PayloadEstimatorSettings::Validate() const {
  RequirePositiveField(ts, "ts");
  RequirePositiveField(base_mass, "base_mass");
  RequirePositiveField(wheel_radius, "wheel_radius");
  RequirePositiveField(bandwidth, "bandwidth");
  RequirePositiveField(memory, "memory");
  RequirePositiveField(prior_weight, "prior_weight");
  RequirePositiveField(jump_threshold, "jump_threshold");
  if (!(std::isfinite(sigma_x) && sigma_x >= 0.0)) {
    throw std::invalid_argument("PayloadEstimatorSettings.sigma_x: must be >= 0");
  }
  if (!(std::isfinite(sigma_theta) && sigma_theta >= 0.0)) {
    throw std::invalid_argument("PayloadEstimatorSettings.sigma_theta: must be >= 0");
  }
  if (!(bandwidth * ts < std::numbers::pi)) {
    throw std::invalid_argument(
        "PayloadEstimatorSettings.bandwidth: must be below the Nyquist frequency pi/ts");
  }
  if (rho.size() < 2) {
    throw std::invalid_argument("PayloadEstimatorSettings.rho: needs at least 2 entries");
  }
  if (mass.size() != rho.size() || moment.size() != rho.size()) {
    throw std::invalid_argument(
        "PayloadEstimatorSettings.mass/moment: expected " + std::to_string(rho.size()) +
        " entries (one per rho), got " + std::to_string(mass.size()) + " and " +
        std::to_string(moment.size()));
  }
  for (std::size_t i = 0; i < rho.size(); ++i) {
    if (!std::isfinite(rho[i]) || !std::isfinite(mass[i]) || !std::isfinite(moment[i])) {
      throw std::invalid_argument("PayloadEstimatorSettings: table entry " +
                                  std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(rho[i] > rho[i - 1])) {
      throw std::invalid_argument("PayloadEstimatorSettings.rho: must be increasing");
    }
  }
  if (!(initial_rho >= rho.front() && initial_rho <= rho.back())) {
    throw std::invalid_argument(
        "PayloadEstimatorSettings.initial_rho: must lie within the table [" +
        std::to_string(rho.front()) + ", " + std::to_string(rho.back()) + "]");
  }
}

PayloadEstimator::PayloadEstimator(const PayloadEstimatorSettings& settings)
    : s_(settings) {
  s_.Validate();
  const double w = s_.bandwidth;
  Eigen::MatrixXd a(2, 2), b(2, 1), c(1, 2);
  a << 0.0, 1.0, -w * w, -2.0 * w;
  b << 0.0, w * w;
  c << 1.0, 0.0;
  const StateSpace d = DiscretizeZoh(MakeStateSpace(a, b, c), s_.ts);
  phi_ = d.A;
  gamma_ = d.B.col(0);
  FitLine(s_.rho, s_.mass, s_.initial_rho, &m0_, &dm_);
  FitLine(s_.rho, s_.moment, s_.initial_rho, &a0_, &da_);
  lambda_ = std::exp(-s_.ts / s_.memory);
  // Σ h² of the impulse response from a measured position to its s²H output (the same
  // for x and sin θ), over 60 time constants of the filter.
  const int length = static_cast<int>(std::ceil(60.0 / (w * s_.ts))) + 2;
  Eigen::Vector2d z = Eigen::Vector2d::Zero();
  double energy = 0.0, previous = 0.0;
  for (int k = 0; k < length; ++k) {
    const double u = k == 0 ? 1.0 : 0.0;
    if (k > 0) Advance(&z, 0.5 * (previous + u));
    const double h = Acceleration(z, u);
    energy += h * h;
    previous = u;
  }
  const double vx = s_.sigma_x * s_.sigma_x * energy;
  const double vt = s_.sigma_theta * s_.sigma_theta * energy;
  c_py_ = -(s_.base_mass + m0_) * dm_ * vx - a0_ * da_ * vt;
  c_pp_ = dm_ * dm_ * vx + da_ * da_ * vt;
  Reset();
}

void PayloadEstimator::Reset() {
  force_.setZero();
  position_.setZero();
  lean_.setZero();
  started_ = false;
  samples_ = 0;
  last_x_ = theta_1_ = theta_2_ = jump_offset_ = 0.0;
  s_py_ = 0.0;
  s_pp_ = 0.0;
  rho_hat_ = s_.initial_rho;
}

void PayloadEstimator::Advance(Eigen::Vector2d* z, double u) const {
  *z = phi_ * *z + gamma_ * u;
}

double PayloadEstimator::Acceleration(const Eigen::Vector2d& z, double u) const {
  const double w = s_.bandwidth;
  return w * w * (u - z(0)) - 2.0 * w * z(1);
}

double PayloadEstimator::Update(double x, double theta_measured, double torque_before) {
  // The jump-free lean: a sample off the line through the two before by more than the
  // threshold is a step of the mass distribution, taken out.
  double theta = theta_measured - jump_offset_;
  if (samples_ >= 2) {
    const double predicted = 2.0 * theta_1_ - theta_2_;
    if (std::abs(theta - predicted) > s_.jump_threshold) {
      jump_offset_ += theta - predicted;
      theta = predicted;
    }
  }
  const double sin_theta = std::sin(theta);
  const double last_sin = std::sin(theta_1_);
  theta_2_ = theta_1_;
  theta_1_ = theta;
  ++samples_;
  if (!started_) {
    // At rest on the first measurement: the filters' outputs equal their inputs.
    position_ << x, 0.0;
    lean_ << sin_theta, 0.0;
    force_.setZero();
    last_x_ = x;
    theta_2_ = theta;
    started_ = true;
    return rho_hat_;
  }
  // The positions are taken as linear between samples (their mean held over the
  // interval: no half-sample lag against the torque, which is held exactly).
  Advance(&force_, torque_before / s_.wheel_radius);
  Advance(&position_, 0.5 * (last_x_ + x));
  Advance(&lean_, 0.5 * (last_sin + sin_theta));
  last_x_ = x;
  const double ax = Acceleration(position_, x);
  const double as = Acceleration(lean_, sin_theta);
  const double y = force_(0) - (s_.base_mass + m0_) * ax - a0_ * as;
  const double regressor = dm_ * ax + da_ * as;
  s_py_ = lambda_ * s_py_ + (regressor * y - c_py_);
  s_pp_ = lambda_ * s_pp_ + (regressor * regressor - c_pp_);
  // The compensated Σφ² is the signal's power only where it stands out of its own noise:
  // the sum of N_eff samples of φ_n² − c_φφ, correlated over n_c = 1/(ω ts) samples,
  // has a standard deviation of about c_φφ·√(2 N_eff n_c).
  const double effective = std::min(static_cast<double>(samples_), 1.0 / (1.0 - lambda_));
  const double noise_sum = c_pp_ * std::sqrt(2.0 * effective / (s_.bandwidth * s_.ts));
  const double denominator = s_.prior_weight + s_pp_;
  if (s_pp_ > kSignificance * noise_sum) {  // signal well above the noise: an estimate
    rho_hat_ =
        std::clamp(s_.initial_rho + s_py_ / denominator, s_.rho.front(), s_.rho.back());
  }
  return rho_hat_;
}

}  // namespace ampc
