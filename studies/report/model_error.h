#pragma once

/// @file
/// The model error a study's controllers are designed with: the lean dynamics of the
/// design models (AMPC/LQG's scheduled virtual pendulum, the fixed MPC's single one) and
/// of the plant itself, each linearized at upright for each ρ, as report.md's section
/// "What adaptation can gain" and as model_error.csv.

#include <string>
#include <vector>

#include "ampc/core/systems/state_space.h"
#include "ampc/studies/engine/study_config.h"

namespace ampc {

/// A continuous linear model's lean response: its unstable pole and its input gain.
struct LeanResponse {
  /// The largest real part of the poles (eigenvalues of A), rad/s: the unstable pole of
  /// an upright pendulum.
  double unstable_pole = 0.0;
  /// C_θ A B: ∂θ̈_cog/∂τ_w at the operating point, rad/s² per N·m (the high-frequency
  /// gain s²·G(s) of the θ_cog channel, since C_θ B = 0 when θ_cog depends on positions
  /// only).
  double input_gain = 0.0;
};

/// The lean response of `continuous` (ts = 0) from input `input` to output row `output`.
/// @throws std::invalid_argument for a discrete model or rows/columns out of range.
LeanResponse LeanResponseOf(const StateSpace& continuous, int output, int input = 0);

/// One model at one ρ.
struct ModelErrorRow {
  std::string model;    ///< plant, ampc_design or mpc_design.
  double rho_kg = 0.0;  ///< ρ = m_{n−1} + m_p, kg.
  LeanResponse lean;    ///< Its unstable pole and input gain.
};

/// The design models and the plant over ρ.
struct ModelErrorTable {
  std::string plant;             ///< The plant fidelity linearized (scenario.plant).
  double nominal_rho = 0.0;      ///< ρ of the nominal payload (the fixed MPC's), kg.
  std::vector<double> rho_grid;  ///< AMPC/LQG's rho_grid, kg.
  std::vector<double> rhos;      ///< The table's ρ: the grid and the scenario's, kg.
  std::vector<ModelErrorRow>
      rows;  ///< Per ρ (increasing): plant, ampc_design, mpc_design.
  /// Design models not computed (designed on an LPV model file), in words.
  std::vector<std::string> notes;
};

/// The table for `config`'s nominal plant: ρ over ampc_lqg's rho_grid and the scenario's
/// payloads (ρ = RhoFor(m_p)); per ρ (a) ampc_design: MakeMpcPredictionModel on the grid
/// at ρ (LpvModel::At, clamped outside the grid as `outside_grid: clamp` does), (b)
/// mpc_design: the same at the nominal ρ alone, (c) plant: LinearizeUpright of the
/// scenario's fidelity at the payload of ρ, output θ_cog. A controller with an
/// `lpv_file` has no rows (a note says so), nor has a model that cannot be built on
/// this plant (a note gives the reason).
ModelErrorTable ComputeModelError(const StudyConfig& config);

/// model_error.csv: `model,rho_kg,unstable_pole_rad_s,input_gain`, one row per
/// ModelErrorRow in order, round-trip numbers.
std::string ModelErrorCsv(const ModelErrorTable& table);

/// The report section "What adaptation can gain: design models against the plant": the
/// table, and what it means for the adaptation claim, from its numbers.
std::string ModelErrorMarkdown(const ModelErrorTable& table);

}  // namespace ampc
