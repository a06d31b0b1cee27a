#pragma once

/// @file
/// An estimator of the scheduling parameter ρ (mass of the last link with its payload)
/// from what a cascade measures: x, θ_cog and its own wheel torque. It rests on the
/// horizontal momentum balance of the whole robot, exact for every fidelity of the plant
/// (plant.md; b_x = 0): the x-row of the Lagrangian equations is
/// @f[ \tau_w / R = M_e \ddot x + m(\rho)\,\ddot x_{cog},\qquad
///     x_{cog} = x + l(\rho)\sin\theta_{cog}, @f]
/// with m(ρ) = m_cog and l(ρ) = l_cog of the arm locked at its posture carrying payload
/// ρ − m_{n−1}. No inertia and no pendulum approximation enter it. Both sides go through
/// the same second-order low-pass H(s) = ω²/(s + ω)², so the accelerations are s²H
/// applied to measured positions. With m(ρ) ≈ m₀ + m'·Δρ and m·l(ρ) ≈ a₀ + a'·Δρ
/// (Δρ = ρ − ρ₀, the slopes of the table's least-squares line) this is a regression
/// @f[ y = H[\tau_w/R] - (M_e + m_0)\,s^2H[x] - a_0\,s^2H[\sin\theta] = \Delta\rho\,
///     \varphi,\qquad \varphi = m'\,s^2H[x] + a'\,s^2H[\sin\theta]. @f]
/// The sensor noise enters φ as well as y, with a strong correlation through M_e (an
/// errors-in-variables problem: plain least squares is biased towards ρ₀ − M_e/m' ·
/// …, and an EKF on it does no better). The estimator is therefore a bias-compensated
/// recursive least squares (BCLS) with exponential forgetting of time constant
/// `memory`: the expected noise parts of Σφy and Σφ², known from σ_x, σ_θ and the
/// filter's impulse response, are subtracted at every sample,
/// @f[ \hat{\Delta\rho} = \frac{\sum \lambda^{k-j}(\varphi_j y_j - c_{\varphi y})}
///     {w_0 + \sum \lambda^{k-j}(\varphi_j^2 - c_{\varphi\varphi})}. @f]
/// The estimate moves only while the compensated Σφ² stands three of its noise standard
/// deviations above zero (no information otherwise: the ratio of two noise sums).
/// A measured θ_cog that jumps (a change of the mass distribution, not motion: its
/// deviation from the line through the two previous samples exceeds `jump_threshold`)
/// is removed from the lean signal before filtering. The estimate is kept within the
/// table's ends.

#include <vector>

#include <Eigen/Core>

namespace ampc {

/// Settings of PayloadEstimator.
struct PayloadEstimatorSettings {
  double ts = 0.01;            ///< Sample time, s, > 0.
  double base_mass = 19.0;     ///< M_e = M + J_w/R², kg, > 0.
  double wheel_radius = 0.15;  ///< R, m, > 0.
  /// Table of ρ (kg, increasing, at least two entries) and, at each, m(ρ) = m_cog (kg)
  /// and m(ρ)·l(ρ) = m_cog·l_cog (kg·m); the regression uses their least-squares lines
  /// through ρ₀ = initial_rho, and the estimate is kept within the table's ends.
  std::vector<double> rho;
  std::vector<double> mass;    ///< m(ρ) at each entry of `rho`, kg.
  std::vector<double> moment;  ///< m(ρ)·l(ρ) at each entry of `rho`, kg·m.
  double initial_rho = 0.2;    ///< ρ₀: ρ̂ at the start, kg (within the table).
  double bandwidth = 0.5;      ///< ω of H(s), rad/s, > 0 and < π/ts.
  double memory = 10.0;        ///< Forgetting time constant, s, > 0.
  /// Weight w₀ of the prior ρ̂ = ρ₀ in the denominator, (m/s²)²·samples, > 0.
  double prior_weight = 1e-3;
  double sigma_x = 1e-4;      ///< Standard deviation of the x measurement, m, ≥ 0.
  double sigma_theta = 1e-3;  ///< Standard deviation of the θ_cog measurement, rad, ≥ 0.
  /// A sample of θ_cog further than this from the line through the two before is a jump
  /// of the mass distribution, rad, > 0.
  double jump_threshold = 0.01;

  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// The payload estimator of payload_estimator.h: state (filters, sums, ρ̂) lives here;
/// Reset returns to the start. Does not allocate after construction.
class PayloadEstimator {
 public:
  /// @throws std::invalid_argument as PayloadEstimatorSettings::Validate.
  explicit PayloadEstimator(const PayloadEstimatorSettings& settings);

  /// One sample: the measured x (m) and θ_cog (rad) at t_k and the wheel torque (N·m)
  /// held over [t_{k−1}, t_k) (ignored at the first sample after Reset). Returns ρ̂(t_k).
  double Update(double x, double theta, double torque_before);

  double rho_hat() const { return rho_hat_; }  ///< Current estimate, kg.

  /// Expected noise parts of φy and φ² per sample (c_φy, c_φφ).
  double noise_cross() const { return c_py_; }
  double noise_power() const { return c_pp_; }  ///< c_φφ.

  void Reset();  ///< Back to the initial estimate, filters and sums cleared.

 private:
  void Advance(Eigen::Vector2d* z, double u) const;
  double Acceleration(const Eigen::Vector2d& z, double u) const;  // s²H at the sample

  PayloadEstimatorSettings s_;
  Eigen::Matrix2d phi_;
  Eigen::Vector2d gamma_;
  double m0_ = 0.0, dm_ = 0.0, a0_ = 0.0, da_ = 0.0;  // the table's lines at ρ₀
  double c_py_ = 0.0, c_pp_ = 0.0;
  double lambda_ = 1.0;
  // State.
  Eigen::Vector2d force_, position_, lean_;
  bool started_ = false;
  int samples_ = 0;
  double last_x_ = 0.0;
  double theta_1_ = 0.0, theta_2_ = 0.0;  // jump-free θ at k−1, k−2
  double jump_offset_ = 0.0;
  double s_py_ = 0.0, s_pp_ = 0.0;
  double rho_hat_ = 0.0;
};

}  // namespace ampc
