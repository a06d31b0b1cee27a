#pragma once

// Fills the C runtime's ampc_mpc_data (codegen/runtime/ampc_mpc.h) from a toolkit
// AdaptiveMpcController, and reports the sizes its ampc_mpc_config.h must define: the
// mapping an exporter writes out as C initializers. Test helper, header only; compiled
// against one ampc_mpc_config.h (the sizes are checked against the controller's).

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/mpc_layout.h"
#include "ampc_mpc.h"

namespace ampc::testing {

// The macros of ampc_mpc_config.h for a controller.
struct MpcRuntimeSizes {
  int nx = 0, nu = 0, ny = 0, p = 0, nb = 0, ngrid = 0, ns = 0, nc = 0;
  bool operator==(const MpcRuntimeSizes&) const = default;
};

inline MpcRuntimeSizes MpcRuntimeSizesOf(const AdaptiveMpcController& controller) {
  const MpcProblem& pr = controller.settings().mpc;
  const mpc_internal::MpcLayout L = mpc_internal::MakeLayout(pr);
  MpcRuntimeSizes s;
  s.nx = pr.nx;
  s.nu = pr.nu;
  s.ny = pr.ny;
  s.p = L.p;
  s.nb = L.nb;
  s.ngrid = static_cast<int>(controller.augmented_model().points().size());
  s.ns = L.ns;
  s.nc = static_cast<int>(L.u_rows.size() + L.du_rows.size() + L.y_rows.size()) + L.ns;
  return s;
}

// The sizes this translation unit's ampc_mpc_config.h defines.
inline MpcRuntimeSizes CompiledMpcRuntimeSizes() {
  return {AMPC_MPC_NX, AMPC_MPC_NU,    AMPC_MPC_NY, AMPC_MPC_P,
          AMPC_MPC_NB, AMPC_MPC_NGRID, AMPC_MPC_NS, AMPC_MPC_NC};
}

// Writes `data` for `controller` (condensed formulation, the QP settings of its
// MpcSolver). @throws std::invalid_argument when the compiled sizes differ.
inline void FillMpcRuntimeData(const AdaptiveMpcController& controller,
                               ampc_mpc_data* data) {
  const MpcRuntimeSizes want = MpcRuntimeSizesOf(controller);
  if (!(want == CompiledMpcRuntimeSizes())) {
    throw std::invalid_argument(
        "FillMpcRuntimeData: ampc_mpc_config.h does not match the controller (nx " +
        std::to_string(want.nx) + ", nu " + std::to_string(want.nu) + ", ny " +
        std::to_string(want.ny) + ", p " + std::to_string(want.p) + ", nb " +
        std::to_string(want.nb) + ", grid " + std::to_string(want.ngrid) + ", ns " +
        std::to_string(want.ns) + ", nc " + std::to_string(want.nc) + ")");
  }
  using R = ampc_real;
  const AdaptiveMpcSettings& st = controller.settings();
  const MpcProblem& pr = st.mpc;
  const mpc_internal::MpcLayout L = mpc_internal::MakeLayout(pr);
  const std::vector<LpvPoint>& points = controller.augmented_model().points();
  for (int g = 0; g < AMPC_MPC_NGRID; ++g) {
    const StateSpace& m = points[g].model;
    data->rho[g] = static_cast<R>(points[g].rho);
    for (int i = 0; i < AMPC_MPC_NX; ++i) {
      for (int j = 0; j < AMPC_MPC_NX; ++j) data->A[g][i][j] = static_cast<R>(m.A(i, j));
      for (int j = 0; j < AMPC_MPC_NU; ++j) data->B[g][i][j] = static_cast<R>(m.B(i, j));
    }
    for (int i = 0; i < AMPC_MPC_NY; ++i) {
      for (int j = 0; j < AMPC_MPC_NX; ++j) data->C[g][i][j] = static_cast<R>(m.C(i, j));
    }
  }
  data->clamp = st.extrapolation == Extrapolation::kClamp ? 1 : 0;

  // The filter's covariances as AdaptiveMpcController builds them: Q on [x; x_d] with
  // G = [0; I], symmetrized as TimeVaryingKalmanFilter does.
  const int nxp = controller.nx_plant(), nxa = pr.nx;
  const int nd = nxa - nxp;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(nxa, nxa);
  if (st.state_noise.size() != 0) Q.topLeftCorner(nxp, nxp) = st.state_noise;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nxa, nd);
  G.bottomRows(nd).setIdentity();
  const Eigen::MatrixXd Qd = st.disturbance_noise.size() != 0
                                 ? st.disturbance_noise
                                 : Eigen::MatrixXd::Identity(nd, nd);
  Q += G * Qd * G.transpose();
  Q = 0.5 * (Q + Q.transpose()).eval();
  Eigen::MatrixXd Rn = st.measurement_noise.size() != 0
                           ? st.measurement_noise
                           : Eigen::MatrixXd::Identity(pr.ny, pr.ny);
  Rn = 0.5 * (Rn + Rn.transpose()).eval();
  for (int i = 0; i < nxa; ++i) {
    for (int j = 0; j < nxa; ++j) data->Q[i][j] = static_cast<R>(Q(i, j));
  }
  for (int i = 0; i < pr.ny; ++i) {
    for (int j = 0; j < pr.ny; ++j) data->R[i][j] = static_cast<R>(Rn(i, j));
  }
  data->p0 = static_cast<R>(st.initial_covariance);

