#pragma once

// The two-mass spring–damper of the MPC tests and benchmarks: mass m1 tied to the wall
// and to m2 = 0.5 kg by springs k, dampers c = 0.5 on each mass; states [x1, x2, v1, v2],
// inputs [u on mass 1 (times `gain`), disturbance force on mass 1], output x2. The LPV
// model takes ρ = m1. Test and benchmark helper, header only.

#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"

namespace ampc::testing {

// The spring constant of the benchmarks' paper-size plant (N/m).
inline constexpr double kTwoMassStiffSpring = 20.0;

// The continuous-time plant with first mass m1 (kg) and springs k (N/m).
inline StateSpace TwoMass(double m1, double k = kTwoMassStiffSpring, double gain = 1.0) {
  const double m2 = 0.5, c = 0.5;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
  A(0, 2) = A(1, 3) = 1.0;
  A(2, 0) = -2.0 * k / m1;
  A(2, 1) = k / m1;
  A(2, 2) = -c / m1;
  A(3, 0) = k / m2;
  A(3, 1) = -k / m2;
  A(3, 3) = -c / m2;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(4, 2);
  B(2, 0) = gain / m1;
  B(2, 1) = 1.0 / m1;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(1, 4);
  C(0, 1) = 1.0;
  return MakeStateSpace(A, B, C);
}

// The LPV model over ρ = m1 at `masses` (kg), named `parameter`.
inline LpvModel TwoMassLpv(const std::vector<double>& masses = {0.2, 0.3, 0.4},
                           double k = kTwoMassStiffSpring,
                           const std::string& parameter = "rho") {
  std::vector<LpvPoint> points;
  for (double rho : masses) points.push_back({rho, TwoMass(rho, k), {}, {}});
  return LpvModel(parameter, std::move(points));
}

// The paper-size adaptive MPC (Table 8) for this plant: |u| ≤ 15, |Δu| ≤ du_limit,
// |y| ≤ 1.05 as soft bounds, measurement noise 1e-4, on `backend` and `formulation`.
inline AdaptiveMpcSettings TwoMassMpcSettings(const std::string& backend,
                                              MpcFormulation formulation,
                                              double du_limit) {
  AdaptiveMpcSettings s = AdaptiveMpcSettings::PaperTable8();
  s.solver.backend = backend;
  s.solver.formulation = formulation;
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -15.0);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, 15.0);
  s.mpc.du_min = Eigen::VectorXd::Constant(1, -du_limit);
  s.mpc.du_max = Eigen::VectorXd::Constant(1, du_limit);
  s.mpc.y_min = Eigen::VectorXd::Constant(1, -1.05);
  s.mpc.y_max = Eigen::VectorXd::Constant(1, 1.05);
  s.mpc.y_min_soft = {true};
  s.mpc.y_max_soft = {true};
  s.measurement_noise = Eigen::MatrixXd::Constant(1, 1, 1e-4);
  return s;
}

}  // namespace ampc::testing
