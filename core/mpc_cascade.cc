#include "ampc/core/mpc_cascade.h"

#include <algorithm>

namespace ampc {

namespace {

AdaptiveMpcSettings WithTorqueLimit(AdaptiveMpcSettings s, double limit, double ts) {
  s.ts = ts;
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -limit);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, limit);
  return s;
}

}  // namespace

MpcCascade::MpcCascade(const MpcCascadeSettings& settings)
    : name_(settings.name),
      torque_limit_(settings.torque_limit),
      mpc_(std::make_unique<AdaptiveMpcController>(
          settings.model,
          WithTorqueLimit(settings.mpc, settings.torque_limit, settings.ts))),
      outer_(settings.outer_model, settings.ts, settings.outer),
      y_(Eigen::VectorXd::Zero(1)),
      reference_(Eigen::MatrixXd::Zero(1, 1)) {}

CascadeOutput MpcCascade::Step(const CascadeMeasurement& m) {
  CascadeOutput out;
  out.theta_ref = outer_.Step(m.x_ref, m.x);
  y_(0) = m.theta;
  reference_(0, 0) = out.theta_ref;
  const MpcStepReport& report = mpc_->Step(y_, m.rho, reference_);
  out.torque = std::clamp(report.u(0), -torque_limit_, torque_limit_);
  out.has_qp = true;
  out.qp_status = report.status;
  out.qp_iterations = report.iterations;
  out.qp_time_us = report.solve_time_s * 1e6;
  out.cost = report.cost;
  out.slack = report.slack;
  out.fallback = report.fallback != MpcFallback::kNone;
  return out;
}

void MpcCascade::Reset() {
  mpc_->Reset();
  outer_.Reset();
}

}  // namespace ampc
