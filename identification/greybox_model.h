#pragma once

/// @file
/// Grey-box identification of the robot's virtual pendulum (docs/plant.md, "Virtual
/// pendulum equations", with the arm as a rigid body of inertia I_cog about its centre of
/// gravity) from closed-loop data, by the prediction-error method.
///
/// Linearized at upright (θ = θ_cog, small), with the physical parameters
/// @f$ M_t = M_e + m_{cog} @f$ (total translating mass, kg), @f$ p = m_{cog} l_{cog} @f$
/// (kg·m), @f$ J = I_{cog} + m_{cog} l_{cog}^2 @f$ (inertia about the wheel axis,
/// kg·m²) and the wheel friction b_x (N·s/m):
/// @f[ \begin{bmatrix} M_t & p \\ p & J \end{bmatrix}
///     \begin{bmatrix} \ddot x \\ \ddot\theta \end{bmatrix} =
///     \begin{bmatrix} \tau/R - b_x \dot x \\ p g \theta \end{bmatrix}, @f]
/// states (x, θ, ẋ, θ̇), input τ (N·m), outputs (x, θ). M_e and m_cog enter only as
/// their sum M_t, so the parameters fitted are (log M_t, log p, log J, b_x). R and g are
/// known. The identifiable combinations reported are the equivalent pendulum length
/// @f$ L = J / p = (I_{cog} + m l^2)/(m l) @f$, the coupling @f$ c = p / M_t @f$ and the
/// unstable pole @f$ \lambda = \sqrt{g / (L - c)} @f$ (b_x = 0).
///
/// The model is discretized inside the Ceres residual (zero-order hold, the matrix
/// exponential of the augmented matrix by scaling and squaring of a Taylor series, so
/// automatic differentiation goes through it), and the one-step prediction errors of
/// the innovation-form predictor @f$ \hat x_{k+1} = A_d \hat x_k + B_d u_k + K e_k @f$
/// are minimized over the parameters, K (nx × ny, started at the steady-state Kalman
/// gain of the initial model) and each segment's initial state. Each output's errors are
/// weighted by the inverse of its residual RMS (a first pass with unit weights gives
/// them). Confidence intervals come from ceres::Covariance of the physical parameters
/// (conditional on K and the initial states, held fixed for it), scaled by the residual
/// variance, carried to the combinations by the delta method.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/lpv_file.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/identification/fit_local_model.h"
#include "ampc/identification/lpv_identification.h"

namespace ampc {

/// The physical parameters of the linearized virtual pendulum.
struct PendulumParameters {
  double total_mass = 20.0;    ///< M_t = M_e + m_cog, kg, > 0.
  double mass_length = 0.5;    ///< p = m_cog l_cog, kg·m, > 0.
  double inertia = 0.2;        ///< J = I_cog + m_cog l_cog², kg·m², > p²/M_t.
  double friction = 0.0;       ///< b_x, N·s/m.
  double wheel_radius = 0.15;  ///< R, m (known).
  double gravity = 9.81;       ///< g, m/s² (known).
};

/// The continuous model of the file comment: states (x, θ, ẋ, θ̇), input τ, outputs
/// (x, θ). @throws std::invalid_argument when M_t J − p² ≤ 0 or a value is not finite.
StateSpace PendulumModel(const PendulumParameters& p);

/// Options of FitGreyBoxModel.
struct GreyBoxSettings {
  PendulumParameters initial;  ///< Initial guess (and the known R, g).
  bool fit_friction = true;    ///< Estimate b_x (else held at initial.friction).
  int max_iterations = 100;    ///< Ceres iterations per pass, ≥ 1.
  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// An identifiable combination with its standard deviation and 95 % interval.
struct EstimatedQuantity {
  std::string name;    ///< e.g. "equivalent_length".
  std::string unit;    ///< e.g. "m".
  double value = 0.0;  ///< The estimate, in `unit`.
  double std = 0.0;    ///< Standard deviation (NaN when the covariance is unavailable).
  double low = 0.0;    ///< value − 1.96 std.
  double high = 0.0;   ///< value + 1.96 std.
};

/// The result of FitGreyBoxModel.
struct GreyBoxFit {
  PendulumParameters parameters;  ///< The estimate.
  StateSpace continuous;          ///< PendulumModel(parameters).
  StateSpace discrete;            ///< Its ZOH discretization at ts.
  Eigen::MatrixXd K;              ///< 4 × 2 innovation gain.
  /// The estimated K gave an unstable predictor (A − KC); K is then the steady-state
  /// Kalman gain of the identified model with the residual variances as noise.
  bool kalman_gain_replaced = false;
  /// equivalent_length (m), coupling (m), unstable_pole (rad/s), and the parameters
  /// total_mass, mass_length, inertia, friction.
  std::vector<EstimatedQuantity> quantities;
  bool covariance_available = false;  ///< The Jacobian had full rank.
  std::vector<Eigen::VectorXd> x0;    ///< Estimated initial state per segment.
  Eigen::Vector2d residual_rms = Eigen::Vector2d::Zero();  ///< Per output.
  Eigen::Vector2d fit_percent = Eigen::Vector2d::Zero();   ///< One-step fit per output.
  int samples = 0;                                         ///< Total samples used.
  int iterations = 0;       ///< Ceres iterations (both passes).
  std::string termination;  ///< Of the last pass.
  bool converged = false;   ///< The last pass converged.

  /// The quantity named `name`. @throws std::out_of_range when absent.
  const EstimatedQuantity& Quantity(const std::string& name) const;
};

/// Fits the grey-box model to segments of one scheduling value, u = τ (N × 1), y = (x, θ)
/// (N × 2).
/// @throws std::invalid_argument on bad sizes (a segment shorter than 20 samples),
///         non-finite data or bad settings.
GreyBoxFit FitGreyBoxModel(const std::vector<IoSegment>& segments, double ts,
                           const GreyBoxSettings& settings = {});

/// One grid point of a grey-box LPV model.
struct GreyBoxPoint {
  double rho = 0.0;  ///< Scheduling value, kg.
  GreyBoxFit fit;    ///< The fit on the segments at this ρ.
  int segments = 0;  ///< Segments fitted.
};

/// The grey-box LPV model of a log: one fit per distinct ρ.
struct GreyBoxLpvResult {
  std::vector<GreyBoxPoint> points;       ///< Increasing ρ.
  std::vector<ScheduleSegment> segments;  ///< The split of the log.
};

/// Fits the grey-box model at every ρ of the log with segments of at least
/// `min_samples` samples (the log's inputs: τ; outputs: position, lean angle).
/// @throws InputError(log.file, …) when the log has not one input and two outputs, or
///         no segment is long enough; std::invalid_argument for bad settings.
GreyBoxLpvResult IdentifyGreyBoxLpv(const LogData& log, const GreyBoxSettings& settings,
                                    double tolerance = 1e-6, int min_samples = 50);

/// The LPV model file of a grey-box identification: per point the continuous and the
/// discrete model, K, zero operating point, and the fit figures (the physical
/// parameters and combinations with their standard deviations, "NAME" and
/// "NAME.std"; per output "NAME.fit_percent", "NAME.residual_rms"; "samples").
LpvFile GreyBoxLpvFile(const GreyBoxLpvResult& result, const LogData& log);

}  // namespace ampc
