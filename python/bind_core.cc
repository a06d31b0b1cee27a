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

void BindCore(py::module_& m) {
  py::class_<StateSpace>(m, "StateSpace",
                         "x' = Ax + Bu, y = Cx + Du (ts = 0), or sampled at ts > 0 s.")
      .def(py::init([](Eigen::MatrixXd A, Eigen::MatrixXd B, Eigen::MatrixXd C,
                       std::optional<Eigen::MatrixXd> D, double ts) {
             return MakeStateSpace(std::move(A), std::move(B), std::move(C),
                                   D.value_or(Eigen::MatrixXd()), ts);
           }),
           py::arg("A"), py::arg("B"), py::arg("C"), py::arg("D") = py::none(),
           py::arg("ts") = 0.0)
      .def_readwrite("A", &StateSpace::A)
      .def_readwrite("B", &StateSpace::B)
      .def_readwrite("C", &StateSpace::C)
      .def_readwrite("D", &StateSpace::D)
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
  m.def("discretize_zoh", &DiscretizeZoh, py::arg("sys"), py::arg("ts"));
  m.def("discretize_tustin", &DiscretizeTustin, py::arg("sys"), py::arg("ts"));

  py::class_<LqrResult>(m, "LqrResult")
      .def_readonly("K", &LqrResult::K)
      .def_readonly("S", &LqrResult::S)
      .def_readonly("closed_loop_poles", &LqrResult::closed_loop_poles);
  m.def(
      "lqr",
      [](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
         const Eigen::MatrixXd& R,
         bool discrete) { return discrete ? Dlqr(A, B, Q, R) : Lqr(A, B, Q, R); },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("discrete") = false,
      "LQR gain K (u = −Kx), Riccati solution S and closed-loop poles.");

  py::enum_<Extrapolation>(m, "Extrapolation")
      .value("error", Extrapolation::kError)
      .value("clamp", Extrapolation::kClamp)
      .value("linear", Extrapolation::kLinear);

  py::class_<LpvPoint>(m, "LpvPoint")
      .def(py::init([](double rho, StateSpace model, std::optional<Eigen::VectorXd> x_op,
                       std::optional<Eigen::VectorXd> u_op) {
             return LpvPoint{rho, std::move(model), x_op.value_or(Eigen::VectorXd()),
                             u_op.value_or(Eigen::VectorXd())};
           }),
           py::arg("rho"), py::arg("model"), py::arg("x_op") = py::none(),
           py::arg("u_op") = py::none())
      .def_readwrite("rho", &LpvPoint::rho)
      .def_readwrite("model", &LpvPoint::model)
      .def_readwrite("x_op", &LpvPoint::x_op)
      .def_readwrite("u_op", &LpvPoint::u_op);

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

  py::class_<MpcProblem>(
      m, "MpcProblem", "Horizons, weights and bounds of a linear MPC (paper eq. 18–25).")
      .def(py::init<>())
      .def_readwrite("nx", &MpcProblem::nx)
      .def_readwrite("nu", &MpcProblem::nu)
      .def_readwrite("nv", &MpcProblem::nv)
      .def_readwrite("ny", &MpcProblem::ny)
      .def_readwrite("prediction_horizon", &MpcProblem::prediction_horizon)
      .def_readwrite("control_horizon", &MpcProblem::control_horizon)
      .def_readwrite("move_blocks", &MpcProblem::move_blocks)
      .def_readwrite("output_weight", &MpcProblem::output_weight)
      .def_readwrite("input_weight", &MpcProblem::input_weight)
      .def_readwrite("input_rate_weight", &MpcProblem::input_rate_weight)
      .def_readwrite("u_min", &MpcProblem::u_min)
      .def_readwrite("u_max", &MpcProblem::u_max)
      .def_readwrite("du_min", &MpcProblem::du_min)
      .def_readwrite("du_max", &MpcProblem::du_max)
      .def_readwrite("y_min", &MpcProblem::y_min)
      .def_readwrite("y_max", &MpcProblem::y_max)
      .def_readwrite("y_min_soft", &MpcProblem::y_min_soft)
      .def_readwrite("y_max_soft", &MpcProblem::y_max_soft)
      .def_readwrite("slack_mode", &MpcProblem::slack_mode)
      .def_readwrite("slack_weight", &MpcProblem::slack_weight)
      .def_readwrite("slack_linear_weight", &MpcProblem::slack_linear_weight)
      .def("validate", &MpcProblem::Validate);

  py::class_<MpcStageModel>(m, "MpcStageModel")
      .def(py::init([](Eigen::MatrixXd A, Eigen::MatrixXd Bu, Eigen::MatrixXd C,
                       py::object Bv, py::object Dv) {
             MpcStageModel s;
             s.A = std::move(A);
             s.Bu = std::move(Bu);
             s.C = std::move(C);
             s.Bv = Bv.is_none() ? Eigen::MatrixXd(s.A.rows(), 0)
                                 : Bv.cast<Eigen::MatrixXd>();
             s.Dv = Dv.is_none() ? Eigen::MatrixXd(s.C.rows(), 0)
                                 : Dv.cast<Eigen::MatrixXd>();
             return s;
           }),
           py::arg("A"), py::arg("Bu"), py::arg("C"), py::arg("Bv") = py::none(),
           py::arg("Dv") = py::none())
      .def_readwrite("A", &MpcStageModel::A)
      .def_readwrite("Bu", &MpcStageModel::Bu)
      .def_readwrite("Bv", &MpcStageModel::Bv)
      .def_readwrite("C", &MpcStageModel::C)
      .def_readwrite("Dv", &MpcStageModel::Dv);

  py::class_<MpcStepData>(m, "MpcStepData", "What changes at every sample.")
      .def(py::init<>())
      .def_readwrite("models", &MpcStepData::models)
      .def_readwrite("x0", &MpcStepData::x0)
      .def_readwrite("u_prev", &MpcStepData::u_prev)
      .def_readwrite("y_ref", &MpcStepData::y_ref)
      .def_readwrite("u_ref", &MpcStepData::u_ref)
      .def_readwrite("v", &MpcStepData::v);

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

  py::class_<AdaptiveMpcSettings>(m, "AdaptiveMpcSettings")
      .def(py::init<>())
      .def_readwrite("ts", &AdaptiveMpcSettings::ts)
      .def_readwrite("mpc", &AdaptiveMpcSettings::mpc)
      .def_readwrite("disturbance_inputs", &AdaptiveMpcSettings::disturbance_inputs)
      .def_readwrite("state_noise", &AdaptiveMpcSettings::state_noise)
      .def_readwrite("disturbance_noise", &AdaptiveMpcSettings::disturbance_noise)
      .def_readwrite("measurement_noise", &AdaptiveMpcSettings::measurement_noise)
      .def_readwrite("initial_covariance", &AdaptiveMpcSettings::initial_covariance)
      .def_readwrite("extrapolation", &AdaptiveMpcSettings::extrapolation)
      .def_readwrite("solver", &AdaptiveMpcSettings::solver)
      .def("validate", &AdaptiveMpcSettings::Validate)
      .def_static("paper_table8", &AdaptiveMpcSettings::PaperTable8);

  py::class_<AdaptiveMpcController>(
      m, "AdaptiveMpcController",
      "The adaptive MPC of paper §VII: LPV model frozen at ρ(k), Kalman filter, QP.")
      .def(py::init<const LpvModel&, AdaptiveMpcSettings>(), py::arg("model"),
           py::arg("settings"))
      // The report is the controller's own (a view, valid until the next step).
      .def("step", &AdaptiveMpcController::Step, py::arg("y"), py::arg("rho"),
           py::arg("reference"), py::return_value_policy::reference_internal)
      .def(
          "reset",
          [](AdaptiveMpcController& c, std::optional<Eigen::VectorXd> x0,
             std::optional<Eigen::VectorXd> u_prev) {
            c.Reset(x0.value_or(Eigen::VectorXd()), u_prev.value_or(Eigen::VectorXd()));
          },
          py::arg("x0") = py::none(), py::arg("u_prev") = py::none())
      .def_property_readonly("state_estimate", &AdaptiveMpcController::state_estimate,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("augmented_model", &AdaptiveMpcController::augmented_model,
                             py::return_value_policy::reference_internal)
      .def_property_readonly("nx_plant", &AdaptiveMpcController::nx_plant);
}

}  // namespace ampc::python
