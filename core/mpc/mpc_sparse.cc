#include "ampc/core/mpc/mpc_sparse.h"

#include <array>
#include <utility>
#include <vector>

namespace ampc {

using mpc_internal::MutableSparse;
using mpc_internal::Ref;
using mpc_internal::SparseSlot;
using mpc_internal::StageColumn;
using mpc_internal::StageModel;
using mpc_internal::Weight;

namespace {

using Triplet = Eigen::Triplet<double, int>;

// Shift keys (group 0, stage, state) of the dynamics rows, stage by stage.
std::vector<std::array<int, 4>> DynamicsRowKeys(int p, int nx) {
  std::vector<std::array<int, 4>> keys;
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) keys.push_back({0, i, r, 0});
  }
  return keys;
}

}  // namespace

void SparseMpcBuilder::Build() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny, nb = L.nb, ns = L.ns;

  // Variable layout, stage by stage.
  move_off_.assign(nb, 0);
  x_off_.assign(p, 0);
  slack_off_.assign(ns, 0);
  int n = 0;
  for (int i = 0; i < p; ++i) {
    const int b = L.block_of_stage[i];
    if (L.block_start[b] == i) {
      move_off_[b] = n;
      n += nu;
    }
    x_off_[i] = n;
    n += nx;
    for (int s = 0; s < ns; ++s) {
      if (L.slack_stage[s] == i) slack_off_[s] = n++;
    }
  }
  for (int s = 0; s < ns; ++s) {
    if (L.slack_stage[s] < 0) slack_off_[s] = n++;
  }
  const int m = SetRowOffsets(p * nx);

  // Pattern of A (values filled by UpdateModelParts).
  std::vector<Triplet> ta;
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) {
      ta.emplace_back(i * nx + r, x_off_[i] + r, 1.0);
      if (i > 0) {
        for (int c = 0; c < nx; ++c) ta.emplace_back(i * nx + r, x_off_[i - 1] + c, 0.0);
      }
      for (int c = 0; c < nu; ++c) {
        ta.emplace_back(i * nx + r, move_off_[L.block_of_stage[i]] + c, 0.0);
      }
    }
  }
  for (std::size_t k = 0; k < L.u_rows.size(); ++k) {
    ta.emplace_back(row_u_ + k, move_off_[L.u_rows[k].block] + L.u_rows[k].channel, 1.0);
  }
  for (std::size_t k = 0; k < L.du_rows.size(); ++k) {
    const int b = L.du_rows[k].block, j = L.du_rows[k].channel;
    ta.emplace_back(row_du_ + k, move_off_[b] + j, 1.0);
    if (b > 0) ta.emplace_back(row_du_ + k, move_off_[b - 1] + j, -1.0);
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    for (int c = 0; c < nx; ++c) {
      ta.emplace_back(row_y_ + k, x_off_[L.y_rows[k].stage] + c, 0.0);
    }
  }
  ForEachSlackEntry(
      [&ta](int row, int col, double value) { ta.emplace_back(row, col, value); });
  SparseMatrixd A(m, n);
  A.setFromTriplets(ta.begin(), ta.end());
  A.makeCompressed();

  // Pattern and constant values of P: input (Δu, u) weights and slacks.
  std::vector<Triplet> tp;
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) {
      for (int c = 0; c < nx; ++c) tp.emplace_back(x_off_[i] + r, x_off_[i] + c, 0.0);
    }
  }
  for (int b = 0; b < nb; ++b) {
    for (int j = 0; j < nu; ++j) {
      double h = 0.0;
      for (int i = 0; i < p; ++i) {
        if (L.block_of_stage[i] == b) {
          const double w = Weight(problem_.input_weight, j, i);
          h += w * w;
        }
      }
      const double wd = Weight(problem_.input_rate_weight, j, L.block_start[b]);
      h += wd * wd;
      if (b + 1 < nb) {
        const double wn = Weight(problem_.input_rate_weight, j, L.block_start[b + 1]);
        h += wn * wn;
        tp.emplace_back(move_off_[b] + j, move_off_[b + 1] + j, -2.0 * wn * wn);
        tp.emplace_back(move_off_[b + 1] + j, move_off_[b] + j, -2.0 * wn * wn);
      }
      tp.emplace_back(move_off_[b] + j, move_off_[b] + j, 2.0 * h);
    }
  }
  for (int s = 0; s < ns; ++s) {
    tp.emplace_back(slack_off_[s], slack_off_[s], 2.0 * problem_.slack_weight);
  }
  SparseMatrixd P(n, n);
  P.setFromTriplets(tp.begin(), tp.end());
  P.makeCompressed();

  // Value slots of the model-dependent entries.
  slot_a_.assign(static_cast<std::size_t>(p) * nx * nx, -1);
  slot_b_.assign(static_cast<std::size_t>(p) * nx * nu, -1);
  slot_p_.assign(static_cast<std::size_t>(p) * nx * nx, -1);
  slot_c_.assign(L.y_rows.size() * nx, -1);
  for (int i = 0; i < p; ++i) {
    for (int c = 0; c < nx; ++c) {
      for (int r = 0; r < nx; ++r) {
        const std::size_t k = (static_cast<std::size_t>(i) * nx + c) * nx + r;
        if (i > 0) slot_a_[k] = SparseSlot(A, i * nx + r, x_off_[i - 1] + c);
        slot_p_[k] = SparseSlot(P, x_off_[i] + r, x_off_[i] + c);
      }
    }
    for (int c = 0; c < nu; ++c) {
      for (int r = 0; r < nx; ++r) {
        slot_b_[(static_cast<std::size_t>(i) * nu + c) * nx + r] =
            SparseSlot(A, i * nx + r, move_off_[L.block_of_stage[i]] + c);
      }
    }
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    for (int c = 0; c < nx; ++c) {
      slot_c_[k * nx + c] =
          SparseSlot(A, row_y_ + static_cast<int>(k), x_off_[L.y_rows[k].stage] + c);
    }
  }

  StartQp(std::move(P), std::move(A));
  wc_.setZero(ny, nx);
  ctwc_.setZero(nx, nx);
  w2_.setZero(ny);
  tmp_y_.setZero(ny);
  tmp_x_.setZero(nx);

  // Warm start: u_b ← u_{b+1}, x_{i+1} ← x_{i+2}, the last repeated.
  SetShiftMaps(n, /*repeat_last_move=*/true, DynamicsRowKeys(p, nx));
  ShiftRuns(x_off_, nx, /*repeat_last=*/true);
}

