#include "ampc/core/mpc/mpc_stagewise.h"

#include <array>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace ampc {

using mpc_internal::Ref;
using mpc_internal::StageColumn;
using mpc_internal::StageModel;
using mpc_internal::Weight;

void StagewiseMpcBuilder::Setup(const MpcProblem& problem, const MpcStepData& data) {
  problem.Validate();
  data.Validate(problem);
  mpc_internal::MpcLayout layout = mpc_internal::MakeLayout(problem);
  if (layout.ns > 0 && problem.slack_mode != MpcSlackMode::kPerConstraint) {
    throw std::invalid_argument(
        std::string("StagewiseMpcBuilder: slack_mode ") +
        (problem.slack_mode == MpcSlackMode::kPerOutput ? "per_output" : "single") +
        " shares one slack between stages, which the stage-wise form cannot hold "
        "(each row and variable belongs to one stage); use slack_mode per_constraint "
        "or the sparse or condensed formulation");
  }
  is_setup_ = false;
  problem_ = problem;
  layout_ = std::move(layout);
  models_ = data.models;
  u_prev_ = data.u_prev;
  v_ = data.v;
  Build();
  WriteModelParts();
  WriteVectorParts(data);
  qp_ = sqp_.ToQpProblem();
  qp_.name = "mpc_stagewise";

  // Offsets in z and the warm-start maps, from the flattened structure.
  const mpc_internal::MpcLayout& L = layout_;
  const QpStageStructure& st = *qp_.stages;
  const int p = L.p, nu = L.nu, nxa = L.nx + L.nu;
  move_off_.assign(L.nb, 0);
  for (int b = 0; b < L.nb; ++b) move_off_[b] = st.u_offset[L.block_start[b]];
  slack_off_.assign(L.ns, 0);
  for (int s = 0; s < L.ns; ++s) {
    slack_off_[s] = st.u_offset[L.slack_stage[s]] + slack_col_[s];
  }
  var_shift_.assign(qp_.n(), -1);
  for (int k = 1; k <= p; ++k) {
    const int from = st.x_offset[k < p ? k + 1 : k];
    for (int r = 0; r < nxa; ++r) var_shift_[st.x_offset[k] + r] = from + r;
  }
  for (int b = 0; b < L.nb; ++b) {
    const int from = move_off_[b + 1 < L.nb ? b + 1 : b];
    for (int j = 0; j < nu; ++j) var_shift_[move_off_[b] + j] = from + j;
  }
  for (int s = 0; s < L.ns; ++s) var_shift_[slack_off_[s]] = slack_off_[L.slack_shift[s]];
  // Rows: keys (kind, stage or block, channel, side) shifted by ShiftMap; the slack
  // bound rows take the row of the slack they shift from.
  std::vector<std::array<int, 4>> keys(qp_.m());
  std::vector<int> slack_row(L.ns, 0);
  for (int k = 0; k < p; ++k) {
    const int b = L.block_of_stage[k];
    int row = st.bound_row[k];
    if (u_bounds_[k] != 0) {
      if (starts_[k] != 0) {
        for (int j = 0; j < nu; ++j) keys[row++] = {1, b, j, 0};
      }
      for (int s = 0; s < L.ns; ++s) {
        if (L.slack_stage[s] == k) {
          slack_row[s] = row;
          keys[row++] = {4, -1, s, 0};  // overridden below
        }
      }
    }
    row = st.general_row[k];
    if (starts_[k] != 0) {
      for (int t = 0; t < du_num_[b]; ++t) {
        keys[row++] = {2, b, L.du_rows[du_first_[b] + t].channel, 0};
      }
    }
    for (int t = 0; t < y_num_[k]; ++t) {
      const mpc_internal::OutputBoundRow& yr = L.y_rows[y_first_[k] + t];
      keys[row++] = {3, yr.stage, yr.output, yr.upper ? 1 : 0};
    }
    for (int r = 0; r < nxa; ++r) keys[st.dynamics_row[k] + r] = {0, k, r, 0};
  }
  row_shift_ = mpc_internal::ShiftMap(keys);
  for (int s = 0; s < L.ns; ++s) row_shift_[slack_row[s]] = slack_row[L.slack_shift[s]];
  pz_.setZero(qp_.n());
  is_setup_ = true;
}

