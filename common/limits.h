#pragma once

/// @file
/// The resource limits of the toolkit, in one place: every size a user can ask for
/// (threads, horizons, samples, grid and problem sizes) is checked against one of these
/// before anything is allocated, and refused with exit 2 naming the field. Each is far
/// above real use and far below what exhausts a workstation; docs/robustness.md
/// ("Limits") gives the reasons.

#include <cstddef>

namespace ampc {

/// The most threads a run may ask for: more than any machine the toolkit targets has
/// cores, far below where the thread library fails to start them.
inline constexpr int kMaxThreads = 256;

/// The longest MPC or NMPC horizon (prediction, control or shooting intervals), in
/// samples: 12 times the longest default, 5 s ahead at the robot's 10 ms; at the limit
/// (m = p) a sample takes about a second.
inline constexpr int kMaxHorizon = 500;

/// The most integrator steps per NMPC shooting interval.
inline constexpr int kMaxSubsteps = 1000;

/// The most solver iterations per sample a controller may ask for.
inline constexpr int kMaxSolverIterations = 100000;

/// The most samples of one simulated run (scenario duration / ts): about 0.7 KB of
/// trace per sample, so under 1 GB per run.
inline constexpr double kMaxScenarioSamples = 1e6;

/// The most runs of one sweep (grid cells × draws × controllers).
inline constexpr double kMaxSweepRuns = 1e7;

/// The most numbers in a controller setting's list (an LPV grid of ρ, a weight per
/// output): a linearization and a design per grid point, a few seconds at the limit.
inline constexpr std::size_t kMaxSettingListLength = 10000;

/// The most states, inputs or outputs of an LPV file's grid point.
inline constexpr std::size_t kMaxLpvDimension = 1000;

/// The most grid points of an LPV file.
inline constexpr std::size_t kMaxLpvPoints = 10000;

/// The most states or inputs of a qp-bench --mpc-scaling grid point.
inline constexpr int kMaxBenchDimension = 1000;

/// The most QP variables (p · (nx + nu)) of a qp-bench --mpc-scaling grid point: the
/// condensed form's dense Hessian stays under 1 GB.
inline constexpr double kMaxBenchVariables = 10000;

}  // namespace ampc
