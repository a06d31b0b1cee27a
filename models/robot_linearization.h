#pragma once

/// @file
/// Local linear models of each fidelity at the upright equilibrium (θ_cog = 0) by
/// automatic differentiation (core/systems/linearize.h), their ZOH discretization at Ts,
/// and the LPV grid over ρ = m_{n−1} + m_p (core/systems/lpv_model.h).
///
/// Every model has the input u = τ_w (N·m) and the outputs y = (x, θ_cog) (m, rad):
/// what the sensors measure (docs/plant.md, "Sensors"). D = 0. The states are the model's
/// own (StateNames).

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/lpv_file.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/models/plant_parameters.h"
#include "ampc/models/robot_models.h"

namespace ampc {

/// A model's right-hand side f(x, u) in the form core/systems/linearize.h takes
/// (dynamic-size vectors of any scalar; u has one entry, τ_w).
template <typename Model>
struct ModelFunction {
  const PlantParameters* params;  ///< Parameters (payload included); not owned.

  /// ẋ = Model::Derivative(0, x, u(0), *params).
  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& u) const {
    const ModelVector<T> xm = x;
    return Model::template Derivative<T>(0.0, xm, u(0), *params);
  }
};

/// A model's outputs y = (x, θ_cog) in the same form (u is ignored).
template <typename Model>
struct ModelOutput {
  const PlantParameters* params;  ///< Parameters (payload included); not owned.

  /// y = (x₀, Model::ThetaCog(x)).
  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& x,
      const Eigen::Matrix<T, Eigen::Dynamic, 1>&) const {
    const ModelVector<T> xm = x;
    Eigen::Matrix<T, Eigen::Dynamic, 1> y(2);
    y(0) = x(0);
    y(1) = Model::template ThetaCog<T>(xm, *params);
    return y;
  }
};

/// The upright equilibrium of one fidelity: x = 0, all rates 0, τ_w = 0, θ_cog = 0.
/// For the full model the servos deflect under gravity, so the joint angles solve
/// @f[ x_{cog}(\theta) = 0,\quad -\partial V/\partial\theta_i + K_{p,i}(\theta_{i,set} -
///     \theta_i) = 0 \; (i \ge 1) @f] by Newton's method (started at θ₀ = −β, the arm at
/// its set points); for the rigid model θ₀ = −β; for the pendulum θ_cog = 0.
struct UprightEquilibrium {
  Eigen::VectorXd x;      ///< The model's state at equilibrium (size nx).
  JointState joints;      ///< The same in full coordinates.
  int iterations = 0;     ///< Newton iterations (0 where closed-form).
  double residual = 0.0;  ///< max |ẋ| at x, u = 0.
};

/// The upright equilibrium of `plant` with p.payload.
/// @throws std::invalid_argument when p is invalid; std::runtime_error when Newton's
///         method does not converge (e.g. servos too weak to hold the arm).
UprightEquilibrium FindUprightEquilibrium(PlantFidelity plant, const PlantParameters& p);

/// One local model with both its continuous and discrete forms.
struct RobotLinearization {
  PlantFidelity plant = PlantFidelity::kFull;  ///< Fidelity linearized.
  double payload = 0.0;                        ///< m_p, kg.
  double rho = 0.0;                            ///< ρ = m_{n−1} + m_p, kg.
  Eigen::VectorXd x_op;                        ///< Operating state (the equilibrium), nx.
  Eigen::VectorXd u_op;                        ///< Operating input, 1 (zero).
  StateSpace continuous;  ///< ẋ = A x + B u, y = C x (nx × nx, nx × 1, 2 × nx).
  StateSpace discrete;    ///< ZOH of `continuous` at ts.
};

/// Linearizes `plant` at its upright equilibrium with p.payload, and discretizes at ts.
/// @throws std::invalid_argument when p is invalid or ts ≤ 0; std::runtime_error as
///         FindUprightEquilibrium.
RobotLinearization LinearizeUpright(PlantFidelity plant, const PlantParameters& p,
                                    double ts = 0.01);

/// The LPV grid of local models over ρ (kg; m_p = ρ − m_{n−1} ≥ 0 at each point).
struct RobotLpvGrid {
  std::vector<RobotLinearization> points;  ///< One per ρ, increasing.
  LpvModel continuous;  ///< The continuous models as an LpvModel ("rho").
  LpvModel discrete;    ///< The discrete models at ts as an LpvModel ("rho").
};

/// Linearizes at every ρ of `rho_grid` (strictly increasing; default the paper's
/// {0.2, 0.3, 0.4} kg) and discretizes at ts (default Ts = 0.01 s).
/// @throws std::invalid_argument when a ρ is below m_{n−1}, the grid is empty or not
///         increasing, or ts ≤ 0.
RobotLpvGrid BuildLpvGrid(PlantFidelity plant, const PlantParameters& p,
                          const std::vector<double>& rho_grid = {0.2, 0.3, 0.4},
                          double ts = 0.01);

/// Names of the model's states: full "x, theta0…, x_dot, theta0_dot…", rigid
/// "x, theta0, x_dot, theta0_dot", pendulum "x, theta_cog, x_dot, theta_cog_dot".
std::vector<std::string> StateNames(PlantFidelity plant, const PlantParameters& p);

/// The LPV model file (core/systems/lpv_file.h) of BuildLpvGrid(plant, p, rho_grid, ts):
/// per ρ the continuous and discrete models and the operating point, the states named
/// as StateNames, the input tau_w and the outputs x, theta_cog.
/// @throws as BuildLpvGrid.
LpvFile RobotLpvFile(PlantFidelity plant, const PlantParameters& p,
                     const std::vector<double>& rho_grid, double ts = 0.01);

}  // namespace ampc
