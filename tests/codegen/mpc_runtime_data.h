#pragma once

// The C runtime's data (codegen/runtime/ampc_mpc.h) from a toolkit AdaptiveMpcController:
// MpcRuntimeTablesOf takes every number the runtime needs from the controller, once;
// FillMpcRuntimeData copies them into an ampc_mpc_data of this translation unit's
// ampc_config.h, and MpcRuntimeSourcesOf writes them as C99 (the config header and a
// const ampc_mpc_data initializer), as an exporter does. The tables and the C text are
// codegen/mpc_export_internal.h's (what `ampc export` writes); FillMpcRuntimeData is the
// test's own.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/codegen/mpc_export_internal.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc_mpc.h"

namespace ampc::testing {

using ::ampc::MpcRuntimeSizes;
using ::ampc::MpcRuntimeTables;
using ::ampc::MpcRuntimeTablesOf;

static_assert(int{AMPC_MPC_ROW_U} == int{kMpcRowU} &&
              int{AMPC_MPC_ROW_DU} == int{kMpcRowDu} &&
              int{AMPC_MPC_ROW_Y} == int{kMpcRowY} &&
              int{AMPC_MPC_ROW_SLACK} == int{kMpcRowSlack});

inline MpcRuntimeSizes MpcRuntimeSizesOf(const AdaptiveMpcController& controller) {
  return MpcRuntimeTablesOf(controller).sizes;
}

// The sizes this translation unit's ampc_config.h defines.
inline MpcRuntimeSizes CompiledMpcRuntimeSizes() {
  return {AMPC_MPC_NX, AMPC_MPC_NU,    AMPC_MPC_NY, AMPC_MPC_P,
          AMPC_MPC_NB, AMPC_MPC_NGRID, AMPC_MPC_NS, AMPC_MPC_NC};
}

// Writes `data` for `controller`. @throws std::invalid_argument when the compiled sizes
// differ from the controller's.
inline void FillMpcRuntimeData(const AdaptiveMpcController& controller,
                               ampc_mpc_data* data) {
  const MpcRuntimeTables t = MpcRuntimeTablesOf(controller);
  const MpcRuntimeSizes& s = t.sizes;
  if (!(s == CompiledMpcRuntimeSizes())) {
    throw std::invalid_argument(
        "FillMpcRuntimeData: ampc_config.h does not match the controller (nx " +
        std::to_string(s.nx) + ", nu " + std::to_string(s.nu) + ", ny " +
        std::to_string(s.ny) + ", p " + std::to_string(s.p) + ", nb " +
        std::to_string(s.nb) + ", grid " + std::to_string(s.ngrid) + ", ns " +
        std::to_string(s.ns) + ", nc " + std::to_string(s.nc) + ")");
  }
  // Flattened tables into the C arrays (same row-major order).
  const auto copy = [](const auto& from, auto* to) {
    std::copy(from.begin(), from.end(), to);
  };
  copy(t.rho, data->rho);
  copy(t.A, &data->A[0][0][0]);
  copy(t.B, &data->B[0][0][0]);
  copy(t.C, &data->C[0][0][0]);
  data->clamp = t.clamp;
  copy(t.Q, &data->Q[0][0]);
  copy(t.R, &data->R[0][0]);
  data->p0 = static_cast<ampc_real>(t.p0);
  copy(t.wy, &data->wy[0][0]);
  copy(t.wu, &data->wu[0][0]);
  copy(t.wdu, &data->wdu[0][0]);
  copy(t.block_start, data->block_start);
  copy(t.block_of_stage, data->block_of_stage);
  copy(t.u_lo, data->u_lo);
  copy(t.u_hi, data->u_hi);
  copy(t.du_lo, data->du_lo);
  copy(t.du_hi, data->du_hi);
  copy(t.y_lo, data->y_lo);
  copy(t.y_hi, data->y_hi);
  data->slack_weight = static_cast<ampc_real>(t.slack_weight);
  data->slack_linear_weight = static_cast<ampc_real>(t.slack_linear_weight);
  copy(t.row_kind, data->row_kind);
  copy(t.row_a, data->row_a);
  copy(t.row_b, data->row_b);
  copy(t.row_upper, data->row_upper);
  copy(t.row_slack, data->row_slack);
  copy(t.var_shift, data->var_shift);
  copy(t.row_shift, data->row_shift);
  data->qp_eps_abs = static_cast<ampc_real>(t.qp_eps_abs);
  data->qp_max_iterations = t.qp_max_iterations;
  data->warm_start = t.warm_start;
  data->accept_inaccurate = t.accept_inaccurate;
}

// A generated export's two files for the runtime.
struct MpcRuntimeSources {
  std::string config_h;  // ampc_config.h: the sizes
  std::string data_c;    // `const ampc_mpc_data SYMBOL = {...};`
};

// The sources for `controller` with the data object named `symbol`. `eps_abs`, when > 0,
// replaces the toolkit's QP tolerance (a float build needs about 1e-4: its residuals
// carry the rounding of a Hessian with 2ρ_ε on the diagonal).
inline MpcRuntimeSources MpcRuntimeSourcesOf(const AdaptiveMpcController& controller,
                                             const std::string& symbol,
                                             double eps_abs = 0.0) {
  const MpcRuntimeTables t = MpcRuntimeTablesOf(controller);
  MpcRuntimeSources out;
  out.config_h =
      "/* Sizes of the exported adaptive MPC (generated). */\n"
      "#ifndef AMPC_CONFIG_H_\n#define AMPC_CONFIG_H_\n" +
      MpcConfigMacros(t) + "#endif\n";
  out.data_c =
      "/* Data of the exported adaptive MPC (generated). */\n"
      "#include <math.h>\n\n#include \"ampc_mpc.h\"\n\n" +
      MpcDataInitializer(t, symbol, eps_abs);
  return out;
}

}  // namespace ampc::testing
