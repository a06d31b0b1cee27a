#pragma once

/// @file
/// Linear parameter-varying models: local linear models on a grid of one scheduling
/// parameter, linearly interpolated between grid points (paper eq. 27).

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/systems/state_space.h"

namespace ampc {

/// One local linear model of an LPV grid, with the operating point it was taken at.
struct LpvPoint {
  double rho = 0.0;      ///< Value of the scheduling parameter at this grid point.
  StateSpace model;      ///< Local model (continuous or discrete, as the grid is).
  Eigen::VectorXd x_op;  ///< Operating-point state (size nx; may be empty).
  Eigen::VectorXd u_op;  ///< Operating-point input (size nu; may be empty).
};

/// What LpvModel::At does for a ρ outside the grid.
enum class Extrapolation {
  kError,   ///< Throw std::out_of_range (the default).
  kClamp,   ///< Use the nearest end point's model.
  kLinear,  ///< Extend the end segment's linear interpolation.
};

/// A grid of local models over one scheduling parameter ρ, interpolated linearly:
/// @f[ A(\rho) = (1-s) A_i + s A_{i+1},\; s = (\rho-\rho_i)/(\rho_{i+1}-\rho_i) @f]
/// and likewise for B, C, D. A const description: evaluation keeps no state.
class LpvModel {
 public:
  LpvModel() = default;

  /// @param parameter_name name of ρ (e.g. "rho"), for files and messages.
  /// @param points at least one point, strictly increasing in rho, all models of the
  ///        same sizes and the same sample time.
  /// @throws std::invalid_argument when the grid is empty, not increasing, or the
  ///         models disagree in size or sample time.
  LpvModel(std::string parameter_name, std::vector<LpvPoint> points);

  /// The name of ρ.
  const std::string& parameter_name() const { return parameter_name_; }
  /// The grid points, increasing in ρ.
  const std::vector<LpvPoint>& points() const { return points_; }
  std::vector<double> grid() const;  ///< The grid values ρ_i, increasing.
  double ts() const { return points_.front().model.ts; }  ///< Common sample time, s.
  /// States of the local models.
  int nx() const { return points_.front().model.nx(); }
  /// Inputs of the local models.
  int nu() const { return points_.front().model.nu(); }
  /// Outputs of the local models.
  int ny() const { return points_.front().model.ny(); }
  /// True for a default-constructed model (no points).
  bool empty() const { return points_.empty(); }

  /// The model at ρ, interpolated linearly between the two neighbouring grid points.
  /// @throws std::out_of_range naming ρ and the grid when ρ is outside the grid and
  ///         `extrapolation` is kError.
  StateSpace At(double rho, Extrapolation extrapolation = Extrapolation::kError) const;

  /// The same as At, writing into `out` without allocating when `out` already has the
  /// model's sizes (for per-step use in a controller).
  void AtInto(double rho, StateSpace* out,
              Extrapolation extrapolation = Extrapolation::kError) const;

 private:
  std::string parameter_name_;
  std::vector<LpvPoint> points_;
};

}  // namespace ampc
