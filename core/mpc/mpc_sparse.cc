#include "ampc/core/mpc/mpc_sparse.h"

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace ampc {

using mpc_internal::MutableSparse;
using mpc_internal::Ref;
using mpc_internal::SparseSlot;
using mpc_internal::StageColumn;
using mpc_internal::StageModel;
using mpc_internal::Weight;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using Triplet = Eigen::Triplet<double, int>;

}  // namespace

void SparseMpcBuilder::Setup(const MpcProblem& problem, const MpcStepData& data) {
  problem.Validate();
  data.Validate(problem);
  problem_ = problem;
  layout_ = mpc_internal::MakeLayout(problem);
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny, nb = L.nb, ns = L.ns;

  // Variable layout, stage by stage.
  u_off_.assign(nb, 0);
  x_off_.assign(p, 0);
  s_off_.assign(ns, 0);
  int n = 0;
  for (int i = 0; i < p; ++i) {
    const int b = L.block_of_stage[i];
    if (L.block_start[b] == i) {
      u_off_[b] = n;
      n += nu;
    }
    x_off_[i] = n;
    n += nx;
    for (int s = 0; s < ns; ++s) {
      if (L.slack_stage[s] == i) s_off_[s] = n++;
    }
  }
  for (int s = 0; s < ns; ++s) {
    if (L.slack_stage[s] < 0) s_off_[s] = n++;
  }
  row_u_ = p * nx;
  row_du_ = row_u_ + static_cast<int>(L.u_rows.size());
  row_y_ = row_du_ + static_cast<int>(L.du_rows.size());
  row_s_ = row_y_ + static_cast<int>(L.y_rows.size());
  const int m = row_s_ + ns;

  // Pattern of A (values filled by UpdateModelParts).
  std::vector<Triplet> ta;
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) {
      ta.emplace_back(i * nx + r, x_off_[i] + r, 1.0);
      if (i > 0) {
        for (int c = 0; c < nx; ++c) ta.emplace_back(i * nx + r, x_off_[i - 1] + c, 0.0);
      }
      for (int c = 0; c < nu; ++c) {
        ta.emplace_back(i * nx + r, u_off_[L.block_of_stage[i]] + c, 0.0);
      }
    }
  }
  for (std::size_t k = 0; k < L.u_rows.size(); ++k) {
    ta.emplace_back(row_u_ + k, u_off_[L.u_rows[k].block] + L.u_rows[k].channel, 1.0);
  }
  for (std::size_t k = 0; k < L.du_rows.size(); ++k) {
    const int b = L.du_rows[k].block, j = L.du_rows[k].channel;
    ta.emplace_back(row_du_ + k, u_off_[b] + j, 1.0);
    if (b > 0) ta.emplace_back(row_du_ + k, u_off_[b - 1] + j, -1.0);
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    const mpc_internal::OutputBoundRow& row = L.y_rows[k];
    for (int c = 0; c < nx; ++c) ta.emplace_back(row_y_ + k, x_off_[row.stage] + c, 0.0);
    if (row.slack >= 0) {
      ta.emplace_back(row_y_ + k, s_off_[row.slack], row.upper ? -1.0 : 1.0);
    }
  }
  for (int s = 0; s < ns; ++s) ta.emplace_back(row_s_ + s, s_off_[s], 1.0);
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
          const double w = Weight(problem.input_weight, j, i);
          h += w * w;
        }
      }
      const double wd = Weight(problem.input_rate_weight, j, L.block_start[b]);
      h += wd * wd;
      if (b + 1 < nb) {
        const double wn = Weight(problem.input_rate_weight, j, L.block_start[b + 1]);
        h += wn * wn;
        tp.emplace_back(u_off_[b] + j, u_off_[b + 1] + j, -2.0 * wn * wn);
        tp.emplace_back(u_off_[b + 1] + j, u_off_[b] + j, -2.0 * wn * wn);
      }
      tp.emplace_back(u_off_[b] + j, u_off_[b] + j, 2.0 * h);
    }
  }
  for (int s = 0; s < ns; ++s) {
    tp.emplace_back(s_off_[s], s_off_[s], 2.0 * problem.slack_weight);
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
            SparseSlot(A, i * nx + r, u_off_[L.block_of_stage[i]] + c);
      }
    }
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    for (int c = 0; c < nx; ++c) {
      slot_c_[k * nx + c] =
          SparseSlot(A, row_y_ + static_cast<int>(k), x_off_[L.y_rows[k].stage] + c);
    }
  }

  qp_ = QpProblem{};
  qp_.name = "mpc_sparse";
  qp_.P = QpMatrix(std::move(P));
  qp_.A = QpMatrix(std::move(A));
  qp_.q.setZero(n);
  qp_.l.setZero(m);
  qp_.u.setZero(m);
  for (int s = 0; s < ns; ++s) {
    qp_.l(row_s_ + s) = 0.0;
    qp_.u(row_s_ + s) = kInf;
  }
  models_ = data.models;
  u_prev_ = data.u_prev;
  v_ = data.v;
  wc_.setZero(ny, nx);
  ctwc_.setZero(nx, nx);
  w2_.setZero(ny);
  tmp_y_.setZero(ny);
  tmp_x_.setZero(nx);
  pz_.setZero(n);

  // Warm-start shift maps: u_b ← u_{b+1}, x_{i+1} ← x_{i+2}, the last repeated.
  var_shift_.resize(n);
  for (int b = 0; b < nb; ++b) {
    for (int j = 0; j < nu; ++j) {
      var_shift_[u_off_[b] + j] = b + 1 < nb ? u_off_[b + 1] + j : u_off_[b] + j;
    }
  }
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) {
      var_shift_[x_off_[i] + r] = i + 1 < p ? x_off_[i + 1] + r : x_off_[i] + r;
    }
  }
  for (int s = 0; s < ns; ++s) var_shift_[s_off_[s]] = s_off_[L.slack_shift[s]];
  std::vector<std::array<int, 4>> keys;
  for (int i = 0; i < p; ++i) {
    for (int r = 0; r < nx; ++r) keys.push_back({0, i, r, 0});
  }
  row_shift_ = mpc_internal::RowShiftMap(L, std::move(keys), row_s_);

  is_setup_ = true;
  UpdateModelParts();
  UpdateVectorParts(data);
}

