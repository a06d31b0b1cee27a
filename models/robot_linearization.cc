#include "ampc/models/robot_linearization.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "ampc/common/interrupt.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/linearize.h"

namespace ampc {
namespace {

// Static generalized forces on the joints, (Q − h)(q, 0) rows 1…n, as a function of the
// joint angles θ₀…θ_{n−1}: zero at an equilibrium at rest.
struct StaticJointForces {
  const PlantParameters* p;
  template <typename T>
  Eigen::Matrix<T, Eigen::Dynamic, 1> operator()(
      const Eigen::Matrix<T, Eigen::Dynamic, 1>& theta,
      const Eigen::Matrix<T, Eigen::Dynamic, 1>&) const {
    const int n = p->num_links();
    ModelVector<T> x(2 * (n + 1));
    for (int i = 0; i < x.size(); ++i) x(i) = T(0.0);
    for (int i = 0; i < n; ++i) x(1 + i) = theta(i);
    // With q̇ = 0 and u = 0, M q̈ = Q − h; M is regular, so q̈ = 0 ⇔ Q − h = 0. Use the
    // forces directly: rebuild them from the chain.
    const ChainConstants c = MakeChainConstants(*p);
    ChainMatrix<T> M;
    ChainVector<T> h;
    const ChainVector<T> q = x.head(n + 1);
    const ChainVector<T> qd = x.segment(n + 1, n + 1);
    ComputeChainDynamics<T>(c, q, qd, &M, &h);
    Eigen::Matrix<T, Eigen::Dynamic, 1> r(n);
    r(0) = -h(1);
    for (int i = 1; i < n; ++i)
      r(i) = -h(1 + i) + p->servo_kp[i - 1] * (p->arm_setpoint[i - 1] - theta(i));
    return r;
  }
};

template <typename Model>
double MaxRate(const Eigen::VectorXd& x, const PlantParameters& p) {
  const ModelVector<double> xm = x;
  return Model::template Derivative<double>(0.0, xm, 0.0, p).cwiseAbs().maxCoeff();
}

template <typename Model>
RobotLinearization LinearizeModel(PlantFidelity plant, const PlantParameters& p,
                                  double ts) {
  const UprightEquilibrium eq = FindUprightEquilibrium(plant, p);
  const Eigen::VectorXd u0 = Eigen::VectorXd::Zero(1);
  const Linearization f = Linearize(ModelFunction<Model>{&p}, eq.x, u0);
  const Linearization g = Linearize(ModelOutput<Model>{&p}, eq.x, u0);
  RobotLinearization lin;
  lin.plant = plant;
  lin.payload = p.payload;
  lin.rho = p.rho();
  lin.x_op = eq.x;
  lin.u_op = u0;
  lin.continuous = MakeStateSpace(f.A, f.B, g.A, Eigen::MatrixXd::Zero(2, 1));
  lin.discrete = DiscretizeZoh(lin.continuous, ts);
  return lin;
}

}  // namespace

UprightEquilibrium FindUprightEquilibrium(PlantFidelity plant, const PlantParameters& p) {
  p.Validate();
  UprightEquilibrium eq;
  const RigidBody body = LockedArmBody(p);
  if (plant == PlantFidelity::kPendulum) {
    eq.x = Eigen::VectorXd::Zero(4);
    eq.joints = PendulumModel::ToJoints(eq.x, p);
    eq.residual = MaxRate<PendulumModel>(eq.x, p);
    return eq;
  }
  if (plant == PlantFidelity::kRigid) {
    eq.x = Eigen::VectorXd::Zero(4);
    eq.x(1) = -body.offset;
    eq.joints = RigidModel::ToJoints(eq.x, p);
    eq.residual = MaxRate<RigidModel>(eq.x, p);
    return eq;
  }
  const int n = p.num_links();
  Eigen::VectorXd theta(n);
  theta(0) = -body.offset;
  for (int i = 1; i < n; ++i) theta(i) = p.arm_setpoint[i - 1];
  const StaticJointForces forces{&p};
  const Eigen::VectorXd none(0);
  // Force scale for the stopping test: the gravity torque of the whole arm.
  const double scale = std::max(1.0, body.mass * p.gravity * body.length);
  bool converged = false;
  for (int it = 0; it < 50 && !converged; ++it) {
    const Linearization lin = Linearize(forces, theta, none);
    const Eigen::VectorXd step = lin.A.fullPivLu().solve(lin.f0);
    theta -= step;
    eq.iterations = it + 1;
    converged = step.cwiseAbs().maxCoeff() < 1e-14 ||
                forces(theta, none).cwiseAbs().maxCoeff() < 1e-14 * scale;
  }
  if (!converged || !theta.allFinite()) {
    throw std::runtime_error("FindUprightEquilibrium: Newton's method did not converge");
  }
  eq.joints.q = Eigen::VectorXd::Zero(n + 1);
  eq.joints.qd = Eigen::VectorXd::Zero(n + 1);
  eq.joints.q.tail(n) = theta;
  eq.x = FullModel::FromJoints(eq.joints, p);
  eq.residual = MaxRate<FullModel>(eq.x, p);
  return eq;
}

RobotLinearization LinearizeUpright(PlantFidelity plant, const PlantParameters& p,
                                    double ts) {
  if (!(ts > 0.0)) throw std::invalid_argument("LinearizeUpright: ts must be > 0");
  switch (plant) {
    case PlantFidelity::kFull:
      return LinearizeModel<FullModel>(plant, p, ts);
    case PlantFidelity::kRigid:
      return LinearizeModel<RigidModel>(plant, p, ts);
    case PlantFidelity::kPendulum:
      return LinearizeModel<PendulumModel>(plant, p, ts);
  }
  throw std::invalid_argument("LinearizeUpright: unknown plant");
}

RobotLpvGrid BuildLpvGrid(PlantFidelity plant, const PlantParameters& p,
                          const std::vector<double>& rho_grid, double ts) {
  if (rho_grid.empty()) throw std::invalid_argument("BuildLpvGrid: empty rho grid");
  RobotLpvGrid grid;
  std::vector<LpvPoint> cont;
  std::vector<LpvPoint> disc;
  for (size_t i = 0; i < rho_grid.size(); ++i) {
    ThrowIfInterrupted();  // a linearization per grid point
    const double rho = rho_grid[i];
    if (i > 0 && !(rho > rho_grid[i - 1])) {
      throw std::invalid_argument("BuildLpvGrid: rho grid must be strictly increasing");
    }
    PlantParameters pi = p;
    pi.payload = p.PayloadFor(rho);
    if (!(pi.payload >= -1e-12)) {
      throw std::invalid_argument("BuildLpvGrid: rho = " + std::to_string(rho) +
                                  " kg is below the last link's mass " +
                                  std::to_string(p.link_masses.back()) + " kg");
    }
    pi.payload = std::max(0.0, pi.payload);
    RobotLinearization lin = LinearizeUpright(plant, pi, ts);
    lin.rho = rho;
    cont.push_back(LpvPoint{rho, lin.continuous, lin.x_op, lin.u_op});
    disc.push_back(LpvPoint{rho, lin.discrete, lin.x_op, lin.u_op});
    grid.points.push_back(std::move(lin));
  }
  grid.continuous = LpvModel("rho", std::move(cont));
  grid.discrete = LpvModel("rho", std::move(disc));
  return grid;
}

std::vector<std::string> StateNames(PlantFidelity plant, const PlantParameters& p) {
  if (plant == PlantFidelity::kRigid) return {"x", "theta0", "x_dot", "theta0_dot"};
  if (plant == PlantFidelity::kPendulum)
    return {"x", "theta_cog", "x_dot", "theta_cog_dot"};
  std::vector<std::string> names{"x"};
  for (int i = 0; i < p.num_links(); ++i) names.push_back("theta" + std::to_string(i));
  names.push_back("x_dot");
  for (int i = 0; i < p.num_links(); ++i)
    names.push_back("theta" + std::to_string(i) + "_dot");
  return names;
}

LpvFile RobotLpvFile(PlantFidelity plant, const PlantParameters& p,
                     const std::vector<double>& rho_grid, double ts) {
  const RobotLpvGrid grid = BuildLpvGrid(plant, p, rho_grid, ts);
  LpvFile file;
  file.parameter = "rho";
  file.ts = ts;
  file.source = std::string("ampc linearize --plant ") + ToString(plant) +
                ": upright equilibrium (theta_cog = 0), automatic differentiation, ZOH";
  file.states = StateNames(plant, p);
  file.inputs = {"tau_w"};
  file.outputs = {"x", "theta_cog"};
  for (const RobotLinearization& lin : grid.points) {
    LpvFilePoint point;
    point.rho = lin.rho;
    point.continuous = lin.continuous;
    point.discrete = lin.discrete;
    point.x_op = lin.x_op;
    point.u_op = lin.u_op;
    file.points.push_back(std::move(point));
  }
  return file;
}

}  // namespace ampc
