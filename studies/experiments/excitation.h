#pragma once

/// @file
/// studies/experiments/: identification experiments on the robot: the excitation signals
/// (this file) added to a stabilised loop to log data for `ampc identify`.
///
/// Excitation signals for closed-loop identification experiments: the robot is open-loop
/// unstable, so its data come from a stabilised loop with a persistently exciting signal
/// added to the wheel torque and/or the position reference.
///
/// - PRBS: a maximum-length binary sequence ±amplitude from a linear feedback shift
///   register, held for a clock period of @f$ N_c = \max(1, \mathrm{round}(1 / (2.5
///   f_{hi} T_s))) @f$ samples (its spectrum is flat to within 3 dB up to about
///   @f$ 0.44 / (N_c T_s) @f$), with a register long enough that one period covers
///   @f$ 1/f_{lo} @f$. The seed sets the register's initial state.
/// - Multisine: @f$ \sum_i \sin(2\pi f_i t + \phi_i) @f$ over up to 40 frequencies
///   log-spaced in [f_lo, f_hi] (each on the record's frequency grid 1/(N T_s)), random
///   phases from the seed, scaled to peak ±amplitude.

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Dense>

#include "ampc/common/held_schedule.h"
#include "ampc/studies/controllers/cascade.h"

namespace ampc {

/// Which signal.
enum class ExcitationKind {
  kNone,
  kPrbs,
  kMultisine,
};

/// "none", "prbs", "multisine". @throws std::invalid_argument for another word.
ExcitationKind ParseExcitationKind(const std::string& word);

/// One excitation signal.
struct ExcitationSettings {
  ExcitationKind kind = ExcitationKind::kNone;  ///< The signal.
  double amplitude = 1.0;  ///< Peak value (N·m on the torque, m on the reference), > 0.
  double f_low = 0.05;     ///< Lowest frequency of interest, Hz, > 0.
  double f_high = 5.0;     ///< Highest frequency, Hz, in (f_low, 1/(2 ts)].
  std::uint64_t seed = 1;  ///< Seed of the register state / the phases.

  /// @throws std::invalid_argument naming the field (against the sample time ts).
  void Validate(double ts) const;
};

/// The signal at samples k = 0 … n−1 (n values, held between samples).
/// @throws std::invalid_argument as Validate, or for n < 1.
Eigen::VectorXd ExcitationSignal(const ExcitationSettings& settings, int n, double ts);

/// `base` plus `signal` (sample k at k·ts) as one held schedule (a point per sample).
HeldSchedule AddToSchedule(const HeldSchedule& base, const Eigen::VectorXd& signal,
                           double ts);

/// A payload stepped through `values` (kg) in equal parts of `duration`.
/// @throws std::invalid_argument when values is empty or a value is negative.
HeldSchedule PayloadSteps(const std::vector<double>& values, double duration);

/// Wraps a cascade so that `torque` (sample k applies at k·ts) is added to its command,
/// within ±limit: the logged command is the one applied, as identification needs.
std::unique_ptr<CascadeController> WithTorqueExcitation(
    std::unique_ptr<CascadeController> inner, Eigen::VectorXd torque, double ts,
    double limit);

}  // namespace ampc
