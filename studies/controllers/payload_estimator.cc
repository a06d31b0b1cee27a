#include "ampc/studies/controllers/payload_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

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
// Samples in a window before the nuisance part (t − t₀, 1) is determined.
constexpr int kMinWindowSamples = 3;

// Piecewise-linear value of the table column `y` over `x` at v (clamped to the ends),
// and the slope of the segment used.
double Interpolate(const std::vector<double>& x, const std::vector<double>& y, double v,
                   double* slope) {
  std::size_t i = 1;
  while (i + 1 < x.size() && v > x[i]) ++i;
  *slope = (y[i] - y[i - 1]) / (x[i] - x[i - 1]);
  return y[i - 1] + *slope * (std::clamp(v, x.front(), x.back()) - x[i - 1]);
}

}  // namespace

void PayloadEstimatorSettings::Validate() const {
  RequirePositiveField(ts, "ts");
  RequirePositiveField(base_mass, "base_mass");
  RequirePositiveField(wheel_radius, "wheel_radius");
  RequirePositiveField(memory, "memory");
  RequirePositiveField(prior_weight, "prior_weight");
  RequirePositiveField(jump_threshold, "jump_threshold");
  RequirePositiveField(max_std, "max_std");
  if (!(std::isfinite(sigma_x) && sigma_x >= 0.0)) {
    throw std::invalid_argument("PayloadEstimatorSettings.sigma_x: must be >= 0");
  }
  if (!(std::isfinite(sigma_theta) && sigma_theta >= 0.0)) {
    throw std::invalid_argument("PayloadEstimatorSettings.sigma_theta: must be >= 0");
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
  if (!angle.empty()) {
    if (angle.size() != rho.size()) {
      throw std::invalid_argument(
          "PayloadEstimatorSettings.angle: expected " + std::to_string(rho.size()) +
          " entries (one per rho) or none, got " + std::to_string(angle.size()));
    }
    const bool increasing = angle.back() > angle.front();
    for (std::size_t i = 0; i < angle.size(); ++i) {
      if (!std::isfinite(angle[i])) {
        throw std::invalid_argument("PayloadEstimatorSettings.angle: entry " +
                                    std::to_string(i) + " is not finite");
      }
      if (i > 0 && !(increasing ? angle[i] > angle[i - 1] : angle[i] < angle[i - 1])) {
        throw std::invalid_argument(
            "PayloadEstimatorSettings.angle: must be strictly monotone in rho");
      }
    }
  }
  if (jump_samples < 3 || jump_samples > kMaxJumpSamples) {
    throw std::invalid_argument(
        "PayloadEstimatorSettings.jump_samples: must lie in [3, " +
        std::to_string(kMaxJumpSamples) + "], got " + std::to_string(jump_samples));
  }
  if (!(std::isfinite(jump_model_std) && jump_model_std >= 0.0)) {
    throw std::invalid_argument("PayloadEstimatorSettings.jump_model_std: must be >= 0");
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
  FitLine(s_.rho, s_.mass, s_.initial_rho, &m0_, &dm_);
  FitLine(s_.rho, s_.moment, s_.initial_rho, &a0_, &da_);
  lambda_ = std::exp(-s_.ts / s_.memory);
  beta_increasing_ = s_.angle;
  rho_by_beta_ = s_.rho;
  if (!s_.angle.empty() && s_.angle.back() < s_.angle.front()) {
    std::reverse(beta_increasing_.begin(), beta_increasing_.end());
    std::reverse(rho_by_beta_.begin(), rho_by_beta_.end());
  }
  // White noise on x and sin θ (σ_θ·cos θ ≈ σ_θ near upright), the same sample in φ and
  // y.
  const double vx = s_.sigma_x * s_.sigma_x;
  const double vt = s_.sigma_theta * s_.sigma_theta;
  c_py_ = -(s_.base_mass + m0_) * dm_ * vx - a0_ * da_ * vt;
  c_pp_ = dm_ * dm_ * vx + da_ * da_ * vt;
  noise_y_ = (s_.base_mass + m0_) * (s_.base_mass + m0_) * vx + a0_ * a0_ * vt;
  Reset();
}

void PayloadEstimator::Reset() {
  started_ = false;
  windows_ = 0;
  theta_1_ = theta_2_ = 0.0;
  rho_hat_ = s_.initial_rho;
  jump_post_ = -1;
  jump_rho_ = jump_size_ = std::numeric_limits<double>::quiet_NaN();
  StartWindow();
  windows_ = 0;  // The first sample starts the first window.
}

void PayloadEstimator::StartWindow() {
  ++windows_;
  since_window_ = 0;
  f1_ = f2_ = t_ = 0.0;
  sum_pp_.setZero();
  sum_py_.setZero();
  weight_ = 0.0;
  center_ = s_.initial_rho;
  center_weight_ = s_.prior_weight;
  recent_count_ = recent_next_ = 0;
}

void PayloadEstimator::FitJump() {
  // Before the jump θ_j = a + b τ (the robot at a station: at rest or moving slowly);
  // after it θ_j = a + Δ + b' τ + c' τ² (the new lean accelerates it), τ = j / K from
  // the first sample after the jump: unknowns (a, b, Δ, b', c').
  const int k = s_.jump_samples;
  using Matrix5d = Eigen::Matrix<double, 5, 5>;
  using Vector5d = Eigen::Matrix<double, 5, 1>;
  Matrix5d normal = Matrix5d::Zero();
  Vector5d rhs = Vector5d::Zero();
  for (int j = 0; j < jump_pre_ + k; ++j) {
    const double tau = static_cast<double>(j - jump_pre_) / k;
    Vector5d row;
    if (j < jump_pre_) {
      row << 1.0, tau, 0.0, 0.0, 0.0;
    } else {
      row << 1.0, 0.0, 1.0, tau, tau * tau;
    }
    normal += row * row.transpose();
    rhs += row * jump_theta_[static_cast<std::size_t>(j)];
  }
  const Eigen::LDLT<Matrix5d> ldlt(normal);
  const Vector5d coef = ldlt.solve(rhs);
  const double var_size =
      s_.sigma_theta * s_.sigma_theta * ldlt.solve(Vector5d::Unit(2))(2);
  jump_size_ = coef(2);
  // ρ_new = β⁻¹(β(ρ̂_old) + Δ): interpolate ρ over β (monotone).
  double slope = 0.0;
  const double target =
      Interpolate(s_.rho, s_.angle, rho_before_jump_, &slope) + jump_size_;
  double inverse_slope = 0.0;
  jump_rho_ = Interpolate(beta_increasing_, rho_by_beta_, target, &inverse_slope);
  const double var_rho =
      var_size * inverse_slope * inverse_slope + s_.jump_model_std * s_.jump_model_std;
  center_ = jump_rho_;
  center_weight_ = noise_y_ / std::max(var_rho, 1e-18);
  rho_hat_ = jump_rho_;
}

double PayloadEstimator::Update(double x, double theta, double torque_before) {
  if (!started_) {
    started_ = true;
    StartWindow();
  } else if (since_window_ >= 2 &&
             std::abs(theta - (2.0 * theta_1_ - theta_2_)) > s_.jump_threshold) {
    // The mass distribution changed (the lean jumped, no motion does that in one
    // sample): the balance holds again only from here, with the new ρ.
    if (!s_.angle.empty()) {
      const int oldest = recent_count_ < s_.jump_samples ? 0 : recent_next_;
      for (int j = 0; j < recent_count_; ++j) {
        jump_theta_[static_cast<std::size_t>(j)] =
            recent_[static_cast<std::size_t>((oldest + j) % s_.jump_samples)];
      }
      jump_pre_ = recent_count_;
      jump_post_ = 0;
      rho_before_jump_ = rho_hat_;
    }
    StartWindow();
  } else {
    // The force held over the last interval: exact double integral of a step.
    const double force = torque_before / s_.wheel_radius;
    f2_ += f1_ * s_.ts + 0.5 * force * s_.ts * s_.ts;
    f1_ += force * s_.ts;
    t_ += s_.ts;
  }
  theta_2_ = since_window_ == 0 ? theta : theta_1_;
  theta_1_ = theta;
  ++since_window_;
  if (!s_.angle.empty()) {
    recent_[static_cast<std::size_t>(recent_next_)] = theta;
    recent_next_ = (recent_next_ + 1) % s_.jump_samples;
    recent_count_ = std::min(recent_count_ + 1, s_.jump_samples);
    if (jump_post_ >= 0) {
      jump_theta_[static_cast<std::size_t>(jump_pre_ + jump_post_)] = theta;
      if (++jump_post_ == s_.jump_samples) {
        jump_post_ = -1;
        FitJump();
      }
    }
  }

  const double sin_theta = std::sin(theta);
  const Eigen::Vector3d r(dm_ * x + da_ * sin_theta, t_, 1.0);
  const double y = f2_ - (s_.base_mass + m0_) * x - a0_ * sin_theta;
  sum_pp_ = lambda_ * sum_pp_ + r * r.transpose();
  sum_py_ = lambda_ * sum_py_ + r * y;
  weight_ = lambda_ * weight_ + 1.0;
  if (since_window_ < kMinWindowSamples) return rho_hat_;

  // Eliminate the nuisance coefficients of (t − t₀, 1): Schur complement on φ.
  const Eigen::Matrix2d nuisance = sum_pp_.bottomRightCorner<2, 2>();
  const double det = nuisance.determinant();
  if (!(det > 1e-12 * nuisance.squaredNorm())) return rho_hat_;
  const Eigen::Vector2d coupling = sum_pp_.block<2, 1>(1, 0);
  const Eigen::Vector2d g = nuisance.inverse() * coupling;
  const double information = sum_pp_(0, 0) - weight_ * c_pp_ - coupling.dot(g);
  const double correlation = sum_py_(0) - weight_ * c_py_ - g.dot(sum_py_.tail<2>());
  const double noise_sum = c_pp_ * std::sqrt(2.0 * weight_);
  if (information > kSignificance * noise_sum && information > 0.0 &&
      noise_y_ <= s_.max_std * s_.max_std * information) {
    // (w ρ_c + I ρ_ls) / (w + I), ρ_ls = ρ₀ + correlation / I.
    rho_hat_ = std::clamp(
        (center_weight_ * center_ + information * s_.initial_rho + correlation) /
            (center_weight_ + information),
        s_.rho.front(), s_.rho.back());
  }
  return rho_hat_;
}

}  // namespace ampc
