#include "ampc/core/mpc/mpc_condensed.h"

#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace ampc {

using mpc_internal::MutableDense;
using mpc_internal::Ref;
using mpc_internal::StageColumn;
using mpc_internal::StageModel;
using mpc_internal::Weight;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

void CondensedMpcBuilder::Setup(const MpcProblem& problem, const MpcStepData& data) {
  problem.Validate();
  data.Validate(problem);
  problem_ = problem;
  layout_ = mpc_internal::MakeLayout(problem);
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny, nb = L.nb, ns = L.ns;
  nd_ = nb * nu;
  const int nz = nd_ + ns;
  row_u_ = 0;
  row_du_ = row_u_ + static_cast<int>(L.u_rows.size());
  row_y_ = row_du_ + static_cast<int>(L.du_rows.size());
  row_s_ = row_y_ + static_cast<int>(L.y_rows.size());
  const int nrows = row_s_ + ns;

  models_ = data.models;
  u_prev_ = data.u_prev;
  sx_.setZero(p * ny, nx);
  su1_.setZero(p * ny, nu);
  su_.setZero(p * ny, nd_);
  phi_.setZero(nx, nx);
  psi_.setZero(nx, nu);
  gam_.setZero(nx, nd_);
  phi_next_ = phi_;
  psi_next_ = psi_;
  gam_next_ = gam_;
  xv_.setZero(nx);
  xv_next_.setZero(nx);
  y_v_.setZero(p * ny);
  y_free_.setZero(p * ny);
  err_.setZero(p * ny);
  wsu_.setZero(p * ny, nd_);
  pz_.setZero(nz);
  ystack_.setZero(p * ny);
  wy2_.resize(p * ny);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem.output_weight, j, i);
      wy2_(i * ny + j) = w * w;
    }
  }

  // Constant Hessian part: Σ_i T_iᵀ W_u,i² T_i + W_Δu² on the blocks' first moves.
  hc_.setZero(nd_, nd_);
  for (int b = 0; b < nb; ++b) {
    for (int c = 0; c < nb; ++c) {
      for (int j = 0; j < nu; ++j) {
        double h = 0.0;
        for (int i = 0; i < p; ++i) {
          if (L.block_of_stage[i] >= std::max(b, c)) {
            const double w = Weight(problem.input_weight, j, i);
            h += w * w;
          }
        }
        if (b == c) {
          const double w = Weight(problem.input_rate_weight, j, L.block_start[b]);
          h += w * w;
        }
        hc_(b * nu + j, c * nu + j) = h;
      }
    }
  }

  // The constraint matrix: constant rows now, output rows in UpdateModelParts.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nrows, nz);
  for (std::size_t r = 0; r < L.u_rows.size(); ++r) {
    for (int b = 0; b <= L.u_rows[r].block; ++b) {
      A(row_u_ + r, b * nu + L.u_rows[r].channel) = 1.0;
    }
  }
  for (std::size_t r = 0; r < L.du_rows.size(); ++r) {
    A(row_du_ + r, L.du_rows[r].block * nu + L.du_rows[r].channel) = 1.0;
  }
  for (std::size_t r = 0; r < L.y_rows.size(); ++r) {
    const mpc_internal::OutputBoundRow& row = L.y_rows[r];
    if (row.slack >= 0) A(row_y_ + r, nd_ + row.slack) = row.upper ? -1.0 : 1.0;
  }
  for (int s = 0; s < ns; ++s) A(row_s_ + s, nd_ + s) = 1.0;
  qp_ = QpProblem{};
  qp_.name = "mpc_condensed";
  qp_.P = QpMatrix(Eigen::MatrixXd(Eigen::MatrixXd::Zero(nz, nz)));
  qp_.A = QpMatrix(std::move(A));
  qp_.q.setZero(nz);
  qp_.l.setZero(nrows);
  qp_.u.setZero(nrows);
  for (int s = 0; s < ns; ++s) {
    qp_.l(row_s_ + s) = 0.0;
    qp_.u(row_s_ + s) = kInf;
  }

  // Warm-start shift maps.
  var_shift_.resize(nz);
  for (int b = 0; b < nb; ++b) {
    for (int j = 0; j < nu; ++j)
      var_shift_[b * nu + j] = b + 1 < nb ? (b + 1) * nu + j : -1;
  }
  for (int s = 0; s < ns; ++s) var_shift_[nd_ + s] = nd_ + L.slack_shift[s];
  row_shift_ = mpc_internal::RowShiftMap(L, {}, row_s_);

  is_setup_ = true;
  UpdateModelParts();
  UpdateVectorParts(data);
}

