#include "ampc/codegen/c_export.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

#include "ampc/codegen/mpc_export_internal.h"
#include "ampc/codegen/runtime_sources_internal.h"
#include "ampc/common/input_error.h"
#include "ampc/common/number_text.h"

namespace ampc {

namespace {

// A C constant of the data: AMPC_R(shortest round-trip text), INFINITY for ±∞.
std::string CNumber(double v) {
  if (std::isinf(v)) return v > 0 ? "AMPC_R(INFINITY)" : "AMPC_R(-INFINITY)";
  if (std::isnan(v)) throw std::invalid_argument("GenerateCSources: a NaN in the data");
  return "AMPC_R(" + NumberText(v) + ")";
}

std::string CArray(const std::string& name, const std::vector<double>& values) {
  std::ostringstream out;
  out << "static const ampc_real " << name << "[" << values.size() << "] = {";
  for (std::size_t i = 0; i < values.size(); ++i) {
    out << (i % 3 == 0 ? "\n    " : " ") << CNumber(values[i])
        << (i + 1 < values.size() ? "," : "");
  }
  out << "};\n";
  return out.str();
}

std::vector<double> RowMajor(const Eigen::MatrixXd& m) {
  std::vector<double> v;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) v.push_back(m(i, j));
  return v;
}

std::vector<double> Values(const Eigen::VectorXd& x) {
  return std::vector<double>(x.data(), x.data() + x.size());
}

void CheckLqg(const ExportedLqgLoop& l, const char* which) {
  const Eigen::Index n = l.A.rows();
  if (n == 0 || l.A.cols() != n || l.B.size() != n || l.C.size() != n ||
      l.M.size() != n || l.L.size() != n || l.K.size() != n + 1) {
    throw std::invalid_argument(std::string("GenerateCSources: the ") + which +
                                " LQG loop's data have inconsistent sizes");
  }
}

const char* LoopMacro(ExportedLoopKind k) {
  switch (k) {
    case ExportedLoopKind::kPid:
      return "AMPC_LOOP_PID";
    case ExportedLoopKind::kLqg:
      return "AMPC_LOOP_LQG";
    case ExportedLoopKind::kMpc:
      return "AMPC_LOOP_MPC";
  }
  return "";
}

const char* KindMacro(ExportedCascadeKind k) {
  switch (k) {
    case ExportedCascadeKind::kPidPid:
      return "AMPC_KIND_PID_PID";
    case ExportedCascadeKind::kLqgLqg:
      return "AMPC_KIND_LQG_LQG";
    case ExportedCascadeKind::kAmpcLqg:
      return "AMPC_KIND_AMPC_LQG";
    case ExportedCascadeKind::kMpcLqg:
      return "AMPC_KIND_MPC_LQG";
  }
  return "";
}

const MpcRuntimeTables& MpcOf(const ExportedLoop& loop, const std::string& which) {
  if (!loop.mpc) {
    throw std::invalid_argument("GenerateCSources: the " + which +
                                " MPC loop has no tables");
  }
  return *loop.mpc;
}

std::string LoopData(const ExportedLoop& loop, const std::string& which,
                     CPrecision precision) {
  std::ostringstream out;
  const std::string prefix = "ampc_" + which;
  if (loop.kind == ExportedLoopKind::kMpc) {
    const MpcRuntimeTables& t = MpcOf(loop, which);
    // float: the looser QP tolerance single precision needs (ampc_mpc.h).
    const double eps = precision == CPrecision::kFloat
                           ? std::max(t.qp_eps_abs, kFloatQpEpsAbs)
                           : t.qp_eps_abs;
    return MpcDataInitializer(t, prefix + "_data", eps);
  }
  if (loop.kind == ExportedLoopKind::kPid) {
    const PidSettings& s = loop.pid;
    const double kt = s.anti_windup_gain > 0.0 ? s.anti_windup_gain : 0.5 / s.ts;
    out << "const ampc_pid_data " << prefix << "_data = {\n"
        << "    " << CNumber(s.kp) << ", /* kp */\n"
        << "    " << CNumber(s.ki) << ", /* ki */\n"
        << "    " << CNumber(s.kd) << ", /* kd */\n"
        << "    " << CNumber(s.derivative_filter_s) << ", /* tf, s */\n"
        << "    " << CNumber(s.ts) << ", /* ts, s */\n"
        << "    " << CNumber(kt) << ", /* kt, 1/s */\n"
        << "    " << CNumber(s.output_min) << ", /* output_min */\n"
        << "    " << CNumber(s.output_max) << ", /* output_max */\n"
        << "    " << (s.derivative_on_measurement ? 1 : 0)
        << " /* derivative_on_measurement */};\n";
    return out.str();
  }
  const ExportedLqgLoop& l = loop.lqg;
  CheckLqg(l, which.c_str());
  out << CArray(prefix + "_A", RowMajor(l.A)) << CArray(prefix + "_B", Values(l.B))
      << CArray(prefix + "_C", Values(l.C)) << CArray(prefix + "_M", Values(l.M))
      << CArray(prefix + "_L", Values(l.L)) << CArray(prefix + "_K", Values(l.K))
      << "const ampc_lqg_loop_data " << prefix << "_data = {\n"
      << "    " << l.A.rows() << ", " << prefix << "_A, " << prefix << "_B, " << prefix
      << "_C, " << prefix << "_M, " << prefix << "_L, " << prefix << "_K,\n"
      << "    " << CNumber(l.ts) << ", /* ts, s */\n"
      << "    " << CNumber(l.limit) << " /* |u| limit */};\n";
  return out.str();
}

std::string ConfigHeader(const ExportedCascade& c, CPrecision precision) {
  std::ostringstream out;
  out << "/* ampc_config.h: written by `ampc export`; do not edit.\n";
  for (const std::string& line : c.provenance) out << " * " << line << "\n";
  out << " */\n"
      << "#ifndef AMPC_CONFIG_H\n#define AMPC_CONFIG_H\n\n"
      << "/* The exported precision; -DAMPC_REAL=float (or double) overrides it. */\n"
      << "#ifndef AMPC_REAL\n#define AMPC_REAL " << to_string(precision) << "\n#endif\n\n"
      << "#define AMPC_CONTROLLER_NAME \"" << c.controller << "\"\n"
      << "#define AMPC_CONTROLLER_KIND " << KindMacro(c.kind) << "\n"
      << "#define AMPC_OUTER_LOOP " << LoopMacro(c.outer.kind) << "\n"
      << "#define AMPC_INNER_LOOP " << LoopMacro(c.inner.kind) << "\n"
      << "#define AMPC_TS " << NumberText(c.ts) << " /* sample time, s */\n"
      << "#define AMPC_TORQUE_LIMIT " << NumberText(c.torque_limit)
      << " /* |torque| bound, N*m */\n"
      << "#define AMPC_OUTER_OUTPUT_SCALE " << NumberText(c.outer_output_scale)
      << " /* theta_ref per outer-loop output unit, rad */\n";
  int max_nx = 0;
  for (const ExportedLoop* l : {&c.outer, &c.inner}) {
    if (l->kind == ExportedLoopKind::kLqg)
      max_nx = std::max(max_nx, static_cast<int>(l->lqg.A.rows()));
  }
  if (max_nx > 0) {
    out << "#define AMPC_LQG_MAX_NX " << max_nx
        << " /* largest LQG design-model order */\n";
  }
  if (c.inner.kind == ExportedLoopKind::kMpc) {
    out << "\n/* The MPC lean loop's sizes (ampc_mpc.h). */\n"
        << MpcConfigMacros(MpcOf(c.inner, "inner"));
  }
  out << "\n#endif /* AMPC_CONFIG_H */\n";
  return out.str();
}

}  // namespace

