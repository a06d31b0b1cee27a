#pragma once

/// @file
/// Discretization of continuous-time state-space models.

#include <vector>

#include "ampc/core/systems/state_space.h"

namespace ampc {

/// Zero-order-hold discretization through the matrix exponential of the augmented matrix
/// @f[ \exp\left(\begin{bmatrix} A & B \\ 0 & 0 \end{bmatrix} T_s\right) =
///     \begin{bmatrix} A_d & B_d \\ 0 & I \end{bmatrix} @f], with C and D unchanged.
/// @param sys a continuous model (sys.ts == 0).
/// @param ts sample time in s, > 0.
/// @throws std::invalid_argument when sys is discrete or ts ≤ 0.
StateSpace DiscretizeZoh(const StateSpace& sys, double ts);

/// Bilinear (Tustin) discretization with Octave c2d 'tustin' conventions (SLICOT AB04MD
/// with α = 1, β = 2/T_s, which splits the scaling between B and C): with
/// @f$ F = (I - A T_s/2)^{-1} @f$,
/// @f[ A_d = F (I + A T_s/2),\quad B_d = \sqrt{T_s}\, F B,\quad C_d = \sqrt{T_s}\, C F,
///     \quad D_d = D + C F B\, T_s/2. @f]
/// (Same transfer function as the textbook form B_d = T_s F B, C_d = C F.)
/// @param sys a continuous model (sys.ts == 0). @param ts sample time in s, > 0.
/// @throws std::invalid_argument when sys is discrete, ts ≤ 0, or I − A ts/2 is singular
/// (A has an eigenvalue at 2/ts).
StateSpace DiscretizeTustin(const StateSpace& sys, double ts);

/// A discrete model augmented with integrated-white-noise input disturbances.
struct DisturbanceAugmentedModel {
  StateSpace model;  ///< States [x; xd] (nx+nd), inputs the manipulated columns (nu−nd).
  Eigen::MatrixXd G;                    ///< (nx+nd) × nd noise input matrix [0; I].
  std::vector<int> manipulated_inputs;  ///< Columns of sys.B kept as inputs, ascending.
  std::vector<int> disturbance_inputs;  ///< Columns of sys.B modelled as disturbances.
};

/// Unmeasured input disturbance as integrated white noise (offset-free MPC, paper Table
/// 8): sys has inputs [u; d] with d the columns listed in disturbance_inputs, and
/// @f[ egin{bmatrix} x \ x_d \end{bmatrix}_{k+1} =
///     egin{bmatrix} A & B_d \ 0 & I \end{bmatrix}
///     egin{bmatrix} x \ x_d \end{bmatrix}_k + egin{bmatrix} B_u \ 0 \end{bmatrix} u_k
///     + egin{bmatrix} 0 \ I \end{bmatrix} w_k,\quad
///     y_k = [C\ D_d] [x; x_d]_k + D_u u_k. @f]
/// @param sys a discrete model. @param disturbance_inputs distinct column indices in
/// [0, nu), at least one.
/// @throws std::invalid_argument when sys is continuous or an index is out of range or
/// repeated.
DisturbanceAugmentedModel AugmentInputDisturbance(
    const StateSpace& sys, const std::vector<int>& disturbance_inputs);

}  // namespace ampc
