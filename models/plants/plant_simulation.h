#pragma once

/// @file
/// Open-loop integration of any Plant by the classical Runge–Kutta method (RK4), the
/// input held: one step (the engine's simulator between samples, Python's check
/// against an independent integrator) and a run over samples.

#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plants/plant.h"

namespace ampc {

/// x after `h` seconds of ẋ = f(x, u; p) from `x`, u held, by `substeps` RK4 steps of
/// h/substeps each (u is used as given: no saturation).
/// @throws std::invalid_argument for h < 0 or not finite, substeps < 1, or sizes that
///         are not nx, nu and the parameter count.
Eigen::VectorXd StepPlantRk4(const Plant& plant, const Eigen::VectorXd& x,
                             const Eigen::VectorXd& u, const Eigen::VectorXd& p, double h,
                             int substeps);

/// The states at every sample boundary 0, ts, 2 ts, … from x0 (x0 first; one more entry
/// than `u_per_sample`), u_per_sample[k] held over sample k, each sample integrated by
/// RK4 steps of at most `dt` (ceil(ts/dt) equal steps).
/// @throws std::invalid_argument for ts or dt ≤ 0 or not finite, or wrong sizes.
std::vector<Eigen::VectorXd> SimulatePlant(
    const Plant& plant, const Eigen::VectorXd& x0,
    const std::vector<Eigen::VectorXd>& u_per_sample, const Eigen::VectorXd& p, double ts,
    double dt);

}  // namespace ampc
