#pragma once

/// @file
/// core/systems/: linear state-space models, their discretization and structural
/// analysis, linearization, LPV models and the LPV model file.
///
/// Linear state-space models, continuous or discrete.

#include <string>

#include <Eigen/Dense>

namespace ampc {

/// A linear time-invariant model
/// @f[ \dot x = A x + B u,\; y = C x + D u @f] (continuous, `ts == 0`) or
/// @f[ x_{k+1} = A x_k + B u_k,\; y_k = C x_k + D u_k @f] (discrete, `ts > 0` seconds).
struct StateSpace {
  Eigen::MatrixXd A;  ///< nx × nx state matrix.
  Eigen::MatrixXd B;  ///< nx × nu input matrix.
  Eigen::MatrixXd C;  ///< ny × nx output matrix.
  Eigen::MatrixXd D;  ///< ny × nu feedthrough matrix.
  double ts = 0.0;    ///< Sample time in s; 0 for a continuous-time model.

  int nx() const { return static_cast<int>(A.rows()); }  ///< Number of states.
  int nu() const { return static_cast<int>(B.cols()); }  ///< Number of inputs.
  int ny() const { return static_cast<int>(C.rows()); }  ///< Number of outputs.
  bool IsDiscrete() const { return ts > 0.0; }           ///< True for a sampled model.

  /// Checks that the matrices have consistent sizes, are finite, and that ts ≥ 0.
  /// @throws std::invalid_argument naming the matrix, its size and the expected size.
  void Validate() const;
};

/// Builds a StateSpace and validates it; an empty D means zeros of size ny × nu.
/// @throws std::invalid_argument when the sizes disagree (see StateSpace::Validate).
StateSpace MakeStateSpace(Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C,
                          Eigen::MatrixXd D = {}, double ts = 0.0);

/// Formats "rows×cols" for error messages.
std::string SizeString(const Eigen::MatrixXd& m);

}  // namespace ampc
