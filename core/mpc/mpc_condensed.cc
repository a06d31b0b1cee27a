#include "ampc/core/mpc/mpc_condensed.h"

#include <algorithm>
#include <utility>

#include "ampc/common/interrupt.h"

namespace ampc {

using mpc_internal::MutableDense;
using mpc_internal::Ref;
using mpc_internal::StageColumn;
using mpc_internal::StageModel;
using mpc_internal::Weight;

void CondensedMpcBuilder::Build() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny, nb = L.nb, ns = L.ns;
  nd_ = nb * nu;
  const int nz = nd_ + ns;
  move_off_.resize(nb);
  for (int b = 0; b < nb; ++b) move_off_[b] = b * nu;
  slack_off_.resize(ns);
  for (int s = 0; s < ns; ++s) slack_off_[s] = nd_ + s;
  const int nrows = SetRowOffsets(0);

  sx_.setZero(p * ny, nx);
  su1_.setZero(p * ny, nu);
  su_.setZero(p * ny, nd_);
  phi_.setZero(nx, nx);
  psi_.setZero(nx, nu);
  gam_.setZero(nx, nd_);
  phi_next_ = phi_;
  psi_next_ = psi_;
  gam_next_ = gam_;
  ca_.setZero(ny, nx);
  ca_next_.setZero(ny, nx);
  markov_.setZero(ny, (p + 1) * nu);
  xv_.setZero(nx);
  xv_next_.setZero(nx);
  y_v_.setZero(p * ny);
  y_free_.setZero(p * ny);
  err_.setZero(p * ny);
  wsu_.setZero(p * ny, nd_);
  ystack_.setZero(p * ny);
  wy2_.resize(p * ny);
  for (int i = 0; i < p; ++i) {
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem_.output_weight, j, i);
      wy2_(i * ny + j) = w * w;
    }
  }

  // Constant Hessian part: Σ_i T_iᵀ W_u,i² T_i + W_Δu² on the blocks' first moves.
  hc_.setZero(nd_, nd_);
  for (int b = 0; b < nb; ++b) {
    ThrowIfInterrupted();  // O(m² p) over the horizons: polled once per block row
    for (int c = 0; c < nb; ++c) {
      for (int j = 0; j < nu; ++j) {
        double h = 0.0;
        for (int i = 0; i < p; ++i) {
          if (L.block_of_stage[i] >= std::max(b, c)) {
            const double w = Weight(problem_.input_weight, j, i);
            h += w * w;
          }
        }
        if (b == c) {
          const double w = Weight(problem_.input_rate_weight, j, L.block_start[b]);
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
  ForEachSlackEntry([&A](int row, int col, double value) { A(row, col) = value; });
  StartQp(Eigen::MatrixXd(Eigen::MatrixXd::Zero(nz, nz)), std::move(A));

  // Warm start: Δu_b ← Δu_{b+1}, the last move zero.
  SetShiftMaps(nz, /*repeat_last_move=*/false, {});
}

void CondensedMpcBuilder::UpdateModelParts() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nu = L.nu, ny = L.ny;
  if (models_.size() == 1) {
    // One model for every stage: S_x, S_{u−1} and S_u from the rows C A^k and the
    // cumulative Markov parameters G_k = Σ_{l<k} C A^l B (ny·nx² + ny·nx·nu flops a
    // stage instead of the nx³ of the state recursion below):
    // S_x(i) = C A^{i+1}, S_{u−1}(i) = G_{i+1}, S_u(i, b) = G_{i−start_b+1} (i ≥
    // start_b).
    const MpcStageModel& m = models_.front();
    ca_ = m.C;
    markov_.leftCols(nu).setZero();  // G_0
    const int nx = L.nx;
    for (int i = 0; i < p; ++i) {
      // G_{i+1} = G_i + (C A^i) B and C A^{i+1}, as plain loops (tiny sizes).
      for (int c = 0; c < nu; ++c) {
        for (int r = 0; r < ny; ++r) {
          double g = markov_(r, i * nu + c);
          for (int k = 0; k < nx; ++k) g += ca_(r, k) * m.Bu(k, c);
          markov_(r, (i + 1) * nu + c) = g;
        }
      }
      for (int c = 0; c < nx; ++c) {
        for (int r = 0; r < ny; ++r) {
          double h = 0.0;
          for (int k = 0; k < nx; ++k) h += ca_(r, k) * m.A(k, c);
          ca_next_(r, c) = h;
        }
      }
      ca_.swap(ca_next_);
      sx_.middleRows(i * ny, ny) = ca_;
      su1_.middleRows(i * ny, ny) = markov_.middleCols((i + 1) * nu, nu);
    }
    for (int b = 0; b < L.nb; ++b) {
      const int start = L.block_start[b];
      for (int i = 0; i < p; ++i) {
        auto block = su_.block(i * ny, b * nu, ny, nu);
        if (i < start) {
          block.setZero();
        } else {
          block = markov_.middleCols((i - start + 1) * nu, nu);
        }
      }
    }
  } else {
    phi_.setIdentity();
    psi_.setZero();
    gam_.setZero();
    for (int i = 0; i < p; ++i) {
      const MpcStageModel& m = model(i);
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
  // The u rows hold u − u_{−1} (the moves summed), the Δu rows the moves themselves.
  SetInputBounds(
      [&data](const mpc_internal::InputBoundRow& row) {
        return data.u_prev(row.channel);
      },
      [](const mpc_internal::InputBoundRow&) { return 0.0; });
  // The output rows hold S_u Δu (± ε): y minus the free response.
  SetOutputBounds([this, ny](const mpc_internal::OutputBoundRow& row) {
    return y_free_(row.stage * ny + row.output);
  });
}

void CondensedMpcBuilder::ReadPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nu = L.nu, ny = L.ny;
  for (int b = 0; b < L.nb; ++b) plan->du.col(L.block_start[b]) = z.segment(b * nu, nu);
  plan->u.col(0) = u_prev_ + plan->du.col(0);
  for (int i = 1; i < p; ++i) plan->u.col(i) = plan->u.col(i - 1) + plan->du.col(i);
  ystack_ = y_free_;
  ystack_.noalias() += su_ * z.head(nd_);
  for (int i = 0; i < p; ++i) plan->y.col(i) = ystack_.segment(i * ny, ny);
}

}  // namespace ampc
