// core/: linear state-space models, discretization, LQR, LPV models and their file, the
// MPC problem and the MPC controllers on the QP seam.

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "ampc/core/design/lqr.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_file.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "bindings_internal.h"

namespace ampc::python {
namespace {

// A matrix field as a property: read as a view of the C++ member, assigned through the
// array checks (type, finite values; the sizes at validate() or use).
template <typename Class>
void MatrixField(py::class_<Class>& c, const char* name, Eigen::MatrixXd Class::*member,
                 Values values = Values::kFinite) {
  const std::string field = name;
  c.def_property(
      name, [member](const Class& o) -> const Eigen::MatrixXd& { return o.*member; },
      [member, field, values](Class& o, const py::object& v) {
        o.*member = ArgMatrix(v, field, kAnySize, kAnySize, values);
      },
      py::return_value_policy::reference_internal);
}

// A vector field as a property, as MatrixField.
template <typename Class>
void VectorField(py::class_<Class>& c, const char* name, Eigen::VectorXd Class::*member,
                 Values values = Values::kFinite) {
  const std::string field = name;
  c.def_property(
      name, [member](const Class& o) -> const Eigen::VectorXd& { return o.*member; },
      [member, field, values](Class& o, const py::object& v) {
        o.*member = ArgVector(v, field, kAnySize, values);
      },
      py::return_value_policy::reference_internal);
}

}  // namespace

void BindCore(py::module_& m) {
  py::class_<StateSpace> state_space(
      m, "StateSpace", "x' = Ax + Bu, y = Cx + Du (ts = 0), or sampled at ts > 0 s.");
  state_space
      .def(py::init([](const py::object& A, const py::object& B, const py::object& C,
                       const py::object& D, double ts) {
             Eigen::MatrixXd a = ArgMatrix(A, "A");
             const Eigen::Index n = a.rows();
             if (a.cols() != n) {
               throw py::value_error("A: shape (" + std::to_string(a.rows()) + ", " +
                                     std::to_string(a.cols()) + "), expected square");
             }
             Eigen::MatrixXd b = ArgMatrix(B, "B", n);
             Eigen::MatrixXd c = ArgMatrix(C, "C", kAnySize, n);
             Eigen::MatrixXd d =
                 D.is_none() ? Eigen::MatrixXd() : ArgMatrix(D, "D", c.rows(), b.cols());
             return MakeStateSpace(std::move(a), std::move(b), std::move(c), std::move(d),
                                   ArgFinite(ts, "ts"));
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D") = py::none(),
           py::arg("ts") = 0.0)
      .def_readwrite("ts", &StateSpace::ts)
      .def_property_readonly("nx", &StateSpace::nx)
      .def_property_readonly("nu", &StateSpace::nu)
      .def_property_readonly("ny", &StateSpace::ny)
      .def_property_readonly("is_discrete", &StateSpace::IsDiscrete)
      .def("validate", &StateSpace::Validate)
      .def("__repr__", [](const StateSpace& s) {
        return "StateSpace(nx=" + std::to_string(s.nx()) +
               ", nu=" + std::to_string(s.nu()) + ", ny=" + std::to_string(s.ny()) +
               ", ts=" + std::to_string(s.ts) + ")";
      });
  MatrixField(state_space, "A", &StateSpace::A);
  MatrixField(state_space, "B", &StateSpace::B);
  MatrixField(state_space, "C", &StateSpace::C);
  MatrixField(state_space, "D", &StateSpace::D);
  m.def("discretize_zoh", &DiscretizeZoh, py::arg("sys"), py::arg("ts"));
  m.def("discretize_tustin", &DiscretizeTustin, py::arg("sys"), py::arg("ts"));

  py::class_<LqrResult>(m, "LqrResult")
      .def_readonly("K", &LqrResult::K)
      .def_readonly("S", &LqrResult::S)
      .def_readonly("closed_loop_poles", &LqrResult::closed_loop_poles);
  m.def(
      "lqr",
      [](const py::object& A, const py::object& B, const py::object& Q,
         const py::object& R, bool discrete) {
        const Eigen::MatrixXd a = ArgMatrix(A, "A");
        const Eigen::Index n = a.rows();
        const Eigen::MatrixXd b = ArgMatrix(B, "B", n);
        const Eigen::MatrixXd q = ArgMatrix(Q, "Q", n, n);
        const Eigen::MatrixXd r = ArgMatrix(R, "R", b.cols(), b.cols());
        if (a.cols() != n) {
          throw py::value_error("A: shape (" + std::to_string(n) + ", " +
                                std::to_string(a.cols()) + "), expected square");
        }
        return discrete ? Dlqr(a, b, q, r) : Lqr(a, b, q, r);
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("discrete") = false,
      "LQR gain K (u = −Kx), Riccati solution S and closed-loop poles.");

  py::enum_<Extrapolation>(m, "Extrapolation")
      .value("error", Extrapolation::kError)
      .value("clamp", Extrapolation::kClamp)
      .value("linear", Extrapolation::kLinear);

  py::class_<LpvPoint> lpv_point(m, "LpvPoint");
  lpv_point
      .def(py::init([](double rho, StateSpace model, const py::object& x_op,
                       const py::object& u_op) {
             Eigen::VectorXd x =
                 x_op.is_none() ? Eigen::VectorXd() : ArgVector(x_op, "x_op", model.nx());
             Eigen::VectorXd u =
                 u_op.is_none() ? Eigen::VectorXd() : ArgVector(u_op, "u_op", model.nu());
             return LpvPoint{ArgFinite(rho, "rho"), std::move(model), std::move(x),
                             std::move(u)};
           }),
           py::arg("rho"), py::arg("model"), py::arg("x_op") = py::none(),
           py::arg("u_op") = py::none())
      .def_readwrite("rho", &LpvPoint::rho)
      .def_readwrite("model", &LpvPoint::model);

  VectorField(lpv_point, "x_op", &LpvPoint::x_op, Values::kFinite);
  VectorField(lpv_point, "u_op", &LpvPoint::u_op, Values::kFinite);

  py::class_<LpvModel>(m, "LpvModel",
                       "Local linear models on a grid of ρ, interpolated linearly.")
      .def(py::init<std::string, std::vector<LpvPoint>>(), py::arg("parameter_name"),
           py::arg("points"))
      .def_property_readonly("parameter_name", &LpvModel::parameter_name)
      .def_property_readonly("points", &LpvModel::points)
      .def_property_readonly("grid", &LpvModel::grid)
      .def_property_readonly("ts", &LpvModel::ts)
      .def_property_readonly("nx", &LpvModel::nx)
      .def_property_readonly("nu", &LpvModel::nu)
      .def_property_readonly("ny", &LpvModel::ny)
      .def("at", &LpvModel::At, py::arg("rho"),
           py::arg("extrapolation") = Extrapolation::kError);

  py::class_<LpvFilePoint>(m, "LpvFilePoint")
      .def_readonly("rho", &LpvFilePoint::rho)
      .def_readonly("continuous", &LpvFilePoint::continuous)
      .def_readonly("discrete", &LpvFilePoint::discrete)
      .def_readonly("x_op", &LpvFilePoint::x_op)
      .def_readonly("u_op", &LpvFilePoint::u_op)
      .def_readonly("innovation_gain", &LpvFilePoint::innovation_gain)
      .def_readonly("note", &LpvFilePoint::note)
      .def_readonly("fit", &LpvFilePoint::fit);
  py::class_<LpvFile>(m, "LpvFile", "The content of an LPV model file (YAML).")
      .def_readonly("parameter", &LpvFile::parameter)
      .def_readonly("ts", &LpvFile::ts)
      .def_readonly("source", &LpvFile::source)
      .def_readonly("states", &LpvFile::states)
      .def_readonly("inputs", &LpvFile::inputs)
      .def_readonly("outputs", &LpvFile::outputs)
      .def_readonly("points", &LpvFile::points)
      .def("discrete", &LpvFile::Discrete)
      .def("continuous", &LpvFile::Continuous)
      .def("to_yaml", &LpvFileToYaml);
  m.def("read_lpv_file", &ReadLpvFile, py::arg("path"));
  m.def("parse_lpv_file", &ParseLpvFile, py::arg("yaml_text"),
        py::arg("source") = "<string>");

  // --- MPC ---
  py::enum_<MpcFormulation>(m, "MpcFormulation")
      .value("condensed", MpcFormulation::kCondensed)
      .value("sparse", MpcFormulation::kSparse)
      .value("stagewise", MpcFormulation::kStagewise);
  py::enum_<MpcSlackMode>(m, "MpcSlackMode")
      .value("per_constraint", MpcSlackMode::kPerConstraint)
      .value("per_output", MpcSlackMode::kPerOutput)
      .value("single", MpcSlackMode::kSingle);
  py::enum_<MpcFallback>(m, "MpcFallback")
      .value("none", MpcFallback::kNone)
      .value("shifted_plan", MpcFallback::kShiftedPlan)
      .value("hold_input", MpcFallback::kHoldInput);

  py::class_<MpcProblem> mpc_problem(
      m, "MpcProblem", "Horizons, weights and bounds of a linear MPC (paper eq. 18–25).");
  mpc_problem.def(py::init<>())
      .def_readwrite("nx", &MpcProblem::nx)
      .def_readwrite("nu", &MpcProblem::nu)
      .def_readwrite("nv", &MpcProblem::nv)
      .def_readwrite("ny", &MpcProblem::ny)
      .def_readwrite("prediction_horizon", &MpcProblem::prediction_horizon)
      .def_readwrite("control_horizon", &MpcProblem::control_horizon)
      .def_readwrite("move_blocks", &MpcProblem::move_blocks)
      .def_readwrite("y_min_soft", &MpcProblem::y_min_soft)
      .def_readwrite("y_max_soft", &MpcProblem::y_max_soft)
      .def_readwrite("slack_mode", &MpcProblem::slack_mode)
      .def_readwrite("slack_weight", &MpcProblem::slack_weight)
      .def_readwrite("slack_linear_weight", &MpcProblem::slack_linear_weight)
      .def("validate", &MpcProblem::Validate);

  MatrixField(mpc_problem, "output_weight", &MpcProblem::output_weight, Values::kNoNan);
  MatrixField(mpc_problem, "input_weight", &MpcProblem::input_weight, Values::kNoNan);
  MatrixField(mpc_problem, "input_rate_weight", &MpcProblem::input_rate_weight,
              Values::kNoNan);
  VectorField(mpc_problem, "u_min", &MpcProblem::u_min, Values::kNoNan);
  VectorField(mpc_problem, "u_max", &MpcProblem::u_max, Values::kNoNan);
  VectorField(mpc_problem, "du_min", &MpcProblem::du_min, Values::kNoNan);
  VectorField(mpc_problem, "du_max", &MpcProblem::du_max, Values::kNoNan);
  VectorField(mpc_problem, "y_min", &MpcProblem::y_min, Values::kNoNan);
  VectorField(mpc_problem, "y_max", &MpcProblem::y_max, Values::kNoNan);

  py::class_<MpcStageModel> stage(m, "MpcStageModel");
  stage.def(py::init([](const py::object& A, const py::object& Bu, const py::object& C,
                        const py::object& Bv, const py::object& Dv) {
              MpcStageModel s;
              s.A = ArgMatrix(A, "A");
              const Eigen::Index n = s.A.rows();
              if (s.A.cols() != n) {
                throw py::value_error("A: shape (" + std::to_string(n) + ", " +
                                      std::to_string(s.A.cols()) + "), expected square");
              }
              s.Bu = ArgMatrix(Bu, "Bu", n);
              s.C = ArgMatrix(C, "C", kAnySize, n);
              s.Bv = Bv.is_none() ? Eigen::MatrixXd(n, 0) : ArgMatrix(Bv, "Bv", n);
              s.Dv = Dv.is_none() ? Eigen::MatrixXd(s.C.rows(), 0)
                                  : ArgMatrix(Dv, "Dv", s.C.rows(), s.Bv.cols());
              return s;
            }),
            py::arg("A"), py::arg("Bu"), py::arg("C"), py::arg("Bv") = py::none(),
            py::arg("Dv") = py::none());
  MatrixField(stage, "A", &MpcStageModel::A);
  MatrixField(stage, "Bu", &MpcStageModel::Bu);
  MatrixField(stage, "Bv", &MpcStageModel::Bv);
  MatrixField(stage, "C", &MpcStageModel::C);
  MatrixField(stage, "Dv", &MpcStageModel::Dv);

  // Non-finite data is the solver's answer (invalid_input with the fallback), as in C++.
  py::class_<MpcStepData> step_data(m, "MpcStepData", "What changes at every sample.");
  step_data.def(py::init<>()).def_readwrite("models", &MpcStepData::models);

  VectorField(step_data, "x0", &MpcStepData::x0, Values::kAny);
  VectorField(step_data, "u_prev", &MpcStepData::u_prev, Values::kAny);
  MatrixField(step_data, "y_ref", &MpcStepData::y_ref, Values::kAny);
  MatrixField(step_data, "u_ref", &MpcStepData::u_ref, Values::kAny);
  MatrixField(step_data, "v", &MpcStepData::v, Values::kAny);

  py::class_<MpcPlan>(m, "MpcPlan")
      .def_readonly("u", &MpcPlan::u)
      .def_readonly("du", &MpcPlan::du)
      .def_readonly("y", &MpcPlan::y)
      .def_readonly("slack", &MpcPlan::slack)
      .def_readonly("cost", &MpcPlan::cost)
      .def_readonly("max_slack", &MpcPlan::max_slack);

  py::class_<MpcSolverSettings>(m, "MpcSolverSettings")
      .def(py::init<>())
      .def_readwrite("formulation", &MpcSolverSettings::formulation)
      .def_readwrite("backend", &MpcSolverSettings::backend)
      .def_readwrite("qp", &MpcSolverSettings::qp)
      .def_readwrite("warm_start", &MpcSolverSettings::warm_start)
      .def_readwrite("accept_inaccurate", &MpcSolverSettings::accept_inaccurate);

  py::class_<MpcStepReport>(m, "MpcStepReport", "What one MPC sample reports.")
      .def_readonly("status", &MpcStepReport::status)
      .def_readonly("iterations", &MpcStepReport::iterations)
      .def_readonly("solve_time_s", &MpcStepReport::solve_time_s)
      .def_readonly("step_time_s", &MpcStepReport::step_time_s)
      .def_readonly("slack", &MpcStepReport::slack)
      .def_readonly("cost", &MpcStepReport::cost)
      .def_readonly("model_changed", &MpcStepReport::model_changed)
      .def_readonly("fallback", &MpcStepReport::fallback)
      .def_readonly("fallback_count", &MpcStepReport::fallback_count)
      .def_readonly("rho_clamped", &MpcStepReport::rho_clamped)
      .def_readonly("u", &MpcStepReport::u);

  py::class_<MpcSolver>(m, "MpcSolver",
                        "One MPC problem solved every sample through a registry backend.")
      .def(py::init<MpcProblem, MpcSolverSettings>(), py::arg("problem"),
           py::arg("settings") = MpcSolverSettings())
      // The report is the solver's own (a view, valid until the next solve).
      .def("solve", &MpcSolver::Solve, py::arg("data"),
           py::return_value_policy::reference_internal, ReleaseGil())
      .def("reset", &MpcSolver::Reset)
      .def_property_readonly("plan", &MpcSolver::plan,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("qp", [](const MpcSolver& s) { return s.builder().qp(); });

  py::class_<AdaptiveMpcSettings> adaptive_settings(m, "AdaptiveMpcSettings");
  adaptive_settings.def(py::init<>())
      .def_readwrite("ts", &AdaptiveMpcSettings::ts)
      .def_readwrite("mpc", &AdaptiveMpcSettings::mpc)
      .def_readwrite("disturbance_inputs", &AdaptiveMpcSettings::disturbance_inputs)
      .def_readwrite("initial_covariance", &AdaptiveMpcSettings::initial_covariance)
      .def_readwrite("extrapolation", &AdaptiveMpcSettings::extrapolation)
      .def_readwrite("solver", &AdaptiveMpcSettings::solver)
      .def("validate", &AdaptiveMpcSettings::Validate)
      .def_static("paper_table8", &AdaptiveMpcSettings::PaperTable8);

  MatrixField(adaptive_settings, "state_noise", &AdaptiveMpcSettings::state_noise,
              Values::kNoNan);
  MatrixField(adaptive_settings, "disturbance_noise",
              &AdaptiveMpcSettings::disturbance_noise, Values::kNoNan);
  MatrixField(adaptive_settings, "measurement_noise",
              &AdaptiveMpcSettings::measurement_noise, Values::kNoNan);

  py::class_<AdaptiveMpcController>(
      m, "AdaptiveMpcController",
      "The adaptive MPC of paper §VII: LPV model frozen at ρ(k), Kalman filter, QP.")
      .def(py::init<const LpvModel&, AdaptiveMpcSettings>(), py::arg("model"),
           py::arg("settings"))
      // The report is the controller's own (a view, valid until the next step).
      // A non-finite y, ρ or reference raises ValueError naming it; the controller is
      // left as it was (the C++ Step refuses them too, before the estimate changes).
      .def(
          "step",
          [](AdaptiveMpcController& c, const py::object& y, double rho,
             const py::object& reference) -> const MpcStepReport& {
            return c.Step(ArgVector(y, "y"), ArgFinite(rho, "rho"),
                          ArgMatrix(reference, "reference"));
          },
          py::arg("y"), py::arg("rho"), py::arg("reference"),
          py::return_value_policy::reference_internal)
      .def(
          "reset",
          [](AdaptiveMpcController& c, const py::object& x0, const py::object& u_prev) {
            c.Reset(x0.is_none() ? Eigen::VectorXd() : ArgVector(x0, "x0"),
                    u_prev.is_none() ? Eigen::VectorXd() : ArgVector(u_prev, "u_prev"));
          },
          py::arg("x0") = py::none(), py::arg("u_prev") = py::none())
      .def_property_readonly("state_estimate", &AdaptiveMpcController::state_estimate,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("augmented_model", &AdaptiveMpcController::augmented_model,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("nx_plant", &AdaptiveMpcController::nx_plant);
}

}  // namespace ampc::python
