#pragma once

/// @file
/// PBH helpers shared by analysis.cc and riccati.cc (not installed).

#include <Eigen/Dense>

namespace ampc::internal {

/// PBH test on the modes of A selected by mode_filter (0 all, 1 not asymptotically
/// stable, 2 on the stability boundary: unit circle if discrete, imaginary axis if not):
/// true when σ_min([A − λI, B̂]) > tol ‖[A B̂]‖_F for each of them, B̂ = B scaled to ‖A‖_F.
bool PbhModesControllable(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double tol,
                          int mode_filter, bool discrete);

}  // namespace ampc::internal