void CondensedMpcBuilder::CheckSizes(const MpcStepData& data) const {
  mpc_internal::CheckStepData("CondensedMpcBuilder", is_setup_, problem_, data,
                              models_.size());
}

bool CondensedMpcBuilder::Update(const MpcStepData& data) {
  CheckSizes(data);
  const bool changed = mpc_internal::RefreshModels(data, &models_);
  if (changed) UpdateModelParts();
  u_prev_ = data.u_prev;
  UpdateVectorParts(data);
  return changed;
}

void CondensedMpcBuilder::UpdateModelParts() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nu = L.nu, ny = L.ny;
  phi_.setIdentity();
  psi_.setZero();
  gam_.setZero();
  for (int i = 0; i < p; ++i) {
    const MpcStageModel& m = models_.size() == 1 ? models_.front() : models_[i];
    // x_{i+1} = A_i x_i + B_i (u_{−1} + Σ_{b ≤ block(i)} Δu_b).
    phi_next_.noalias() = m.A * phi_;
    psi_next_.noalias() = m.A * psi_;
    psi_next_ += m.Bu;
    gam_next_.noalias() = m.A * gam_;
    for (int b = 0; b <= L.block_of_stage[i]; ++b)
      gam_next_.middleCols(b * nu, nu) += m.Bu;
    phi_.swap(phi_next_);
    psi_.swap(psi_next_);
    gam_.swap(gam_next_);
    sx_.middleRows(i * ny, ny).noalias() = m.C * phi_;
    su1_.middleRows(i * ny, ny).noalias() = m.C * psi_;
    su_.middleRows(i * ny, ny).noalias() = m.C * gam_;
  }
  wsu_.noalias() = wy2_.asDiagonal() * su_;
  Eigen::MatrixXd& P = MutableDense(qp_.P);
  auto pdd = P.topLeftCorner(nd_, nd_);
  pdd = hc_;
  pdd.noalias() += su_.transpose() * wsu_;
  pdd *= 2.0;
  for (int s = 0; s < L.ns; ++s) P(nd_ + s, nd_ + s) = 2.0 * problem_.slack_weight;
  Eigen::MatrixXd& A = MutableDense(qp_.A);
  for (std::size_t r = 0; r < L.y_rows.size(); ++r) {
    const mpc_internal::OutputBoundRow& row = L.y_rows[r];
    A.row(row_y_ + r).head(nd_) = su_.row(row.stage * ny + row.output);
  }
}