void StagewiseMpcBuilder::Build() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny, nb = L.nb, ns = L.ns;
  const int nxa = nx + nu;

  starts_.assign(p, 0);
  for (int b = 0; b < nb; ++b) starts_[L.block_start[b]] = 1;
  y_first_.assign(p, 0);
  y_num_.assign(p, 0);
  for (int t = static_cast<int>(L.y_rows.size()) - 1; t >= 0; --t) {
    y_first_[L.y_rows[t].stage] = t;
    ++y_num_[L.y_rows[t].stage];
  }
  du_first_.assign(nb, 0);
  du_num_.assign(nb, 0);
  for (int t = static_cast<int>(L.du_rows.size()) - 1; t >= 0; --t) {
    du_first_[L.du_rows[t].block] = t;
    ++du_num_[L.du_rows[t].block];
  }
  std::vector<int> stage_slacks(p, 0);
  slack_col_.assign(ns, 0);
  for (int s = 0; s < ns; ++s) {
    const int k = L.slack_stage[s];
    slack_col_[s] = (starts_[k] != 0 ? nu : 0) + stage_slacks[k]++;
  }
  u_bounds_.assign(p, 0);

  sqp_ = StageQp{};
  sqp_.stages.resize(p + 1);
  sqp_.x0.setZero(nxa);
  for (int k = 0; k <= p; ++k) {
    StageQpStage& S = sqp_.stages[k];
    S.Q.setZero(nxa, nxa);
    S.q.setZero(nxa);
    if (k == p) {
      S.S.setZero(0, nxa);
      S.R.setZero(0, 0);
      S.r.setZero(0);
      continue;
    }
    const bool start = starts_[k] != 0;
    const int b = L.block_of_stage[k];
    const int nuk = (start ? nu : 0) + stage_slacks[k];
    const int ndu = start ? du_num_[b] : 0;
    const int ng = ndu + y_num_[k];
    S.S.setZero(nuk, nxa);
    S.R.setZero(nuk, nuk);
    S.r.setZero(nuk);
    S.A.setZero(nxa, nxa);
    S.B.setZero(nxa, nuk);
    S.b.setZero(nxa);
    S.C.setZero(ng, nxa);
    S.D.setZero(ng, nuk);
    S.g_min.setZero(ng);
    S.g_max.setZero(ng);
    if (start) {
      S.B.block(nx, 0, nu, nu).setIdentity();  // x̃'s u part ← u_k
    } else {
      S.A.bottomRightCorner(nu, nu).setIdentity();  // … ← u_{k−1}, held
    }
    // Input weight of u_k, Δu weight at a block's first stage.
    for (int j = 0; j < nu; ++j) {
      const double w = Weight(problem_.input_weight, j, k);
      if (start) {
        const double wd = Weight(problem_.input_rate_weight, j, k);
        S.R(j, j) += 2.0 * (w * w + wd * wd);
        S.Q(nx + j, nx + j) += 2.0 * wd * wd;
        S.S(j, nx + j) -= 2.0 * wd * wd;
      } else {
        S.Q(nx + j, nx + j) += 2.0 * w * w;
      }
    }
    for (int s = 0; s < ns; ++s) {
      if (L.slack_stage[s] == k)
        S.R(slack_col_[s], slack_col_[s]) = 2.0 * problem_.slack_weight;
    }
    // Input bounds: u (when bounded) and ε ≥ 0.
    if ((start && !L.u_rows.empty()) || stage_slacks[k] > 0) {
      u_bounds_[k] = 1;
      S.u_min.setZero(nuk);
      S.u_max.setConstant(nuk, kInf);
      if (start) {
        S.u_min.head(nu) = L.u_lo;
        S.u_max.head(nu) = L.u_hi;
      }
    }
    // General rows: Δu bounds (D u_k − C x̃'s u part), then the output bounds.
    for (int t = 0; t < ndu; ++t) {
      const int j = L.du_rows[du_first_[b] + t].channel;
      S.D(t, j) = 1.0;
      S.C(t, nx + j) = -1.0;
      S.g_min(t) = L.du_lo(j);
      S.g_max(t) = L.du_hi(j);
    }
    for (int t = 0; t < y_num_[k]; ++t) {
      const mpc_internal::OutputBoundRow& row = L.y_rows[y_first_[k] + t];
      if (row.slack >= 0) S.D(ndu + t, slack_col_[row.slack]) = row.upper ? -1.0 : 1.0;
    }
  }
  wc_.setZero(ny, nx);
  w2_.setZero(ny);
  tmp_y_.setZero(ny);
  tmp_x_.setZero(nx);
  tmp_u_.setZero(nu);
}

