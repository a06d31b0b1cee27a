#pragma once

// The C runtime's data (codegen/runtime/ampc_mpc.h) from a toolkit AdaptiveMpcController:
// MpcRuntimeTablesOf takes every number the runtime needs from the controller, once;
// FillMpcRuntimeData copies them into an ampc_mpc_data of this translation unit's
// ampc_config.h, and MpcRuntimeSourcesOf writes them as C99 (the config header and a
// const ampc_mpc_data initializer), as an exporter does. Test helper, header only.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/mpc_layout.h"
#include "ampc_mpc.h"

namespace ampc::testing {

// The macros of ampc_config.h for a controller.
struct MpcRuntimeSizes {
  int nx = 0, nu = 0, ny = 0, p = 0, nb = 0, ngrid = 0, ns = 0, nc = 0;
  bool operator==(const MpcRuntimeSizes&) const = default;
};

// Every field of ampc_mpc_data, arrays flattened row-major (the C declaration's order).
struct MpcRuntimeTables {
  MpcRuntimeSizes sizes;
  std::vector<double> rho, A, B, C;  // ngrid; ngrid·nx·nx; ngrid·nx·nu; ngrid·ny·nx
  int clamp = 0;
  std::vector<double> Q, R;  // nx·nx, ny·ny
  double p0 = 1.0;
  std::vector<double> wy, wu, wdu;  // p·ny, p·nu, p·nu
  std::vector<int> block_start, block_of_stage;
  std::vector<double> u_lo, u_hi, du_lo, du_hi, y_lo, y_hi;
  double slack_weight = 0.0, slack_linear_weight = 0.0;
  std::vector<int> row_kind, row_a, row_b, row_upper, row_slack;  // nc
  std::vector<int> var_shift, row_shift;                          // nv, nc
  double qp_eps_abs = 0.0;
  int qp_max_iterations = 0, warm_start = 0, accept_inaccurate = 0;
};

// The tables of `controller` (condensed formulation, the QP settings of its MpcSolver;
// the QP rows in CondensedMpcBuilder's order: u bounds, Δu bounds, output bounds, ε ≥ 0).
inline MpcRuntimeTables MpcRuntimeTablesOf(const AdaptiveMpcController& controller) {
  const AdaptiveMpcSettings& st = controller.settings();
  const MpcProblem& pr = st.mpc;
  const mpc_internal::MpcLayout L = mpc_internal::MakeLayout(pr);
  const std::vector<LpvPoint>& points = controller.augmented_model().points();
  MpcRuntimeTables t;
  MpcRuntimeSizes& s = t.sizes;
  s.nx = pr.nx;
  s.nu = pr.nu;
  s.ny = pr.ny;
  s.p = L.p;
  s.nb = L.nb;
  s.ngrid = static_cast<int>(points.size());
  s.ns = L.ns;
  s.nc = static_cast<int>(L.u_rows.size() + L.du_rows.size() + L.y_rows.size()) + L.ns;
  for (const LpvPoint& pt : points) {
    const StateSpace& m = pt.model;
    t.rho.push_back(pt.rho);
    for (int i = 0; i < s.nx; ++i) {
      for (int j = 0; j < s.nx; ++j) t.A.push_back(m.A(i, j));
    }
    for (int i = 0; i < s.nx; ++i) {
      for (int j = 0; j < s.nu; ++j) t.B.push_back(m.B(i, j));
    }
    for (int i = 0; i < s.ny; ++i) {
      for (int j = 0; j < s.nx; ++j) t.C.push_back(m.C(i, j));
    }
  }
  t.clamp = st.extrapolation == Extrapolation::kClamp ? 1 : 0;

  // The filter's covariances as AdaptiveMpcController builds them: Q on [x; x_d] with
  // G = [0; I], symmetrized as TimeVaryingKalmanFilter does.
  const int nxp = controller.nx_plant(), nxa = pr.nx, nd = nxa - nxp;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(nxa, nxa);
  if (st.state_noise.size() != 0) Q.topLeftCorner(nxp, nxp) = st.state_noise;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nxa, nd);
  G.bottomRows(nd).setIdentity();
  const Eigen::MatrixXd Qd = st.disturbance_noise.size() != 0
                                 ? st.disturbance_noise
                                 : Eigen::MatrixXd::Identity(nd, nd);
  Q += G * Qd * G.transpose();
  Q = (0.5 * (Q + Q.transpose())).eval();
  Eigen::MatrixXd Rn = st.measurement_noise.size() != 0
                           ? st.measurement_noise
                           : Eigen::MatrixXd::Identity(pr.ny, pr.ny);
  Rn = (0.5 * (Rn + Rn.transpose())).eval();
  for (int i = 0; i < nxa; ++i) {
    for (int j = 0; j < nxa; ++j) t.Q.push_back(Q(i, j));
  }
  for (int i = 0; i < pr.ny; ++i) {
    for (int j = 0; j < pr.ny; ++j) t.R.push_back(Rn(i, j));
  }
  t.p0 = st.initial_covariance;