  for (int i = 0; i < L.p; ++i) {
    for (int j = 0; j < L.ny; ++j) {
      data->wy[i][j] = static_cast<R>(mpc_internal::Weight(pr.output_weight, j, i));
    }
    for (int j = 0; j < L.nu; ++j) {
      data->wu[i][j] = static_cast<R>(mpc_internal::Weight(pr.input_weight, j, i));
      data->wdu[i][j] = static_cast<R>(mpc_internal::Weight(pr.input_rate_weight, j, i));
    }
    data->block_of_stage[i] = L.block_of_stage[i];
  }
  for (int b = 0; b < L.nb; ++b) data->block_start[b] = L.block_start[b];
  for (int j = 0; j < L.nu; ++j) {
    data->u_lo[j] = static_cast<R>(L.u_lo(j));
    data->u_hi[j] = static_cast<R>(L.u_hi(j));
    data->du_lo[j] = static_cast<R>(L.du_lo(j));
    data->du_hi[j] = static_cast<R>(L.du_hi(j));
  }
  for (int j = 0; j < L.ny; ++j) {
    data->y_lo[j] = static_cast<R>(L.y_lo(j));
    data->y_hi[j] = static_cast<R>(L.y_hi(j));
  }
  data->slack_weight = static_cast<R>(pr.slack_weight);
  data->slack_linear_weight = static_cast<R>(pr.slack_linear_weight);

  // QP rows in the condensed builder's order: u bounds, Δu bounds, output bounds, ε ≥ 0.
  int row = 0;
  const auto put = [&](int kind, int a, int b, int upper, int slack) {
    data->row_kind[row] = static_cast<signed char>(kind);
    data->row_a[row] = a;
    data->row_b[row] = b;
    data->row_upper[row] = static_cast<signed char>(upper);
    data->row_slack[row] = slack;
    ++row;
  };
  for (const auto& r : L.u_rows) put(AMPC_MPC_ROW_U, r.block, r.channel, 0, -1);
  for (const auto& r : L.du_rows) put(AMPC_MPC_ROW_DU, r.block, r.channel, 0, -1);
  for (const auto& r : L.y_rows) put(AMPC_MPC_ROW_Y, r.stage, r.output, r.upper, r.slack);
  const int row_s = row;
  for (int s = 0; s < L.ns; ++s) put(AMPC_MPC_ROW_SLACK, s, 0, 0, -1);
  // Warm-start maps as CondensedMpcBuilder's SetShiftMaps: Δu_b ← Δu_{b+1} (the last
  // zero), ε_s ← ε_{slack_shift[s]}, rows one stage later.
  const int ndv = L.nb * L.nu;
  for (int b = 0; b < L.nb; ++b) {
    for (int j = 0; j < L.nu; ++j) {
      data->var_shift[b * L.nu + j] = b + 1 < L.nb ? (b + 1) * L.nu + j : -1;
    }
  }
  for (int s = 0; s < L.ns; ++s) data->var_shift[ndv + s] = ndv + L.slack_shift[s];
  const std::vector<int> row_shift = mpc_internal::RowShiftMap(L, {}, row_s);
  for (int k = 0; k < AMPC_MPC_NC; ++k) data->row_shift[k] = row_shift[k];

  data->qp_eps_abs = static_cast<R>(st.solver.qp.eps_abs);
  data->qp_max_iterations = st.solver.qp.max_iterations;
  data->warm_start = st.solver.warm_start && st.solver.qp.warm_start ? 1 : 0;
  data->accept_inaccurate = st.solver.accept_inaccurate ? 1 : 0;
}

}  // namespace ampc::testing