void StagewiseMpcBuilder::WriteModelParts() {
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  for (int k = 0; k < p; ++k) {
    StageQpStage& S = sqp_.stages[k];
    const MpcStageModel& md = StageModel(models_, k);
    const bool start = starts_[k] != 0;
    S.A.topLeftCorner(nx, nx) = md.A;
    if (start) {
      S.B.topLeftCorner(nx, nu) = md.Bu;
    } else {
      S.A.topRightCorner(nx, nu) = md.Bu;
    }
    // y_{k+1} rows through the dynamics: C_k A_k on x_k, C_k B_k on the input.
    const int ndu = start ? du_num_[L.block_of_stage[k]] : 0;
    for (int t = 0; t < y_num_[k]; ++t) {
      const int g = ndu + t;
      const int j = L.y_rows[y_first_[k] + t].output;
      tmp_x_.noalias() = md.A.transpose() * md.C.row(j).transpose();
      tmp_u_.noalias() = md.Bu.transpose() * md.C.row(j).transpose();
      S.C.row(g).head(nx) = tmp_x_.transpose();
      if (start) {
        S.D.row(g).head(nu) = tmp_u_.transpose();
      } else {
        S.C.row(g).segment(nx, nu) = tmp_u_.transpose();
      }
    }
  }
  // Output cost of y_k on stage k: 2 C_{k−1}ᵀ W_y² C_{k−1} on x_k.
  for (int k = 1; k <= p; ++k) {
    const MpcStageModel& md = StageModel(models_, k - 1);
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem_.output_weight, j, k - 1);
      w2_(j) = 2.0 * w * w;
    }
    wc_.noalias() = w2_.asDiagonal() * md.C;
    sqp_.stages[k].Q.topLeftCorner(nx, nx).noalias() = md.C.transpose() * wc_;
  }
}

void StagewiseMpcBuilder::WriteVectorParts(const MpcStepData& data) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const mpc_internal::MpcLayout& L = layout_;
  const int p = L.p, nx = L.nx, nu = L.nu, ny = L.ny;
  sqp_.x0.head(nx) = data.x0;
  sqp_.x0.tail(nu) = data.u_prev;
  double c = 0.0;
  for (int k = 0; k <= p; ++k) {
    sqp_.stages[k].q.setZero();
    sqp_.stages[k].r.setZero();
  }
  for (int k = 0; k < p; ++k) {
    StageQpStage& S = sqp_.stages[k];
    const MpcStageModel& md = StageModel(data, k);
    const bool start = starts_[k] != 0;
    auto bx = S.b.head(nx);
    if (L.nv > 0) {
      bx.noalias() = md.Bv * StageColumn(data.v, k);
    } else {
      bx.setZero();
    }
    // Input cost ‖W_u (u_k − u^r_k)‖², on the input or on x̃'s u part (held).
    for (int j = 0; j < nu; ++j) {
      const double w = Weight(problem_.input_weight, j, k);
      const double ur = Ref(data.u_ref, j, k);
      if (start) {
        S.r(j) -= 2.0 * w * w * ur;
      } else {
        S.q(nx + j) -= 2.0 * w * w * ur;
      }
      c += w * w * ur * ur;
    }
    for (int s = 0; s < L.ns; ++s) {
      if (L.slack_stage[s] == k) S.r(slack_col_[s]) = problem_.slack_linear_weight;
    }
    // Output bounds on y_{k+1}: minus C_k B_{v,k} v_k + D_{v,k} v_{k+1}.
    const int ndu = start ? du_num_[L.block_of_stage[k]] : 0;
    for (int t = 0; t < y_num_[k]; ++t) {
      const mpc_internal::OutputBoundRow& row = L.y_rows[y_first_[k] + t];
      double o = 0.0;
      if (L.nv > 0) {
        o = md.C.row(row.output).dot(bx) +
            md.Dv.row(row.output).dot(StageColumn(data.v, k + 1));
      }
      if (row.upper) {
        S.g_min(ndu + t) = -kInf;
        S.g_max(ndu + t) = L.y_hi(row.output) - o;
      } else {
        S.g_min(ndu + t) = L.y_lo(row.output) - o;
        S.g_max(ndu + t) = kInf;
      }
    }
  }
  // Output cost of y_k = C_{k−1} x_k + D_{v,k−1} v_k on stage k.
  for (int k = 1; k <= p; ++k) {
    const MpcStageModel& md = StageModel(data, k - 1);
    tmp_y_ = -StageColumn(data.y_ref, k - 1);
    if (L.nv > 0) tmp_y_.noalias() += md.Dv * StageColumn(data.v, k);
    for (int j = 0; j < ny; ++j) {
      const double w = Weight(problem_.output_weight, j, k - 1);
      c += w * w * tmp_y_(j) * tmp_y_(j);
      tmp_y_(j) *= 2.0 * w * w;
    }
    sqp_.stages[k].q.head(nx).noalias() = md.C.transpose() * tmp_y_;
  }
  sqp_.c = c;
}

