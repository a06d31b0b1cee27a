#pragma once

/// @file
/// The linearization of a plant row (plant.h) at its equilibria: one continuous local
/// model, or an LPV model (core/systems/lpv_model.h) over any named parameter of the
/// row, each point taken at the plant's equilibrium for that parameter value.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/lpv_model.h"
#include "ampc/models/plants/plant.h"

namespace ampc {

/// The continuous local model at the equilibrium of `plant` at parameters `p`:
/// A = ∂f/∂x, B = ∂f/∂u (Plant::Linearize), C = ∂g/∂x (Plant::OutputJacobian), D = 0,
/// with x_op, u_op the equilibrium and `rho` set to `rho`.
/// @throws std::invalid_argument when p has the wrong size or the row has no equilibrium
///         at p.
LpvPoint LinearizeAtEquilibrium(const Plant& plant, const Eigen::VectorXd& p,
                                double rho = 0.0);

/// The continuous LPV model of `plant` over the parameter named `parameter`: at each
/// value of `grid` (strictly increasing) the local model of LinearizeAtEquilibrium at p
/// with that parameter replaced.
/// @throws std::invalid_argument for an unknown parameter name, an empty or
///         non-increasing grid, or a grid value without an equilibrium.
LpvModel LinearizeOverParameter(const Plant& plant, const Eigen::VectorXd& p,
                                const std::string& parameter,
                                const std::vector<double>& grid);

}  // namespace ampc