  for (int i = 0; i < L.p; ++i) {
    for (int j = 0; j < L.ny; ++j) {
      t.wy.push_back(mpc_internal::Weight(pr.output_weight, j, i));
    }
    for (int j = 0; j < L.nu; ++j) {
      t.wu.push_back(mpc_internal::Weight(pr.input_weight, j, i));
      t.wdu.push_back(mpc_internal::Weight(pr.input_rate_weight, j, i));
    }
  }
  t.block_start = L.block_start;
  t.block_of_stage = L.block_of_stage;
  const auto vec = [](const Eigen::VectorXd& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  t.u_lo = vec(L.u_lo);
  t.u_hi = vec(L.u_hi);
  t.du_lo = vec(L.du_lo);
  t.du_hi = vec(L.du_hi);
  t.y_lo = vec(L.y_lo);
  t.y_hi = vec(L.y_hi);
  t.slack_weight = pr.slack_weight;
  t.slack_linear_weight = pr.slack_linear_weight;

  const auto put = [&t](int kind, int a, int b, int upper, int slack) {
    t.row_kind.push_back(kind);
    t.row_a.push_back(a);
    t.row_b.push_back(b);
    t.row_upper.push_back(upper);
    t.row_slack.push_back(slack);
  };
  for (const auto& r : L.u_rows) put(AMPC_MPC_ROW_U, r.block, r.channel, 0, -1);
  for (const auto& r : L.du_rows) put(AMPC_MPC_ROW_DU, r.block, r.channel, 0, -1);
  for (const auto& r : L.y_rows) put(AMPC_MPC_ROW_Y, r.stage, r.output, r.upper, r.slack);
  const int row_s = static_cast<int>(t.row_kind.size());
  for (int k = 0; k < L.ns; ++k) put(AMPC_MPC_ROW_SLACK, k, 0, 0, -1);
  // Warm-start maps as CondensedMpcBuilder's SetShiftMaps: Δu_b ← Δu_{b+1} (the last
  // zero), ε_s ← ε_{slack_shift[s]}, rows one stage later (RowShiftMap).
  const int ndv = L.nb * L.nu;
  for (int b = 0; b < L.nb; ++b) {
    for (int j = 0; j < L.nu; ++j) {
      t.var_shift.push_back(b + 1 < L.nb ? (b + 1) * L.nu + j : -1);
    }
  }
  for (int k = 0; k < L.ns; ++k) t.var_shift.push_back(ndv + L.slack_shift[k]);
  t.row_shift = mpc_internal::RowShiftMap(L, {}, row_s);

  t.qp_eps_abs = st.solver.qp.eps_abs;
  t.qp_max_iterations = st.solver.qp.max_iterations;
  t.warm_start = st.solver.warm_start && st.solver.qp.warm_start ? 1 : 0;
  t.accept_inaccurate = st.solver.accept_inaccurate ? 1 : 0;
  return t;
}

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

namespace internal_mpc_runtime {

// A number as a C literal that converts back to the same double (or float, when the
// file is compiled with AMPC_REAL=float: the constant is rounded once, to nearest, as
// static_cast<float>).
inline std::string Literal(double v) {
  if (std::isinf(v)) return v > 0 ? "INFINITY" : "-INFINITY";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  std::string s = buffer;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

inline std::string Literal(int v) { return std::to_string(v); }

// A row-major table with dimensions `dims` as nested braces.
template <typename T>
std::string Braces(const std::vector<T>& v, const std::vector<int>& dims,
                   std::size_t level = 0, std::size_t offset = 0) {
  std::size_t stride = 1;
  for (std::size_t d = level + 1; d < dims.size(); ++d) stride *= dims[d];
  std::string s = "{";
  for (int i = 0; i < dims[level]; ++i) {
    if (i > 0) s += ", ";
    s += level + 1 == dims.size() ? Literal(v.at(offset + i))
                                  : Braces(v, dims, level + 1, offset + i * stride);
  }
  return s + "}";
}

}  // namespace internal_mpc_runtime

// The sources for `controller` with the data object named `symbol`. `eps_abs`, when > 0,
// replaces the toolkit's QP tolerance (a float build needs about 1e-4: its residuals
// carry the rounding of a Hessian with 2ρ_ε on the diagonal).
inline MpcRuntimeSources MpcRuntimeSourcesOf(const AdaptiveMpcController& controller,
                                             const std::string& symbol,
                                             double eps_abs = 0.0) {
  using internal_mpc_runtime::Braces;
  using internal_mpc_runtime::Literal;
  const MpcRuntimeTables t = MpcRuntimeTablesOf(controller);
  const MpcRuntimeSizes& s = t.sizes;
  MpcRuntimeSources out;
  std::ostringstream h;
  h << "/* Sizes of the exported adaptive MPC (generated). */\n"
    << "#ifndef AMPC_CONFIG_H_\n#define AMPC_CONFIG_H_\n"
    << "#define AMPC_MPC_NX " << s.nx << "\n#define AMPC_MPC_NU " << s.nu
    << "\n#define AMPC_MPC_NY " << s.ny << "\n#define AMPC_MPC_P " << s.p
    << "\n#define AMPC_MPC_NB " << s.nb << "\n#define AMPC_MPC_NGRID " << s.ngrid
    << "\n#define AMPC_MPC_NS " << s.ns << "\n#define AMPC_MPC_NC " << s.nc
    << "\n#endif\n";
  out.config_h = h.str();
  const int nv = s.nb * s.nu + s.ns;
  std::ostringstream c;
  c << "/* Data of the exported adaptive MPC (generated). */\n"
    << "#include <math.h>\n\n#include \"ampc_mpc.h\"\n\n"
    << "const ampc_mpc_data " << symbol << " = {\n";
  const auto field = [&c](const char* name, const std::string& value, bool last = false) {
    c << "    ." << name << " = " << value << (last ? "};\n" : ",\n");
  };
  field("rho", Braces(t.rho, {s.ngrid}));
  field("A", Braces(t.A, {s.ngrid, s.nx, s.nx}));
  field("B", Braces(t.B, {s.ngrid, s.nx, s.nu}));
  field("C", Braces(t.C, {s.ngrid, s.ny, s.nx}));
  field("clamp", Literal(t.clamp));
  field("Q", Braces(t.Q, {s.nx, s.nx}));
  field("R", Braces(t.R, {s.ny, s.ny}));
  field("p0", Literal(t.p0));
  field("wy", Braces(t.wy, {s.p, s.ny}));
  field("wu", Braces(t.wu, {s.p, s.nu}));
  field("wdu", Braces(t.wdu, {s.p, s.nu}));
  field("block_start", Braces(t.block_start, {s.nb}));
  field("block_of_stage", Braces(t.block_of_stage, {s.p}));
  field("u_lo", Braces(t.u_lo, {s.nu}));
  field("u_hi", Braces(t.u_hi, {s.nu}));
  field("du_lo", Braces(t.du_lo, {s.nu}));
  field("du_hi", Braces(t.du_hi, {s.nu}));
  field("y_lo", Braces(t.y_lo, {s.ny}));
  field("y_hi", Braces(t.y_hi, {s.ny}));
  field("slack_weight", Literal(t.slack_weight));
  field("slack_linear_weight", Literal(t.slack_linear_weight));
  field("row_kind", Braces(t.row_kind, {s.nc}));
  field("row_a", Braces(t.row_a, {s.nc}));
  field("row_b", Braces(t.row_b, {s.nc}));
  field("row_upper", Braces(t.row_upper, {s.nc}));
  field("row_slack", Braces(t.row_slack, {s.nc}));
  field("var_shift", Braces(t.var_shift, {nv}));
  field("row_shift", Braces(t.row_shift, {s.nc}));
  field("qp_eps_abs", Literal(eps_abs > 0.0 ? eps_abs : t.qp_eps_abs));
  field("qp_max_iterations", Literal(t.qp_max_iterations));
  field("warm_start", Literal(t.warm_start));
  field("accept_inaccurate", Literal(t.accept_inaccurate), true);
  out.data_c = c.str();
  return out;
}

}  // namespace ampc::testing
