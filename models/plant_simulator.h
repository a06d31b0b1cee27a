#pragma once

/// @file
/// The plant as a sampled system (docs/plant.md, "Sensors" and "Simulation"): one control
/// sample at a time under a zero-order-held wheel torque, saturated at ±τ_max, with
/// integration steps split exactly at payload events, seeded sensor noise on x and
/// θ_cog, and the "fallen" detection. A controller plugs in between samples: read
/// Measure(), compute a torque, call Step(torque). Reference steps and new torques
/// take effect at sample instants, which are always integration boundaries; payload
/// changes may fall inside a sample and split it.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "ampc/common/held_schedule.h"
#include "ampc/models/integrators.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/robot_models.h"

namespace ampc {

/// The plant integrator.
enum class IntegratorKind {
  kRk4,   ///< Fixed-step classical Runge–Kutta (the default, at dt = 1 ms).
  kRk45,  ///< Adaptive Dormand–Prince 5(4) (reference runs and tests).
};

/// "rk4" or "rk45".
const char* ToString(IntegratorKind kind);

/// Parses "rk4" or "rk45". @throws std::invalid_argument for any other name.
IntegratorKind ParseIntegratorKind(const std::string& name);

/// Additive white Gaussian sensor noise from one seeded stream. Each Measure() draws two
/// 64-bit words a, b (in that order) from std::mt19937_64(seed) and applies Box–Muller:
/// u₁ = ((a ≫ 11) + 1)·2⁻⁵³ ∈ (0, 1], u₂ = (b ≫ 11)·2⁻⁵³, r = √(−2 ln u₁),
/// n_x = σ_x r cos 2πu₂, n_θ = σ_θ r sin 2πu₂. mt19937_64 is fixed by the C++ standard,
/// so the same seed gives the same numbers on every platform and library.
struct SensorNoise {
  std::uint64_t seed = 1;     ///< Seed of the stream.
  double sigma_x = 1e-4;      ///< σ_x, m, ≥ 0.
  double sigma_theta = 1e-3;  ///< σ_θ, rad, ≥ 0.
  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;

  bool operator==(const SensorNoise&) const = default;  ///< Field by field.
};

/// How the plant is simulated.
struct SimulatorSettings {
  PlantFidelity plant = PlantFidelity::kFull;        ///< Which fidelity to integrate.
  IntegratorKind integrator = IntegratorKind::kRk4;  ///< Which integrator.
  double ts = 0.01;      ///< Control sample time Ts (ZOH period), s, > 0.
  double dt = 1e-3;      ///< RK4 step, s, in (0, ts]; for rk45, its largest step.
  Dopri5Settings dopri;  ///< Tolerances of rk45 (max_step is replaced by dt).
  double fallen_angle =
      1.0471975511965976;  ///< |θ_cog| beyond which it has fallen, rad (60°).
  SensorNoise noise;       ///< Measurement noise.
  /// @throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// Noisy sensor readings at one control sample.
struct PlantMeasurement {
  double t = 0.0;          ///< Time, s.
  double x = 0.0;          ///< Measured x (wheel encoders), m.
  double theta_cog = 0.0;  ///< Measured θ_cog (IMU with arm encoders), rad.
};

/// The true plant at one instant, in the full model's coordinates.
struct PlantSample {
  double t = 0.0;          ///< Time, s.
  JointState joints;       ///< q and q̇ (locked or absent joints at their set points).
  double theta_cog = 0.0;  ///< True θ_cog, rad.
  double payload = 0.0;    ///< m_p in effect, kg.
};

/// The plant advanced one control sample at a time (model and state apart: the
/// parameters are fixed at construction, the state lives here).
class PlantSimulator {
 public:
  /// @param params validated plant parameters (their `payload` is replaced by the
  ///        schedule's).
  /// @param settings fidelity, integrator, Ts, noise.
  /// @param payload the payload m_p(t), kg, held between its points (each ≥ 0).
  /// @param initial initial state in full coordinates (size 1 + n each); rigid takes
  ///        x, θ₀ and their rates, pendulum the θ_cog of these joint angles.
  /// @throws std::invalid_argument when params, settings, schedule or sizes are invalid.
  PlantSimulator(const PlantParameters& params, const SimulatorSettings& settings,
                 const JointState& initial,
                 const HeldSchedule& payload = HeldSchedule::Constant(0.0));

  /// Advances from t to t + Ts under u = clamp(torque_command, ±τ_max) held, splitting
  /// the integration exactly at payload changes in (t, t + Ts]. Then checks the fall.
  /// @throws std::logic_error when the robot has already fallen;
  ///         std::runtime_error when the integrator fails.
  void Step(double torque_command);

  /// The same with a torque change inside the sample: u = clamp(held_torque) over
  /// [t, t + switch_offset), then clamp(torque_command) to t + Ts (a move that reaches
  /// the plant late). The integration is split at t + switch_offset, exact on the RK4
  /// grid when the offset is a multiple of its step; rk45 restarts its step control
  /// there. switch_offset ≤ 0 is Step(torque_command), ≥ Ts is Step(held_torque).
  /// @throws as Step.
  void Step(double held_torque, double switch_offset, double torque_command);

  /// Noisy readings of x and θ_cog now; advances the noise stream by two draws.
  PlantMeasurement Measure();

  /// The true state now.
  PlantSample Sample() const;

  /// clamp(u, −τ_max, τ_max), N·m.
  double Saturate(double u) const;

  double time() const { return t_; }  ///< Current time, s.
  bool fallen() const {
    return fallen_;
  }  ///< True once |θ_cog| > fallen_angle at a sample.
  double fell_at() const { return fell_at_; }  ///< Time of the fall, s (NaN if standing).
  const ModelVector<double>& state() const { return x_; }  ///< The model's own state.
  const PlantParameters& parameters() const {
    return params_;
  }  ///< With the current payload.
  const SimulatorSettings& settings() const { return settings_; }  ///< As constructed.
  long steps() const { return steps_; }  ///< Integrator steps taken (accepted, for rk45).

 private:
  template <typename Model>
  void Advance(double t0, double t1, double u);
  double ThetaCog() const;

  PlantParameters params_;
  SimulatorSettings settings_;
  HeldSchedule schedule_;  // payload m_p(t), kg
  ModelVector<double> x_;
  Dopri5Integrator<ModelVector<double>> dopri_;
  std::mt19937_64 noise_stream_;
  double t_ = 0.0;
  long sample_index_ = 0;
  long steps_ = 0;
  bool fallen_ = false;
  double fell_at_;
};

}  // namespace ampc