void SparseMpcBuilder::UpdateModelParts() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  double* a = MutableSparse(qp_.A).valuePtr();
  double* pv = MutableSparse(qp_.P).valuePtr();
  for (int i = 0; i < p; ++i) {
    const MpcStageModel& md = model(i);
    for (int c = 0; c < nx; ++c) {
      for (int r = 0; r < nx; ++r) {
        const std::size_t k = (static_cast<std::size_t>(i) * nx + c) * nx + r;
        if (i > 0) a[slot_a_[k]] = -md.A(r, c);
      }
    }
    for (int c = 0; c < nu; ++c) {
      for (int r = 0; r < nx; ++r) {
        a[slot_b_[(static_cast<std::size_t>(i) * nu + c) * nx + r]] = -md.Bu(r, c);
      }
    }
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem_.output_weight, j, i);
      w2_(j) = w * w;
    }
    wc_.noalias() = w2_.asDiagonal() * md.C;
    ctwc_.noalias() = md.C.transpose() * wc_;
    for (int c = 0; c < nx; ++c) {
      for (int r = 0; r < nx; ++r) {
        pv[slot_p_[(static_cast<std::size_t>(i) * nx + c) * nx + r]] = 2.0 * ctwc_(r, c);
      }
    }
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    const int i = L.y_rows[k].stage;
    const MpcStageModel& md = model(i);
    for (int c = 0; c < nx; ++c) a[slot_c_[k * nx + c]] = md.C(L.y_rows[k].output, c);
  }
}