bool StagewiseMpcBuilder::Update(const MpcStepData& data) {
  mpc_internal::CheckStepData("StagewiseMpcBuilder", is_setup_, problem_, data,
                              models_.size());
  const bool changed = mpc_internal::RefreshModels(data, &models_);
  if (changed) WriteModelParts();
  u_prev_ = data.u_prev;
  v_ = data.v;
  WriteVectorParts(data);
  sqp_.WriteValues(&qp_);
  return changed;
}

void StagewiseMpcBuilder::ExtractPlan(const Eigen::VectorXd& z, MpcPlan* plan) const {
  const mpc_internal::MpcLayout& L = layout_;
  if (z.size() != qp_.n()) {
    throw std::invalid_argument("StagewiseMpcBuilder::ExtractPlan: z has size " +
                                std::to_string(z.size()) + ", expected " +
                                std::to_string(qp_.n()));
  }
  const int p = L.p, nx = L.nx, nu = L.nu;
  plan->u.resize(nu, p);
  plan->du.resize(nu, p);
  plan->y.resize(L.ny, p);
  plan->slack.resize(L.ns);
  plan->du.setZero();
  const QpStageStructure& st = *qp_.stages;
  for (int i = 0; i < p; ++i) {
    const int b = L.block_of_stage[i];
    plan->u.col(i) = z.segment(move_off_[b], nu);
    if (starts_[i] != 0) {
      if (b == 0) {
        plan->du.col(i) = plan->u.col(i) - u_prev_;
      } else {
        plan->du.col(i) = plan->u.col(i) - z.segment(move_off_[b - 1], nu);
      }
    }
    const MpcStageModel& md = StageModel(models_, i);
    plan->y.col(i).noalias() = md.C * z.segment(st.x_offset[i + 1], nx);
    if (L.nv > 0) plan->y.col(i).noalias() += md.Dv * StageColumn(v_, i + 1);
  }
  for (int s = 0; s < L.ns; ++s) plan->slack(s) = z(slack_off_[s]);
  plan->max_slack = L.ns > 0 ? std::max(0.0, plan->slack.maxCoeff()) : 0.0;
  pz_.noalias() = qp_.P.sparse() * z;
  plan->cost = 0.5 * z.dot(pz_) + qp_.q.dot(z) + qp_.r;
}

void StagewiseMpcBuilder::ShiftSolution(const Eigen::VectorXd& z,
                                        const Eigen::VectorXd& y, Eigen::VectorXd* z_next,
                                        Eigen::VectorXd* y_next) const {
  mpc_internal::ShiftByMaps(qp_.n(), qp_.m(), var_shift_, row_shift_, z, y, z_next,
                            y_next);
}

}  // namespace ampc
