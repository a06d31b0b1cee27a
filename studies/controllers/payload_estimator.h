#pragma once

/// @file
/// An estimator of the scheduling parameter ρ (mass of the last link with its payload)
/// from what a cascade measures: x, θ_cog and its own wheel torque. It rests on the
/// horizontal momentum balance of the whole robot, exact for every fidelity of the plant
/// (docs/plant.md; b_x = 0): the x-row of the Lagrangian equations says that the
/// generalized momentum M_e ẋ + m(ρ) ẋ_cog changes only by the wheel force τ_w/R, with
/// x_cog = x + l(ρ) sin θ_cog, m(ρ) = m_cog and l(ρ) = l_cog of the arm locked at its
/// posture carrying payload ρ − m_{n−1}. No inertia and no pendulum approximation enter
/// it. Integrated twice from the start of a window t₀ (the torque is held over each
/// sample, so the integrals are exact),
/// @f[ M_e x + m(\rho)\,x + m l(\rho) \sin\theta = F_2(t) + p_0 (t - t_0) + c_0,
///     \qquad F_2(t) = \int_{t_0}^{t}\!\int_{t_0}^{s} \tau_w/R, @f]
/// with the window's initial momentum p₀ and offset c₀ unknown. With m(ρ) ≈ m₀ + m'·Δρ
/// and m·l(ρ) ≈ a₀ + a'·Δρ (Δρ = ρ − ρ₀, the slopes of the table's least-squares line)
/// this is a linear regression on positions, not accelerations (no differentiation of
/// the noise):
/// @f[ y = F_2 - (M_e + m_0)\,x - a_0 \sin\theta = \Delta\rho\,\varphi - p_0 (t - t_0)
///     - c_0,\qquad \varphi = m' x + a' \sin\theta. @f]
/// The sensor noise enters φ as well as y, correlated through M_e (errors in variables:
/// plain least squares is biased). The estimator is a bias-compensated least squares
/// with exponential forgetting of time constant `memory` over the regressors (φ, t − t₀,
/// 1): the expected noise parts of Σφy and Σφ² per sample, c_φy = −(M_e + m₀) m' σ_x² −
/// a₀ a' σ_θ² and c_φφ = m'² σ_x² + a'² σ_θ², are subtracted, p₀ and c₀ are eliminated
/// (Schur complement), and
/// @f[ \hat{\Delta\rho} = \frac{\textstyle\sum \lambda^{k-j}\varphi_j y_j - N c_{\varphi
/// y}
///     - (\ldots)}{w_0 + \sum \lambda^{k-j}\varphi_j^2 - N c_{\varphi\varphi} - (\ldots)}
/// @f]
/// with N = Σλ^{k−j}. The estimate moves only while the information (the compensated,
/// eliminated Σφ²) stands three of its noise standard deviations, c_φφ·√(2N), above
/// zero and the estimate's standard deviation is at most `max_std`; otherwise ρ̂ holds
/// (no information: a robot at rest, or one whose centre of gravity stays put while
/// the wheels move under it, as after a pick-up). A measured θ_cog that
/// jumps (its deviation from the line through the two previous samples exceeds
/// `jump_threshold`: a change of the mass distribution, a pick-up, not motion) starts a
/// new window: the sums and integrals restart there, ρ̂ holds until the new window is
/// informative. The estimate is kept within the table's ends.
///
/// The jump itself measures the new payload when the table also holds the lean offset
/// β(ρ) of the locked arm's centre of gravity from the body (θ_cog = θ_body + β(ρ);
/// `angle`): the body does not turn in one sample, so the size Δ of the jump is
/// β(ρ_new) − β(ρ̂_old). Δ is fitted on `jump_samples` samples either side of the jump
/// (least squares: a line in time before it; the step Δ plus a quadratic after it), and
/// ρ_new = β⁻¹(β(ρ̂_old) + Δ) becomes the new window's centre, with the weight w =
/// σ_y²/σ_ρ² of its standard deviation σ_ρ (from the fit's σ_Δ through the table's slope,
/// plus `jump_model_std` for what the locked-arm table misses: the servoed arm's
/// deflection, ρ̂_old's own error). The regression then refines it:
/// ρ̂ = (w ρ_c + I ρ_ls)/(w + I) with I the window's information and ρ_ls its
/// least-squares estimate (the same formula with ρ_c = ρ₀ and w = `prior_weight` in the
/// first window and without `angle`).