void SparseMpcBuilder::UpdateVectorParts(const MpcStepData& data) {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  v_ = data.v;  // for ExtractPlan
  qp_.q.setZero();
  double r = 0.0;
  // Dynamics right-hand sides.
  for (int i = 0; i < p; ++i) {
    const MpcStageModel& md = StageModel(data, i);
    auto rhs = qp_.l.segment(i * nx, nx);
    if (L.nv > 0) {
      rhs.noalias() = md.Bv * StageColumn(data.v, i);
    } else {
      rhs.setZero();
    }
    if (i == 0) rhs.noalias() += md.A * data.x0;
    qp_.u.segment(i * nx, nx) = rhs;
    // Output cost: ‖W (C x + Dv v − r)‖² → q_x = 2 Cᵀ W² (Dv v − r).
    tmp_y_ = -StageColumn(data.y_ref, i);
    if (L.nv > 0) tmp_y_.noalias() += md.Dv * StageColumn(data.v, i + 1);
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem_.output_weight, j, i);
      r += w * w * tmp_y_(j) * tmp_y_(j);
      tmp_y_(j) *= 2.0 * w * w;
    }
    qp_.q.segment(x_off_[i], nx).noalias() = md.C.transpose() * tmp_y_;
    // Input cost on the block's input: ‖W_u (u_b − u^r_i)‖².
    const int b = L.block_of_stage[i];
    for (int j = 0; j < nu; ++j) {
      const double w = Weight(problem_.input_weight, j, i);
      const double ur = Ref(data.u_ref, j, i);
      qp_.q(move_off_[b] + j) -= 2.0 * w * w * ur;
      r += w * w * ur * ur;
    }
  }
  // Δu cost of the first move: ‖W_Δu (u_0 − u_{−1})‖².
  for (int j = 0; j < nu; ++j) {
    const double w = Weight(problem_.input_rate_weight, j, 0);
    qp_.q(move_off_[0] + j) -= 2.0 * w * w * data.u_prev(j);
    r += w * w * data.u_prev(j) * data.u_prev(j);
  }
  for (int s = 0; s < L.ns; ++s) qp_.q(slack_off_[s]) = problem_.slack_linear_weight;
  qp_.r = r;
  // The u rows hold u_b, the Δu rows u_b − u_{b−1}: for b = 0 that is Δu_0 + u_{−1}
  // (offset −u_{−1}).
  SetInputBounds([](const mpc_internal::InputBoundRow&) { return 0.0; },
                 [&data](const mpc_internal::InputBoundRow& row) {
                   return -(row.block == 0 ? data.u_prev(row.channel) : 0.0);
                 });
  // The output rows hold C_i x_{i+1} (± ε): y minus D_v v.
  SetOutputBounds([&](const mpc_internal::OutputBoundRow& row) {
    if (L.nv == 0) return 0.0;
    return StageModel(data, row.stage)
        .Dv.row(row.output)
        .dot(StageColumn(data.v, row.stage + 1));
  });
}

void SparseMpcBuilder::ReadPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu;
  for (int i = 0; i < p; ++i) {
    const int b = L.block_of_stage[i];
    plan->u.col(i) = z.segment(move_off_[b], nu);
    if (L.block_start[b] == i) {
      if (b == 0) {
        plan->du.col(i) = plan->u.col(i) - u_prev_;
      } else {
        plan->du.col(i) = plan->u.col(i) - z.segment(move_off_[b - 1], nu);
      }
    }
    const MpcStageModel& md = model(i);
    plan->y.col(i).noalias() = md.C * z.segment(x_off_[i], nx);
    if (L.nv > 0) plan->y.col(i).noalias() += md.Dv * StageColumn(v_, i + 1);
  }
}

}  // namespace ampc