std::string_view to_string(CPrecision precision) {
  return precision == CPrecision::kFloat ? "float" : "double";
}

CPrecision ParseCPrecision(std::string_view text, const std::string& field) {
  if (text == "double") return CPrecision::kDouble;
  if (text == "float") return CPrecision::kFloat;
  throw InputError("", field, "'" + std::string(text) + "' is not double or float");
}

ExportedLqgLoop ExportLqgLoop(const LqgLoop& loop) {
  const StateSpace& m = loop.discrete_model();
  const KalmanGainResult& g = loop.filter().gains();
  if (m.nu() != 1 || m.ny() != 1 || g.M.cols() != 1 || g.L.cols() != 1) {
    throw std::invalid_argument("ExportLqgLoop: the loop is not SISO");
  }
  ExportedLqgLoop l;
  l.A = m.A;
  l.B = m.B.col(0);
  l.C = m.C.row(0).transpose();
  l.M = g.M.col(0);
  l.L = g.L.col(0);
  l.K = loop.lqr().K.row(0).transpose();
  l.ts = loop.ts();
  l.limit = loop.settings().output_limit;
  return l;
}

ExportedLoop ExportMpcLoop(const AdaptiveMpcController& controller) {
  ExportedLoop l;
  l.kind = ExportedLoopKind::kMpc;
  l.mpc = std::make_shared<const MpcRuntimeTables>(MpcRuntimeTablesOf(controller));
  return l;
}