void SparseMpcBuilder::CheckSizes(const MpcStepData& data) const {
  mpc_internal::CheckStepData("SparseMpcBuilder", is_setup_, problem_, data,
                              models_.size());
}

bool SparseMpcBuilder::Update(const MpcStepData& data) {
  CheckSizes(data);
  const bool changed = mpc_internal::RefreshModels(data, &models_);
  if (changed) UpdateModelParts();
  u_prev_ = data.u_prev;
  v_ = data.v;
  UpdateVectorParts(data);
  return changed;
}

void SparseMpcBuilder::UpdateModelParts() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  double* a = MutableSparse(qp_.A).valuePtr();
  double* pv = MutableSparse(qp_.P).valuePtr();
  for (int i = 0; i < p; ++i) {
    const MpcStageModel& md = models_.size() == 1 ? models_.front() : models_[i];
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
    const MpcStageModel& md = models_.size() == 1 ? models_.front() : models_[i];
    for (int c = 0; c < nx; ++c) a[slot_c_[k * nx + c]] = md.C(L.y_rows[k].output, c);
  }
}

void SparseMpcBuilder::UpdateVectorParts(const MpcStepData& data) {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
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
      qp_.q(u_off_[b] + j) -= 2.0 * w * w * ur;
      r += w * w * ur * ur;
    }
  }
  // Δu cost of the first move: ‖W_Δu (u_0 − u_{−1})‖².
  for (int j = 0; j < nu; ++j) {
    const double w = Weight(problem_.input_rate_weight, j, 0);
    qp_.q(u_off_[0] + j) -= 2.0 * w * w * data.u_prev(j);
    r += w * w * data.u_prev(j) * data.u_prev(j);
  }
  for (int s = 0; s < L.ns; ++s) qp_.q(s_off_[s]) = problem_.slack_linear_weight;
  qp_.r = r;
  for (std::size_t k = 0; k < L.u_rows.size(); ++k) {
    const int j = L.u_rows[k].channel;
    qp_.l(row_u_ + k) = L.u_lo(j);
    qp_.u(row_u_ + k) = L.u_hi(j);
  }
  for (std::size_t k = 0; k < L.du_rows.size(); ++k) {
    const int j = L.du_rows[k].channel;
    const double shift = L.du_rows[k].block == 0 ? data.u_prev(j) : 0.0;
    qp_.l(row_du_ + k) = L.du_lo(j) + shift;
    qp_.u(row_du_ + k) = L.du_hi(j) + shift;
  }
  for (std::size_t k = 0; k < L.y_rows.size(); ++k) {
    const mpc_internal::OutputBoundRow& row = L.y_rows[k];
    double offset = 0.0;
    if (L.nv > 0) {
      offset = StageModel(data, row.stage)
                   .Dv.row(row.output)
                   .dot(StageColumn(data.v, row.stage + 1));
    }
    if (row.upper) {
      qp_.l(row_y_ + k) = -kInf;
      qp_.u(row_y_ + k) = L.y_hi(row.output) - offset;
    } else {
      qp_.l(row_y_ + k) = L.y_lo(row.output) - offset;
      qp_.u(row_y_ + k) = kInf;
    }
  }
}

void SparseMpcBuilder::ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  if (z.size() != qp_.n()) {
    throw std::invalid_argument("SparseMpcBuilder::ExtractPlan: z has size " +
                                std::to_string(z.size()) + ", expected " +
                                std::to_string(qp_.n()));
  }
  plan->u.resize(nu, p);
  plan->du.resize(nu, p);
  plan->y.resize(ny, p);
  plan->slack.resize(L.ns);
  plan->du.setZero();
  for (int i = 0; i < p; ++i) {
    const int b = L.block_of_stage[i];
    plan->u.col(i) = z.segment(u_off_[b], nu);
    if (L.block_start[b] == i) {
      if (b == 0) {
        plan->du.col(i) = plan->u.col(i) - u_prev_;
      } else {
        plan->du.col(i) = plan->u.col(i) - z.segment(u_off_[b - 1], nu);
      }
    }
    const MpcStageModel& md = models_.size() == 1 ? models_.front() : models_[i];
    plan->y.col(i).noalias() = md.C * z.segment(x_off_[i], nx);
    if (L.nv > 0) plan->y.col(i).noalias() += md.Dv * StageColumn(v_, i + 1);
  }
  for (int s = 0; s < L.ns; ++s) plan->slack(s) = z(s_off_[s]);
  plan->max_slack = L.ns > 0 ? std::max(0.0, plan->slack.maxCoeff()) : 0.0;
  pz_.noalias() = qp_.P.sparse() * z;
  plan->cost = 0.5 * z.dot(pz_) + qp_.q.dot(z) + qp_.r;
}

void SparseMpcBuilder::ShiftSolution(const Eigen::VectorXd& z, const Eigen::VectorXd& y,
                                     Eigen::VectorXd* z_next,
                                     Eigen::VectorXd* y_next) const {
  if (z.size() == qp_.n()) {
    z_next->resize(z.size());
    for (int k = 0; k < z.size(); ++k) (*z_next)(k) = z(var_shift_[k]);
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
