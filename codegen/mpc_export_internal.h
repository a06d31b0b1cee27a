#pragma once

/// @file
/// The C runtime's data (codegen/runtime/ampc_mpc.h) from a toolkit
/// AdaptiveMpcController: MpcRuntimeTablesOf takes every number the runtime needs from
/// the controller, once; MpcConfigMacros and MpcDataInitializer write them as C99 (the
/// size macros of ampc_config.h and a designated-initializer `const ampc_mpc_data`), as
/// `ampc export` does for the MPC lean loop of ampc_lqg and mpc_lqg. Private to codegen/
/// and its tests.

#include <string>
#include <vector>

#include "ampc/core/mpc/mpc_controller.h"

namespace ampc {

/// The row kinds of ampc_mpc_data::row_kind (the enum of ampc_mpc.h).
enum MpcRuntimeRowKind {
  kMpcRowU = 0,      ///< AMPC_MPC_ROW_U.
  kMpcRowDu = 1,     ///< AMPC_MPC_ROW_DU.
  kMpcRowY = 2,      ///< AMPC_MPC_ROW_Y.
  kMpcRowSlack = 3,  ///< AMPC_MPC_ROW_SLACK.
};

/// The QP tolerance of a float export (ampc_mpc.h: single precision needs about 1e-4
/// for the paper's problem, whose Hessian has 2ρ_ε = 2e5 on its slack diagonal).
inline constexpr double kFloatQpEpsAbs = 1e-4;

/// The size macros of ampc_config.h for a controller.
struct MpcRuntimeSizes {
  int nx = 0;     ///< AMPC_MPC_NX: augmented states.
  int nu = 0;     ///< AMPC_MPC_NU: manipulated inputs.
  int ny = 0;     ///< AMPC_MPC_NY: outputs.
  int p = 0;      ///< AMPC_MPC_P: prediction horizon.
  int nb = 0;     ///< AMPC_MPC_NB: move blocks.
  int ngrid = 0;  ///< AMPC_MPC_NGRID: LPV grid points.
  int ns = 0;     ///< AMPC_MPC_NS: slacks.
  int nc = 0;     ///< AMPC_MPC_NC: QP rows.
  /// Equal sizes.
  bool operator==(const MpcRuntimeSizes&) const = default;
};

/// Every field of ampc_mpc_data, arrays flattened row-major (the C declaration's order).
struct MpcRuntimeTables {
  MpcRuntimeSizes sizes;             ///< The macros.
  std::vector<double> rho, A, B, C;  ///< ngrid; ngrid·nx·nx; ngrid·nx·nu; ngrid·ny·nx.
  int clamp = 0;                     ///< 1: ρ off the grid is clamped.
  std::vector<double> Q, R;          ///< nx·nx, ny·ny filter covariances.
  double p0 = 1.0;                   ///< Initial covariance scale.
  std::vector<double> wy, wu, wdu;               ///< p·ny, p·nu, p·nu weights.
  std::vector<int> block_start, block_of_stage;  ///< Move blocking.
  std::vector<double> u_lo, u_hi, du_lo, du_hi, y_lo, y_hi;  ///< Bounds.
  double slack_weight = 0.0;                                 ///< Quadratic slack weight.
  double slack_linear_weight = 0.0;                          ///< Linear slack weight.
  std::vector<int> row_kind, row_a, row_b, row_upper, row_slack;  ///< nc QP rows.
  std::vector<int> var_shift, row_shift;  ///< nv, nc warm-start maps.
  double qp_eps_abs = 0.0;                ///< QP tolerance.
  int qp_max_iterations = 0;              ///< QP iteration bound.
  int warm_start = 0;                     ///< 1: warm start.
  int accept_inaccurate = 0;              ///< 1: an inaccurate solve is applied.
};

/// The tables of `controller` (condensed formulation, the QP settings of its MpcSolver;
/// the QP rows in CondensedMpcBuilder's order: u bounds, Δu bounds, output bounds, ε ≥
/// 0).
MpcRuntimeTables MpcRuntimeTablesOf(const AdaptiveMpcController& controller);

/// The `#define AMPC_MPC_*` lines of ampc_config.h for `t`.
std::string MpcConfigMacros(const MpcRuntimeTables& t);

/// `const ampc_mpc_data SYMBOL = {...};` for `t`; `eps_abs`, when > 0, replaces the
/// toolkit's QP tolerance (kFloatQpEpsAbs for a float export).
std::string MpcDataInitializer(const MpcRuntimeTables& t, const std::string& symbol,
                               double eps_abs = 0.0);

/// Bytes of an ampc_mpc_data and an ampc_mpc_state of sizes `s` with `real_bytes` per
/// number (8 or 4), as the C compiler lays them out on a 32- or 64-bit target to within
/// padding (an estimate for the memory budget, checked against sizeof in the tests).
struct MpcRuntimeMemory {
  std::size_t data = 0;   ///< const ampc_mpc_data (flash).
  std::size_t state = 0;  ///< ampc_mpc_state (RAM: state and workspace).
};

/// The memory of the runtime for sizes `s`.
MpcRuntimeMemory MpcRuntimeMemoryOf(const MpcRuntimeSizes& s, int real_bytes);

}  // namespace ampc