#include <array>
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
  /// β(ρ): the offset of θ_cog from the body's angle at each entry of `rho`, rad,
  /// strictly monotone; empty: a jump carries no estimate (ρ̂ holds until the new window
  /// is informative).
  std::vector<double> angle;
  /// Samples on each side of a jump fitted for its size Δ, 3 … kMaxJumpSamples.
  int jump_samples = 8;
  /// Standard deviation added to the jump estimate's own, kg, ≥ 0 (see the file comment).
  double jump_model_std = 0.02;
  double initial_rho = 0.2;  ///< ρ₀: ρ̂ at the start, kg (within the table).
  double memory = 10.0;      ///< Forgetting time constant, s, > 0.
  /// Weight w₀ of the prior ρ̂ = ρ₀ in the denominator, (kg·m/kg)²·samples (units of
  /// φ²), > 0.
  double prior_weight = 1e-6;
  double sigma_x = 1e-4;      ///< Standard deviation of the x measurement, m, ≥ 0.
  double sigma_theta = 1e-3;  ///< Standard deviation of the θ_cog measurement, rad, ≥ 0.
  /// A sample of θ_cog further than this from the line through the two before is a jump
  /// of the mass distribution, rad, > 0 (the default is 6 standard deviations of that
  /// distance under σ_θ = 1e-3 rad alone, √6·σ_θ: a false jump every ~10⁹ samples).
  double jump_threshold = 0.015;
  /// ρ̂ moves only while its standard deviation, σ_y/√(information) with σ_y² = (M_e +
  /// m₀)²σ_x² + a₀²σ_θ² the noise of y, is at most this, kg, > 0.
  double max_std = 0.05;

  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Largest PayloadEstimatorSettings::jump_samples.
inline constexpr int kMaxJumpSamples = 32;

/// The payload estimator of payload_estimator.h: state (integrals, sums, ρ̂) lives here;
/// Reset returns to the start. Does not allocate.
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
  /// Windows started so far (1 after the first sample, +1 for each detected jump).
  int windows() const { return windows_; }
  /// The last jump's estimate of ρ (NaN before the first fitted jump), kg.
  double jump_rho() const { return jump_rho_; }
  /// The last jump's fitted size Δ of the lean step (NaN before the first), rad.
  double jump_size() const { return jump_size_; }

  void Reset();  ///< Back to the initial estimate, integrals and sums cleared.

 private:
  void StartWindow();
  void FitJump();  // Δ from the samples either side of the jump; the window's centre.

  PayloadEstimatorSettings s_;
  double m0_ = 0.0, dm_ = 0.0, a0_ = 0.0, da_ = 0.0;  // the table's lines at ρ₀
  double c_py_ = 0.0, c_pp_ = 0.0;
  double noise_y_ = 0.0;  // σ_y², the noise variance of y per sample
  double lambda_ = 1.0;
  std::vector<double> beta_increasing_, rho_by_beta_;  // the table by increasing β
  // State.
  bool started_ = false;
  int windows_ = 0;
  int since_window_ = 0;                  // samples in the current window
  double theta_1_ = 0.0, theta_2_ = 0.0;  // measured θ at k−1, k−2
  double f1_ = 0.0, f2_ = 0.0;  // ∫ τ/R and ∫∫ τ/R since the window's start
  double t_ = 0.0;              // t − t₀
  Eigen::Matrix3d sum_pp_;      // Σ λ^{k−j} r_j r_jᵀ, r = (φ, t − t₀, 1)
  Eigen::Vector3d sum_py_;      // Σ λ^{k−j} r_j y_j
  double weight_ = 0.0;         // N = Σ λ^{k−j}
  double rho_hat_ = 0.0;
  double center_ = 0.0;         // ρ_c, the window's prior centre
  double center_weight_ = 0.0;  // w, its weight
  // The jump fit: θ of the last jump_samples samples (ring), then of those after a jump.
  std::array<double, kMaxJumpSamples> recent_{};
  int recent_count_ = 0;  // samples in recent_ (≤ jump_samples), oldest at recent_next_
  int recent_next_ = 0;
  std::array<double, 2 * kMaxJumpSamples> jump_theta_{};
  int jump_pre_ = 0;    // samples before the jump in jump_theta_
  int jump_post_ = -1;  // samples after it collected so far; −1: no fit pending
  double rho_before_jump_ = 0.0;
  double jump_rho_ = 0.0, jump_size_ = 0.0;
};

}  // namespace ampc