ExportedMemory ExportMemoryOf(const ExportedCascade& cascade, CPrecision precision) {
  const std::size_t r = precision == CPrecision::kFloat ? 4 : 8;
  ExportedMemory m;
  for (const ExportedLoop* l : {&cascade.outer, &cascade.inner}) {
    switch (l->kind) {
      case ExportedLoopKind::kPid:
        m.data += 8 * r + 4;
        m.state += 4 * r + 4;
        break;
      case ExportedLoopKind::kLqg: {
        const std::size_t n = static_cast<std::size_t>(l->lqg.A.rows());
        m.data += r * (n * n + 5 * n + 1 + 2) + 4 + 6 * 8;
        m.state += r * (2 * n + 4) + 8;
        break;
      }
      case ExportedLoopKind::kMpc: {
        const MpcRuntimeMemory mm =
            MpcRuntimeMemoryOf(MpcOf(*l, "inner").sizes, static_cast<int>(r));
        m.data += mm.data;
        m.state += mm.state;
        break;
      }
    }
  }
  m.state += 4 * r + 6 * 4;  // ampc_diagnostics
  return m;
}

std::vector<ExportedFile> GenerateCSources(const ExportedCascade& cascade,
                                           CPrecision precision) {
  std::set<std::string> wanted = {"ampc_real.h", "ampc_controller.h",
                                  "ampc_cascade_data.h", "ampc_cascade.c"};
  for (const ExportedLoop* l : {&cascade.outer, &cascade.inner}) {
    if (l->kind == ExportedLoopKind::kPid) {
      wanted.insert({"ampc_pid.h", "ampc_pid.c"});
    } else if (l->kind == ExportedLoopKind::kMpc) {
      wanted.insert({"ampc_mpc.h", "ampc_mpc.c", "ampc_qp_dense.h", "ampc_qp_dense.c"});
    } else {
      wanted.insert({"ampc_lqg_loop.h", "ampc_lqg_loop.c"});
    }
  }
  std::vector<ExportedFile> files;
  for (const codegen_internal::RuntimeFile& f : codegen_internal::RuntimeFiles()) {
    if (wanted.count(f.name) != 0) files.push_back({f.name, f.text});
  }
  files.push_back({"ampc_config.h", ConfigHeader(cascade, precision)});
  std::ostringstream data;
  data << "/* ampc_data.c: the constant data of the exported " << cascade.controller
       << " (written by `ampc export`; do not edit). */\n"
       << "#include <math.h>\n\n#include \"ampc_cascade_data.h\"\n\n"
       << "/* Position loop. */\n"
       << LoopData(cascade.outer, "outer", precision) << "\n/* Lean loop. */\n"
       << LoopData(cascade.inner, "inner", precision);
  files.push_back({"ampc_data.c", data.str()});
  return files;
}

std::vector<std::string> ExportFileNames() {
  std::vector<std::string> names;
  for (const codegen_internal::RuntimeFile& f : codegen_internal::RuntimeFiles())
    names.push_back(f.name);
  names.push_back("ampc_config.h");
  names.push_back("ampc_data.c");
  return names;
}

}  // namespace ampc
