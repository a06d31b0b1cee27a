#include "ampc/codegen/mpc_export_internal.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include "ampc/core/mpc/mpc_layout.h"

namespace ampc {

namespace {

// A number as a C literal that converts back to the same double (or float, when the
// file is compiled with AMPC_REAL=float: the constant is rounded once, to nearest, as
// static_cast<float>).
std::string Literal(double v) {
  if (std::isinf(v)) return v > 0 ? "INFINITY" : "-INFINITY";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  std::string s = buffer;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

std::string Literal(int v) { return std::to_string(v); }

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

}  // namespace

MpcRuntimeTables MpcRuntimeTablesOf(const AdaptiveMpcController& controller) {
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
  for (const auto& r : L.u_rows) put(kMpcRowU, r.block, r.channel, 0, -1);
  for (const auto& r : L.du_rows) put(kMpcRowDu, r.block, r.channel, 0, -1);
  for (const auto& r : L.y_rows) put(kMpcRowY, r.stage, r.output, r.upper, r.slack);
  const int row_s = static_cast<int>(t.row_kind.size());
  for (int k = 0; k < L.ns; ++k) put(kMpcRowSlack, k, 0, 0, -1);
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

std::string MpcConfigMacros(const MpcRuntimeTables& t) {
  const MpcRuntimeSizes& s = t.sizes;
  std::ostringstream h;
  h << "#define AMPC_MPC_NX " << s.nx
    << " /* augmented states (plant + disturbances) */\n"
    << "#define AMPC_MPC_NU " << s.nu << " /* manipulated inputs */\n"
    << "#define AMPC_MPC_NY " << s.ny << " /* outputs */\n"
    << "#define AMPC_MPC_P " << s.p << " /* prediction horizon */\n"
    << "#define AMPC_MPC_NB " << s.nb << " /* move blocks (control horizon) */\n"
    << "#define AMPC_MPC_NGRID " << s.ngrid << " /* LPV grid points */\n"
    << "#define AMPC_MPC_NS " << s.ns << " /* output slacks */\n"
    << "#define AMPC_MPC_NC " << s.nc << " /* QP rows */\n";
  return h.str();
}

std::string MpcDataInitializer(const MpcRuntimeTables& t, const std::string& symbol,
                               double eps_abs) {
  const MpcRuntimeSizes& s = t.sizes;
  const int nv = s.nb * s.nu + s.ns;
  std::ostringstream c;
  c << "const ampc_mpc_data " << symbol << " = {\n";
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
  return c.str();
}

MpcRuntimeMemory MpcRuntimeMemoryOf(const MpcRuntimeSizes& s, int real_bytes) {
  const std::size_t r = static_cast<std::size_t>(real_bytes), i = 4;
  const std::size_t nx = s.nx, nu = s.nu, ny = s.ny, p = s.p, nb = s.nb, ng = s.ngrid,
                    ns = s.ns, nc = s.nc, nd = nb * nu, nv = nd + ns, npy = p * ny;
  MpcRuntimeMemory m;
  // ampc_mpc_data, field by field.
  m.data = r * (ng + ng * nx * nx + ng * nx * nu + ng * ny * nx + nx * nx + ny * ny + 1 +
                p * ny + 2 * p * nu + 4 * nu + 2 * ny + 3) +
           i * (1 + nb + p + 3 * nc + nv + nc + 3) + 2 * nc;
  // ampc_qp (NV = nv, NC = nc).
  const std::size_t qp = r * (nv * nv + nv + nc * nv + 2 * nc + 1 + nv + nc + 2 +
                              3 * nv * nv + 2 * nc + nv + 5 * nv + nc) +
                         i * (2 + 1 + 2 + 1 + nc + 1 + nv + 1 + nc) + 2 * nc + 2 * nv +
                         nc;
  // ampc_mpc_state.
  m.state = 8 + qp +
            r * (nx * nx + nx * nu + ny * nx + 2 * nx + nx * nx + 4 * nx * ny + ny * ny +
                 ny + nu + 2 * ny * nx + (p + 1) * ny * nu + npy * nx + npy * nu +
                 2 * npy * nd + 2 * npy + 1 + p * nu + 2 * nv + 2 * nc + 2) +
            i * (4 + 6);
  return m;
}

}  // namespace ampc
