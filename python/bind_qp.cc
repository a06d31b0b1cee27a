// solvers/: the QP problem (dense numpy or scipy.sparse matrices), settings, the
// registered backends and their results.

#include <memory>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "ampc/solvers/qp/qp_mat_file.h"
#include "ampc/solvers/qp/qp_problem.h"
#include "ampc/solvers/qp/qp_solver.h"
#include "bindings_internal.h"

namespace ampc::python {
namespace {

// A numpy array (dense) or a scipy.sparse matrix (kept sparse, as CSC), checked (type,
// shape, finite values) and named `name` in the errors.
QpMatrix ToQpMatrix(const py::object& m, const std::string& name, Eigen::Index rows,
                    Eigen::Index cols) {
  if (ArgIsSparse(m)) return QpMatrix(ArgSparse(m, name, rows, cols));
  return QpMatrix(ArgMatrix(m, name, rows, cols));
}

py::object FromQpMatrix(const QpMatrix& m) {
  if (m.is_dense()) return py::cast(m.dense());
  return py::cast(m.sparse());
}

// Every argument checked here, so that a wrong one is refused at construction (naming
// it), not at solve time: q first (it gives n), P n × n, A m × n, l and u m entries (±inf
// allowed, NaN not), r finite.
QpProblem MakeProblem(const py::object& P, const py::object& q, const py::object& A,
                      const py::object& l, const py::object& u, double r,
                      const std::string& name) {
  QpProblem p;
  p.name = name;
  p.q = ArgVector(q, "q");
  const Eigen::Index n = p.q.size();
  p.P = ToQpMatrix(P, "P", n, n);
  p.r = ArgFinite(r, "r");
  p.A = A.is_none() ? QpMatrix(Eigen::MatrixXd(0, n)) : ToQpMatrix(A, "A", kAnySize, n);
  const Eigen::Index m = p.A.rows();
  const double inf = std::numeric_limits<double>::infinity();
  p.l = l.is_none() ? Eigen::VectorXd::Constant(m, -inf)
                    : ArgVector(l, "l", m, Values::kNoNan);
  p.u = u.is_none() ? Eigen::VectorXd::Constant(m, inf)
                    : ArgVector(u, "u", m, Values::kNoNan);
  return p;
}

py::dict ResultDict(const QpResult& r) {
  py::dict d;
  d["status"] = std::string(to_string(r.status));
  d["message"] = r.message;
  d["x"] = r.x;
  d["y"] = r.y;
  d["objective"] = r.objective;
  d["primal_residual"] = r.primal_residual;
  d["dual_residual"] = r.dual_residual;
  d["duality_gap"] = r.duality_gap;
  d["iterations"] = r.iterations;
  d["setup_time_s"] = r.setup_time_s;
  d["solve_time_s"] = r.solve_time_s;
  return d;
}

}  // namespace

void BindQp(py::module_& m) {
  py::enum_<QpStatus>(m, "QpStatus", "Outcome of a QP solve (infeasible is an answer).")
      .value("not_solved", QpStatus::kNotSolved)
      .value("solved", QpStatus::kSolved)
      .value("solved_inaccurate", QpStatus::kSolvedInaccurate)
      .value("primal_infeasible", QpStatus::kPrimalInfeasible)
      .value("dual_infeasible", QpStatus::kDualInfeasible)
      .value("max_iterations", QpStatus::kMaxIterations)
      .value("time_limit", QpStatus::kTimeLimit)
      .value("numerical_error", QpStatus::kNumericalError)
      .value("invalid_input", QpStatus::kInvalidInput)
      .value("unsupported", QpStatus::kUnsupported);

  py::enum_<IpmEngine>(m, "IpmEngine", "The linear-algebra engine of the ipm backend.")
      .value("auto", IpmEngine::kAuto)
      .value("kkt", IpmEngine::kKkt)
      .value("normal", IpmEngine::kNormal)
      .value("dense", IpmEngine::kDense)
      .value("riccati", IpmEngine::kRiccati);

  py::enum_<IpmMode>(m, "IpmMode", "What each iteration of the ipm backend computes.")
      .value("robust", IpmMode::kRobust)
      .value("speed", IpmMode::kSpeed);

  py::enum_<IpmDenseKernels>(m, "IpmDenseKernels",
                             "The copy of the dense kernels of ipm's Riccati engine.")
      .value("startup", IpmDenseKernels::kStartup)
      .value("baseline", IpmDenseKernels::kBaseline)
      .value("avx2", IpmDenseKernels::kAvx2);

  py::class_<AdmmSettings>(m, "AdmmSettings", "Settings of the admm backend.")
      .def(py::init<>())
      .def_readwrite("rho", &AdmmSettings::rho)
      .def_readwrite("adaptive_rho", &AdmmSettings::adaptive_rho)
      .def_readwrite("alpha", &AdmmSettings::alpha)
      .def_readwrite("polish", &AdmmSettings::polish)
      .def_readwrite("scaling_iterations", &AdmmSettings::scaling_iterations)
      .def("validate", &AdmmSettings::Validate);

  py::class_<IpmSettings>(m, "IpmSettings", "Settings of the ipm backend.")
      .def(py::init<>())
      .def_readwrite("engine", &IpmSettings::engine)
      .def_readwrite("mode", &IpmSettings::mode)
      .def_readwrite("scaling_iterations", &IpmSettings::scaling_iterations)
      .def_readwrite("rho_init", &IpmSettings::rho_init)
      .def_readwrite("delta_init", &IpmSettings::delta_init)
      .def_readwrite("reg_min", &IpmSettings::reg_min)
      .def_readwrite("delta_min", &IpmSettings::delta_min)
      .def_readwrite("reg_max", &IpmSettings::reg_max)
      .def_readwrite("tau", &IpmSettings::tau)
      .def_readwrite("eps_infeasible", &IpmSettings::eps_infeasible)
      .def_readwrite("infeasible_iterations", &IpmSettings::infeasible_iterations)
      .def_readwrite("inaccurate_factor", &IpmSettings::inaccurate_factor)
      .def_readwrite("warm_margin", &IpmSettings::warm_margin)
      .def_readwrite("dense_max_n", &IpmSettings::dense_max_n)
      .def_readwrite("refinements", &IpmSettings::refinements)
      .def_readwrite("normal_min_flops", &IpmSettings::normal_min_flops)
      .def_readwrite("normal_flop_ratio", &IpmSettings::normal_flop_ratio)
      .def_readwrite("normal_max_entries", &IpmSettings::normal_max_entries)
      .def_readwrite("mu_floor", &IpmSettings::mu_floor)
      .def_readwrite("relative_gap_iterations", &IpmSettings::relative_gap_iterations)
      .def_readwrite("primal_stall_iterations", &IpmSettings::primal_stall_iterations)
      .def_readwrite("dual_stall_iterations", &IpmSettings::dual_stall_iterations)
      .def_readwrite("dense_kernels", &IpmSettings::dense_kernels)
      .def("validate", &IpmSettings::Validate);

  py::class_<ActiveSetSettings>(m, "ActiveSetSettings",
                                "Settings of the active_set backend.")
      .def(py::init<>())
      .def_readwrite("proximal", &ActiveSetSettings::proximal)
      .def("validate", &ActiveSetSettings::Validate);

  py::class_<QpSettings>(
      m, "QpSettings", "Settings of a QP solve: common ones, and admm, ipm, active_set.")
      .def(py::init<>())
      .def_readwrite("eps_abs", &QpSettings::eps_abs)
      .def_readwrite("eps_rel", &QpSettings::eps_rel)
      .def_readwrite("max_iterations", &QpSettings::max_iterations)
      .def_readwrite("time_limit_s", &QpSettings::time_limit_s)
      .def_readwrite("warm_start", &QpSettings::warm_start)
      .def_readwrite("verbose", &QpSettings::verbose)
      .def_readwrite("check_convexity", &QpSettings::check_convexity)
      .def_readwrite("admm", &QpSettings::admm)
      .def_readwrite("ipm", &QpSettings::ipm)
      .def_readwrite("active_set", &QpSettings::active_set)
      .def("validate", &QpSettings::Validate)
      .def_static("for_mpc", &QpSettings::ForMpc)
      .def_static("high_accuracy", &QpSettings::HighAccuracy);

  py::class_<QpProblem>(m, "QpProblem",
                        "min ½xᵀPx + qᵀx + r  s.t.  l ≤ Ax ≤ u. P and A: numpy arrays "
                        "(dense) or scipy.sparse matrices (kept sparse, CSC).")
      .def(py::init(&MakeProblem), py::arg("P"), py::arg("q"), py::arg("A") = py::none(),
           py::arg("l") = py::none(), py::arg("u") = py::none(), py::arg("r") = 0.0,
           py::arg("name") = "")
      .def_readwrite("name", &QpProblem::name)
      // Assignments are checked for type and values; their sizes against the rest
      // at solve time (validate()), so that a problem may be resized field by field.
      .def_property(
          "q", [](const QpProblem& p) -> const Eigen::VectorXd& { return p.q; },
          [](QpProblem& p, const py::object& v) { p.q = ArgVector(v, "q"); },
          py::return_value_policy::reference_internal)
      .def_property(
          "r", [](const QpProblem& p) { return p.r; },
          [](QpProblem& p, double v) { p.r = ArgFinite(v, "r"); })
      .def_property(
          "l", [](const QpProblem& p) -> const Eigen::VectorXd& { return p.l; },
          [](QpProblem& p, const py::object& v) {
            p.l = ArgVector(v, "l", kAnySize, Values::kNoNan);
          },
          py::return_value_policy::reference_internal)
      .def_property(
          "u", [](const QpProblem& p) -> const Eigen::VectorXd& { return p.u; },
          [](QpProblem& p, const py::object& v) {
            p.u = ArgVector(v, "u", kAnySize, Values::kNoNan);
          },
          py::return_value_policy::reference_internal)
      .def_property(
          "P", [](const QpProblem& p) { return FromQpMatrix(p.P); },
          [](QpProblem& p, const py::object& v) {
            p.P = ToQpMatrix(v, "P", kAnySize, kAnySize);
          })
      .def_property(
          "A", [](const QpProblem& p) { return FromQpMatrix(p.A); },
          [](QpProblem& p, const py::object& v) {
            p.A = ToQpMatrix(v, "A", kAnySize, kAnySize);
          })
      .def_property_readonly("n", &QpProblem::n)
      .def_property_readonly("m", &QpProblem::m)
      .def_property_readonly("is_sparse",
                             [](const QpProblem& p) { return !p.P.is_dense(); })
      .def(
          "objective",
          [](const QpProblem& p, const py::object& x) {
            return p.Objective(ArgVector(x, "x", p.n()));
          },
          py::arg("x"))
      .def("validate", &ValidateQpProblem,
           "The reason the data are refused (sizes, NaN, l > u, asymmetry, P not "
           "positive semidefinite), or '' when valid.")
      .def(
          "residuals",
          [](const QpProblem& p, const py::object& x, const py::object& y) {
            const QpResiduals r =
                ComputeQpResiduals(p, ArgVector(x, "x", p.n()), ArgVector(y, "y", p.m()));
            py::dict d;
            d["primal"] = r.primal;
            d["dual"] = r.dual;
            d["duality_gap"] = r.duality_gap;
            return d;
          },
          py::arg("x"), py::arg("y"));

  py::class_<QpResult>(m, "QpResult", "What a solve produced (residuals from the seam).")
      .def_readonly("status", &QpResult::status)
      .def_readonly("message", &QpResult::message)
      .def_readonly("x", &QpResult::x)
      .def_readonly("y", &QpResult::y)
      .def_readonly("objective", &QpResult::objective)
      .def_readonly("primal_residual", &QpResult::primal_residual)
      .def_readonly("dual_residual", &QpResult::dual_residual)
      .def_readonly("duality_gap", &QpResult::duality_gap)
      .def_readonly("iterations", &QpResult::iterations)
      .def_readonly("setup_time_s", &QpResult::setup_time_s)
      .def_readonly("solve_time_s", &QpResult::solve_time_s)
      .def("to_dict", &ResultDict)
      .def("__repr__", [](const QpResult& r) {
        return "QpResult(status=" + std::string(to_string(r.status)) +
               ", objective=" + std::to_string(r.objective) +
               ", iterations=" + std::to_string(r.iterations) + ")";
      });

  py::class_<QpSolver>(m, "QpSolver",
                       "A registered QP backend: setup, then update/warm start/solve.")
      .def_property_readonly("id", [](const QpSolver& s) { return std::string(s.id()); })
      .def("can_solve",
           [](const QpSolver& s, const QpProblem& p) {
             const QpCapability c = s.CanSolve(p);
             return py::make_tuple(c.ok, c.reason);
           })
      .def("setup", &QpSolver::Setup, py::arg("problem"),
           py::arg("settings") = QpSettings(), ReleaseGil())
      .def(
          "update_vectors",
          [](QpSolver& s, const py::object& q, const py::object& l, const py::object& u) {
            s.UpdateVectors(ArgVector(q, "q"),
                            ArgVector(l, "l", kAnySize, Values::kNoNan),
                            ArgVector(u, "u", kAnySize, Values::kNoNan));
          },
          py::arg("q"), py::arg("l"), py::arg("u"))
      .def(
          "update_matrices",
          [](QpSolver& s, const py::object& P, const py::object& A) {
            const QpMatrix p =
                P.is_none() ? QpMatrix() : ToQpMatrix(P, "P", kAnySize, kAnySize);
            const QpMatrix a =
                A.is_none() ? QpMatrix() : ToQpMatrix(A, "A", kAnySize, kAnySize);
            s.UpdateMatrices(p, a);
          },
          py::arg("P") = py::none(), py::arg("A") = py::none())
      .def(
          "warm_start",
          [](QpSolver& s, const py::object& x, const py::object& y) {
            s.WarmStart(ArgVector(x, "x"), ArgVector(y, "y"));
          },
          py::arg("x"), py::arg("y"))
      .def("solve",
           [](QpSolver& s) {
             py::gil_scoped_release release;
             return s
                 .Solve();  // a copy: the solver's own result changes on the next solve
           })
      .def_property_readonly("result", &QpSolver::result,
                             py::return_value_policy::reference_internal);

  m.def(
      "solvers",
      [](bool available_only) {
        py::list ids;
        for (const QpSolverInfo& info : ListQpSolvers()) {
          if (info.available || !available_only) ids.append(info.id);
        }
        return ids;
      },
      py::arg("available_only") = true,
      "The ids of the QP backends of this build (all the registry knows with "
      "available_only=False).");
  m.def(
      "solver_info",
      [] {
        py::list out;
        for (const QpSolverInfo& info : ListQpSolvers()) {
          py::dict d;
          d["id"] = info.id;
          d["description"] = info.description;
          d["available"] = info.available;
          out.append(d);
        }
        return out;
      },
      "Every backend of the registry: id, description, available.");
  m.def("make_solver", &MakeQpSolver, py::arg("id"),
        "A new backend by registry id (ValueError for an unknown or unavailable one).");
  m.def(
      "solve_qp",
      [](const QpProblem& problem, const std::string& solver,
         const QpSettings& settings) {
        std::unique_ptr<QpSolver> s = MakeQpSolver(solver);
        py::gil_scoped_release release;
        return s->Solve(problem, settings);
      },
      py::arg("problem"), py::arg("solver") = "active_set",
      py::arg("settings") = QpSettings(),
      "Set-up and solve with one backend; returns the QpResult.");
  m.def(
      "read_qp_mat", [](const std::string& path) { return ReadQpMatFile(path); },
      py::arg("path"), "A QP from a Maros–Meszaros style .mat file (data/).");
}

}  // namespace ampc::python
