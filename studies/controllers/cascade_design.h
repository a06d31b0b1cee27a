#pragma once

/// @file
/// What the robot's cascades are designed on (the virtual inverted pendulum of the plant
/// at its arm posture and nominal payload), and the configuration fields that several
/// cascades share (an LQG loop's weights), with the conversions to their settings.

#include <string>
#include <vector>

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/controllers/fbl_cascade.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {

/// The design models every cascade is built on: the virtual inverted pendulum of the
/// plant at its arm posture and nominal payload (the pendulum fidelity).
struct DesignModels {
  CartPendulumParameters pendulum;  ///< M_e, m_cog, l_cog, R, g.
  StateSpace inner;                 ///< Lean model (θ, θ̇), τ → θ, continuous.
  StateSpace outer;  ///< Position model (x, ẋ), θ_ref → x: ẍ = g θ_ref.
};

/// The design models for `params` (its payload is the nominal one).
DesignModels MakeDesignModels(const PlantParameters& params);

/// The design models with the virtual pendulum identified in the grey-box LPV model file
/// at `lpv_file` (GreyBoxPendulumFromFile at the nominal ρ of `params`) in place of the
/// analytic one; MakeDesignModels(params) when `lpv_file` is empty.
/// @throws InputError as GreyBoxPendulumFromFile.
DesignModels MakeDesignModels(const PlantParameters& params, const std::string& lpv_file);

/// The point-mass pendulum equivalent to the physical parameters identified in a
/// grey-box LPV model file (`ampc identify --model greybox`: the fit figures total_mass
/// M_t, mass_length m l and inertia J about the wheel axis of every identified point),
/// interpolated linearly at `rho`: l = J/(m l) (the equivalent length), m = (m l)/l,
/// M_e = M_t − m, so that M_t, m l and J are those identified. R and g are the plant's
/// (`params`). The friction b_x a grey-box fit may estimate is not used (the design
/// model has none).
/// @throws InputError(path, field, problem) for a file without grey-box parameters (a
///         black-box or linearized file), non-physical values, or `rho` outside the grid
///         of several identified points.
CartPendulumParameters GreyBoxPendulumFromFile(const std::string& path, double rho,
                                               const PlantParameters& params);

/// The `lpv_file` field of the cascades designed on the virtual pendulum's physical
/// parameters (lqg_lqg, fbl_lqg): a grey-box LPV model file, or empty for the analytic
/// pendulum.
SettingSpec GreyBoxFileSetting();

/// Row of the robot linearization's output matrix that is θ_cog (rows: x, θ_cog).
inline constexpr int kThetaCogOutput = 1;

/// The MPC prediction model: the virtual pendulum linearized at upright for each ρ of
/// `rho_grid` (continuous), with inputs [τ; d] (d an unmeasured input disturbance
/// entering like τ) and the single output θ_cog.
/// @throws std::invalid_argument as BuildLpvGrid.
LpvModel MakeMpcPredictionModel(const PlantParameters& params,
                                const std::vector<double>& rho_grid);

/// The MPC prediction model read from the LPV model file at `path` (from `ampc
/// linearize` or `ampc identify`), in the form of MakeMpcPredictionModel: inputs [τ; d],
/// the single output θ_cog, on the file's grid. The file's discrete models are used
/// when its ts is the controller's `ts`; else its continuous models (discretized by the
/// controller). Checks against the controller: the scheduling parameter is `rho`, one
/// input (the wheel torque: named tau_w or u, or unnamed), an output named theta_cog or
/// theta_meas (its measurement, as identified from a log), or the only unnamed output;
/// no feedthrough; a usable sample time.
/// @throws InputError(path, field, problem) naming the field that does not fit.
LpvModel MpcPredictionModelFromFile(const std::string& path, double ts);

/// The local model of `model` at the nominal `rho` as a one-point LPV model (the fixed
/// MPC); a one-point `model` is that point whatever ρ.
/// @throws InputError(path, "grid", …) when ρ is outside the grid of several points.
LpvModel FixedPointOf(const LpvModel& model, double rho, const std::string& path);

/// The fields of an LQG loop under `prefix` ("inner", "outer"): q (per state), qi, r,
/// qn (per state), rn, with `defaults` and searched over three decades either side.
void AddLqgLoopFields(const std::string& prefix, const LqgLoopSettings& defaults,
                      std::vector<SettingSpec>* fields);

/// The LQG loop settings under `prefix`, with output_limit `limit`.
LqgLoopSettings LqgLoopFrom(const ControllerSettings& s, const std::string& prefix,
                            double limit);

/// Searched over `decades` decades either side of the default (of the smallest and
/// largest entry of a list), on a log scale: the bounds of a weight or gain whose sign is
/// fixed. For a default of 0: linear over [0, 1].
SettingSpec SearchDecades(SettingSpec spec, double decades);

}  // namespace ampc