void CondensedMpcBuilder::UpdateVectorParts(const MpcStepData& data) {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nu = L.nu, ny = L.ny;
  // Measured-disturbance response Y_v (the H_V term of eq. 21).
  if (L.nv > 0) {
    xv_.setZero();
    for (int i = 0; i < p; ++i) {
      const MpcStageModel& m = StageModel(data, i);
      xv_next_.noalias() = m.A * xv_;
      xv_next_.noalias() += m.Bv * StageColumn(data.v, i);
      xv_.swap(xv_next_);
      y_v_.segment(i * ny, ny).noalias() = m.C * xv_;
      y_v_.segment(i * ny, ny).noalias() += m.Dv * StageColumn(data.v, i + 1);
    }
  }
  y_free_.noalias() = sx_ * data.x0;
  y_free_.noalias() += su1_ * data.u_prev;
  if (L.nv > 0) y_free_ += y_v_;
  for (int i = 0; i < p; ++i) {
    err_.segment(i * ny, ny) = y_free_.segment(i * ny, ny) - StageColumn(data.y_ref, i);
  }
  // q = 2 (S_uᵀ W_y² (Y_free − R) + Σ_i T_iᵀ W_u,i² (u_{−1} − u^r_i)); r = J(Δu = 0).
  qp_.q.head(nd_).noalias() = 2.0 * (wsu_.transpose() * err_);
  double r = err_.dot(wy2_.cwiseProduct(err_));
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < nu; ++j) {
      const double w = Weight(problem_.input_weight, j, i);
      const double e = data.u_prev(j) - Ref(data.u_ref, j, i);
      r += w * w * e * e;
      for (int b = 0; b <= L.block_of_stage[i]; ++b) qp_.q(b * nu + j) += 2.0 * w * w * e;
    }
  }
  for (int s = 0; s < L.ns; ++s) qp_.q(nd_ + s) = problem_.slack_linear_weight;
  qp_.r = r;
  for (std::size_t k = 0; k < L.u_rows.size(); ++k) {
    const int j = L.u_rows[k].channel;
    qp_.l(row_u_ + k) = L.u_lo(j) - data.u_prev(j);
    qp_.u(row_u_ + k) = L.u_hi(j) - data.u_prev(j);
  }
  for (std::size_t k = 0; k < L.du_rows.size(); ++k) {
    const int j = L.du_rows[k].channel;
    qp_.l(row_du_ + k) = L.du_lo(j);
    qp_.u(row_du_ + k) = L.du_hi(j);
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    const mpc_internal::OutputBoundRow& row = L.y_rows[k];
    const double free = y_free_(row.stage * ny + row.output);
    if (row.upper) {
      qp_.l(row_y_ + k) = -kInf;
      qp_.u(row_y_ + k) = L.y_hi(row.output) - free;
    } else {
      qp_.l(row_y_ + k) = L.y_lo(row.output) - free;
      qp_.u(row_y_ + k) = kInf;
    }
  }
}

void CondensedMpcBuilder::ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nu = L.nu, ny = L.ny;
  if (z.size() != qp_.n()) {
    throw std::invalid_argument("CondensedMpcBuilder::ExtractPlan: z has size " +
                                std::to_string(z.size()) + ", expected " +
                                std::to_string(qp_.n()));
  }
  plan->u.resize(nu, p);
  plan->du.resize(nu, p);
  plan->y.resize(ny, p);
  plan->slack.resize(L.ns);
  plan->du.setZero();
  for (int b = 0; b < L.nb; ++b) plan->du.col(L.block_start[b]) = z.segment(b * nu, nu);
  plan->u.col(0) = u_prev_ + plan->du.col(0);
  for (int i = 1; i < p; ++i) plan->u.col(i) = plan->u.col(i - 1) + plan->du.col(i);
  ystack_ = y_free_;
  ystack_.noalias() += su_ * z.head(nd_);
  for (int i = 0; i < p; ++i) plan->y.col(i) = ystack_.segment(i * ny, ny);
  plan->slack = z.tail(L.ns);
  plan->max_slack = L.ns > 0 ? std::max(0.0, plan->slack.maxCoeff()) : 0.0;
  pz_.noalias() = qp_.P.dense() * z;
  plan->cost = 0.5 * z.dot(pz_) + qp_.q.dot(z) + qp_.r;
}

void CondensedMpcBuilder::ShiftSolution(const Eigen::VectorXd& z,
                                        const Eigen::VectorXd& y, Eigen::VectorXd* z_next,
                                        Eigen::VectorXd* y_next) const {
  if (z.size() == qp_.n()) {
    z_next->resize(z.size());
    for (int k = 0; k < z.size(); ++k) {
      (*z_next)(k) = var_shift_[k] >= 0 ? z(var_shift_[k]) : 0.0;
    }
  } else {
    z_next->resize(0);
  }
  if (y.size() == qp_.m()) {
    y_next->resize(y.size());
    for (int k = 0; k < y.size(); ++k) (*y_next)(k) = y(row_shift_[k]);
  } else {
    y_next->resize(0);
  }
}

}  // namespace ampc
