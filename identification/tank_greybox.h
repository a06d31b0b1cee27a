#pragma once

/// @file
/// The quadruple tank's grey box: its physical parameters from a log of absolute levels
/// and pump voltages. The nonlinear equations of Johansson (2000), "The quadruple-tank
/// process: a multivariable laboratory process with an adjustable zero", IEEE Trans.
/// Control Syst. Technol. 8(3), as the plant table's quadruple_tank row has them,
/// @f[ \dot h_1 = (-a_1\sqrt{2 g h_1} + a_3\sqrt{2 g h_3} + \gamma_1 k_1 v_1)/A_1, @f]
/// and alike for h2, h3, h4, are simulated over the log (RK4, the voltages held over
/// each sample) from an initial state whose upper levels h3, h4 are estimated, and the
/// simulation (output) error of h1, h2 is minimized by Ceres (automatic
/// differentiation) over the outlet areas a1…a4 and the valve splits γ1, γ2; the cross
/// sections A1…A4, the pump gains k1, k2 and g are known (the row's parameters). The
/// tank is stable, so the output error is well posed over a long record.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/lpv_file.h"
#include "ampc/identification/greybox_model.h"
#include "ampc/identification/log_data.h"
#include "ampc/models/plants/plant.h"

namespace ampc {

/// What FitQuadrupleTankGreyBox found.
struct TankGreyBoxFit {
  /// a1…a4 (cm²), gamma1, gamma2, with standard deviations from the Gauss–Newton
  /// covariance σ̂² (JᵀJ)⁻¹ (NaN when not available).
  std::vector<EstimatedQuantity> quantities;
  Eigen::VectorXd p;  ///< The row's parameter vector with the estimates in.
  Eigen::Vector2d fit_percent = Eigen::Vector2d::Zero();   ///< Simulation fit, %.
  Eigen::Vector2d residual_rms = Eigen::Vector2d::Zero();  ///< Per output.
  bool covariance_available = false;  ///< The Jacobian had full rank.
  int iterations = 0;                 ///< Ceres iterations.
  std::string termination;            ///< Ceres termination type.
  LpvFile file;  ///< One point: the row's linearization at the estimates (see below).
};

/// Fits the grey box of the file comment to a log with inputs (v1, v2) and outputs
/// (h1, h2) in the row's units, from the row's parameters `p` (the initial guess of the
/// estimated ones); the log is one operating point (its ρ, the first sample's, is not
/// read otherwise). The file holds one point at that ρ: the row's
/// linearization at the equilibrium of the mean voltages and the estimates
/// (continuous, and discrete by zero-order hold at the log's ts; states h1…h4), its
/// operating point in x_op, u_op and the estimates in its fit map.
/// @throws std::invalid_argument for a plant that is not the quadruple tank, a log
///         that is not 2 × 2 or shorter than 20 samples.
TankGreyBoxFit FitQuadrupleTankGreyBox(const LogData& log, const Plant& plant,
                                       const Eigen::VectorXd& p,
                                       int max_iterations = 100);

}  // namespace ampc
