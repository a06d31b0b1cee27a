#pragma once

/// @file
/// Discretization of continuous-time state-space models.

#include "ampc/core/state_space.h"

namespace ampc {

/// Zero-order-hold discretization through the matrix exponential of the augmented matrix
/// @f[ \exp\left(\begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix} T_s\right) =
///     \begin{bmatrix} A_d & B_d \\ 0 & I \end{bmatrix} @f], with C and D unchanged.
/// @param sys a continuous model (sys.ts == 0).
/// @param ts sample time in s, > 0.
/// @throws std::invalid_argument when sys is discrete or ts ≤ 0.
StateSpace DiscretizeZoh(const StateSpace& sys, double ts);

}  // namespace ampc
