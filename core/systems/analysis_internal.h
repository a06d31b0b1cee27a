#pragma once

/// @file
/// Helpers shared by analysis.cc, riccati.cc and kalman.cc (not installed).

#include <string>

#include <Eigen/Dense>

namespace ampc::internal {

/// "r×c", for messages about matrix sizes.
inline std::string Dims(Eigen::Index r, Eigen::Index c) {
  return std::to_string(r) + "×" + std::to_string(c);
}

/// PBH test on the modes of A selected by mode_filter (0 all, 1 not asymptotically
/// stable, 2 on the stability boundary: unit circle if discrete, imaginary axis if not,
/// 3 growing: outside the boundary by more than 1e-5, relative):
/// true when σ_min([A − λI, B̂]) > tol ‖[A B̂]‖_F for each of them, B̂ = B scaled to ‖A‖_F.
bool PbhModesControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                          int mode_filter, bool discrete);

}  // namespace ampc::internal
