#pragma once

/// @file
/// `ampc study paper`: every configured cascade on the scenario, against the plant of
/// spec/plant.md, with the outputs of spec/interfaces.md (metrics.json, traces/NAME.csv,
/// report.md and its figures).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "ampc/core/cascade.h"
#include "ampc/core/lpv_model.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/studies/closed_loop.h"
#include "ampc/studies/report.h"
#include "ampc/studies/study_config.h"
#include "ampc/studies/trace_csv.h"

namespace ampc {

/// The design models every cascade is built on: the virtual inverted pendulum of the
/// plant at its arm posture and nominal payload (spec/plant.md, fidelity 3).
struct DesignModels {
  CartPendulumParameters pendulum;  ///< M_e, m_cog, l_cog, R, g.
  StateSpace inner;                 ///< Lean model (θ, θ̇), τ → θ, continuous.
  StateSpace outer;  ///< Position model (x, ẋ), θ_ref → x: ẍ = g θ_ref.
};

/// The design models for `params` (its payload is the nominal one).
DesignModels MakeDesignModels(const PlantParameters& params);

/// Row of the robot linearization's output matrix that is θ_cog (rows: x, θ_cog).
inline constexpr int kThetaCogOutput = 1;

/// The MPC prediction model: the virtual pendulum linearized at upright for each ρ of
/// `rho_grid` (continuous), with inputs [τ; d] (d an unmeasured input disturbance
/// entering like τ) and the single output θ_cog (spec/paper-study.md, Adaptive MPC).
/// @throws std::invalid_argument as BuildLpvGrid.
LpvModel MakeMpcPredictionModel(const PlantParameters& params,
                                const std::vector<double>& rho_grid);

/// Builds the cascade `name` from its configuration section.
/// @throws std::invalid_argument for an unknown name or a design that fails.
std::unique_ptr<CascadeController> MakeStudyController(const std::string& name,
                                                       const StudyConfig& config,
                                                       const PlantParameters& params);

/// The trace CSV of a closed-loop run: the columns of spec/interfaces.md, then x_ref,
/// theta_ref, x_meas, theta_meas and, when the controller solved QPs, qp_status (the
/// QpStatus enum value), qp_iterations, qp_time_us, mpc_cost, slack, fallback.
Trace ClosedLoopTrace(const ClosedLoopResult& run);

/// Options of RunStudy.
struct StudyOptions {
  std::filesystem::path out_dir;  ///< Where metrics.json, traces/, report.md go.
  bool figures = true;            ///< Render the figures (python3 + matplotlib).
  bool progress = false;          ///< One line per controller on standard error.
};

/// Runs every configured controller and writes the outputs, each file atomically.
/// @return the runs, in the configured order.
/// @throws std::runtime_error when an output cannot be written.
std::vector<StudyRun> RunStudy(const StudyConfig& config, const StudyOptions& options);

}  // namespace ampc
