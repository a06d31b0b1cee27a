#include "ampc/models/robot_models.h"

#include <stdexcept>
#include <string>

#include "ampc/core/systems/linearize.h"

namespace ampc {
namespace {

void CheckJointSizes(const JointState& j, const PlantParameters& p, const char* who) {
  const int nq = p.num_coordinates();
  if (j.q.size() != nq || j.qd.size() != nq) {
    throw std::invalid_argument(std::string(who) + ": joint state of sizes " +
                                std::to_string(j.q.size()) + " and " +
                                std::to_string(j.qd.size()) + ", expected " +
                                std::to_string(nq) + " each");
  }
}

JointState LockedJoints(double x, double theta0, double xd, double theta0d,
                        const PlantParameters& p) {
  const int nq = p.num_coordinates();
  JointState j;
  j.q.setZero(nq);
  j.qd.setZero(nq);
  j.q(0) = x;
  j.q(1) = theta0;
  j.qd(0) = xd;
  j.qd(1) = theta0d;
  for (int i = 2; i < nq; ++i) j.q(i) = p.arm_setpoint[i - 2];
  return j;
}

double RigidEnergy(const RigidBody& body, const ModelVector<double>& x,
                   const PlantParameters& p) {
  const double m = body.mass;
  const double l = body.length;
  const double psi = x(1) + body.offset;
  return 0.5 * (p.effective_base_mass() + m) * x(2) * x(2) +
         m * l * std::cos(psi) * x(2) * x(3) +
         0.5 * (body.inertia_cog + m * l * l) * x(3) * x(3) +
         m * p.gravity * l * std::cos(psi);
}

}  // namespace

double FullModel::Energy(const ModelVector<double>& x, const PlantParameters& p) {
  const int nq = p.num_coordinates();
  const ChainVector<double> q = x.head(nq);
  const ChainVector<double> qd = x.segment(nq, nq);
  double e = ChainEnergy<double>(MakeChainConstants(p), q, qd);
  for (int i = 2; i < nq; ++i) {
    const double d = p.arm_setpoint[i - 2] - q(i);
    e += 0.5 * p.servo_kp[i - 2] * d * d;
  }
  return e;
}

JointState FullModel::ToJoints(const ModelVector<double>& x, const PlantParameters& p) {
  const int nq = p.num_coordinates();
  return JointState{x.head(nq), x.segment(nq, nq)};
}

ModelVector<double> FullModel::FromJoints(const JointState& j, const PlantParameters& p) {
  CheckJointSizes(j, p, "FullModel::FromJoints");
  const int nq = p.num_coordinates();
  ModelVector<double> x(2 * nq);
  x.head(nq) = j.q;
  x.tail(nq) = j.qd;
  return x;
}

RigidBody LockedArmBody(const PlantParameters& p) {
  const CenterOfGravity<double> cog = LockedArmCenterOfGravity(p);
  return RigidBody{cog.mass, cog.length, cog.angle, cog.inertia};
}

double RigidModel::Energy(const ModelVector<double>& x, const PlantParameters& p) {
  return RigidEnergy(LockedArmBody(p), x, p);
}

JointState RigidModel::ToJoints(const ModelVector<double>& x, const PlantParameters& p) {
  return LockedJoints(x(0), x(1), x(2), x(3), p);
}

ModelVector<double> RigidModel::FromJoints(const JointState& j,
                                           const PlantParameters& p) {
  CheckJointSizes(j, p, "RigidModel::FromJoints");
  ModelVector<double> x(4);
  x << j.q(0), j.q(1), j.qd(0), j.qd(1);
  return x;
}

double PendulumModel::Energy(const ModelVector<double>& x, const PlantParameters& p) {
  RigidBody point = LockedArmBody(p);
  point.offset = 0.0;
  point.inertia_cog = 0.0;
  return RigidEnergy(point, x, p);
}

JointState PendulumModel::ToJoints(const ModelVector<double>& x,
                                   const PlantParameters& p) {
  return LockedJoints(x(0), x(1) - LockedArmBody(p).offset, x(2), x(3), p);
}

ModelVector<double> PendulumModel::FromJoints(const JointState& j,
                                              const PlantParameters& p) {
  CheckJointSizes(j, p, "PendulumModel::FromJoints");
  const int n = p.num_links();
  // θ̇_cog = ∇θ_cog · (θ̇₀, …), by automatic differentiation of paper eq. 2.
  Eigen::Matrix<AutoDiffScalar, Eigen::Dynamic, 1> angles(n);
  for (int i = 0; i < n; ++i) angles(i) = AutoDiffScalar(j.q(1 + i), n, i);
  const AutoDiffScalar theta = ComputeCenterOfGravity(p, angles).angle;
  ModelVector<double> x(4);
  x << j.q(0), theta.value(), j.qd(0), theta.derivatives().dot(j.qd.tail(n));
  return x;
}

const char* ToString(PlantFidelity fidelity) {
  switch (fidelity) {
    case PlantFidelity::kFull:
      return FullModel::kName;
    case PlantFidelity::kRigid:
      return RigidModel::kName;
    case PlantFidelity::kPendulum:
      return PendulumModel::kName;
  }
  return "unknown";
}

PlantFidelity ParsePlantFidelity(const std::string& name) {
  if (name == FullModel::kName) return PlantFidelity::kFull;
  if (name == RigidModel::kName) return PlantFidelity::kRigid;
  if (name == PendulumModel::kName) return PlantFidelity::kPendulum;
  throw std::invalid_argument("unknown plant '" + name +
                              "' (expected full, rigid or pendulum)");
}

}  // namespace ampc
