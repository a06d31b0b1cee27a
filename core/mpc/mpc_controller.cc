#include "ampc/core/mpc/mpc_controller.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "ampc/common/interrupt.h"
#include "ampc/core/systems/discretize.h"

namespace ampc {

namespace {

bool AllFinite(const MpcStepData& d) {
  for (const MpcStageModel& m : d.models) {
    if (!m.A.allFinite() || !m.Bu.allFinite() || !m.Bv.allFinite() || !m.C.allFinite() ||
        !m.Dv.allFinite()) {
      return false;
    }
  }
  return d.x0.allFinite() && d.u_prev.allFinite() && d.y_ref.allFinite() &&
         d.u_ref.allFinite() && d.v.allFinite();
}

// Sizes only (NaN/Inf are a runtime failure handled by the fallback, not misuse).
void CheckStepSizes(const MpcProblem& pr, const MpcStepData& d) {
  const bool models_ok = [&] {
    if (d.models.size() != 1 &&
        static_cast<int>(d.models.size()) != pr.prediction_horizon)
      return false;
    for (const MpcStageModel& m : d.models) {
      if (m.A.rows() != pr.nx || m.A.cols() != pr.nx || m.Bu.rows() != pr.nx ||
          m.Bu.cols() != pr.nu || m.Bv.rows() != pr.nx || m.Bv.cols() != pr.nv ||
          m.C.rows() != pr.ny || m.C.cols() != pr.nx || m.Dv.rows() != pr.ny ||
          m.Dv.cols() != pr.nv)
        return false;
    }
    return true;
  }();
  const auto stage_ok = [&](const Eigen::MatrixXd& m, int rows, int full, bool empty_ok) {
    if (empty_ok && m.size() == 0) return true;
    return m.rows() == rows && (m.cols() == 1 || m.cols() == full);
  };
  if (!models_ok || d.x0.size() != pr.nx || d.u_prev.size() != pr.nu ||
      !stage_ok(d.y_ref, pr.ny, pr.prediction_horizon, false) ||
      !stage_ok(d.u_ref, pr.nu, pr.prediction_horizon, true) ||
      !(pr.nv > 0 ? stage_ok(d.v, pr.nv, pr.prediction_horizon + 1, false)
                  : d.v.size() == 0)) {
    d.Validate(pr);  // throws with the field, its size and the expected size
    throw std::invalid_argument("MpcSolver: step data sizes disagree with the problem");
  }
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

std::string_view to_string(MpcFallback fallback) {
  switch (fallback) {
    case MpcFallback::kNone:
      return "none";
    case MpcFallback::kShiftedPlan:
      return "shifted_plan";
    case MpcFallback::kHoldInput:
      return "hold_input";
  }
  return "none";
}

std::string_view to_string(LpvDiscretization discretization) {
  return discretization == LpvDiscretization::kExact ? "exact" : "interpolate";
}

void MpcSolverSettings::Validate() const {
  if (backend.empty()) throw std::invalid_argument("MpcSolverSettings: backend is empty");
  qp.Validate();
}

MpcSolver::MpcSolver(MpcProblem problem, MpcSolverSettings settings)
    : problem_(std::move(problem)), settings_(std::move(settings)) {
  problem_.Validate();
  settings_.Validate();
  builder_ = MakeMpcQpBuilder(settings_.formulation);
  solver_ = MakeQpSolver(settings_.backend);
  report_.u = Eigen::VectorXd::Zero(problem_.nu);
}

void MpcSolver::Reset() {
  have_plan_ = false;
  have_warm_ = false;
  plan_age_ = 0;
  report_ = MpcStepReport{};
  report_.u = Eigen::VectorXd::Zero(problem_.nu);
}

const MpcStepReport& MpcSolver::Solve(const MpcStepData& data) {
  const auto start = std::chrono::steady_clock::now();
  CheckStepSizes(problem_, data);
  report_.model_changed = false;
  if (!AllFinite(data)) {
    report_.status = QpStatus::kInvalidInput;
    report_.iterations = 0;
    report_.solve_time_s = 0.0;
    Fallback(data);
    report_.step_time_s = Seconds(start);
    return report_;
  }
  if (!is_setup_) {
    builder_->Setup(problem_, data);
    solver_->Setup(builder_->qp(), settings_.qp);
    const int p = problem_.prediction_horizon;
    plan_.u.setZero(problem_.nu, p);
    plan_.du.setZero(problem_.nu, p);
    plan_.y.setZero(problem_.ny, p);
    plan_.slack.setZero(builder_->num_slacks());
    z_prev_.setZero(builder_->qp().n());
    y_prev_.setZero(builder_->qp().m());
    z_warm_ = z_prev_;
    y_warm_ = y_prev_;
    is_setup_ = true;
    report_.model_changed = true;
  } else {
    report_.model_changed = builder_->Update(data);
    const QpProblem& qp = builder_->qp();
    if (report_.model_changed) solver_->UpdateMatrices(qp.P, qp.A);
    solver_->UpdateVectors(qp.q, qp.l, qp.u);
    if (settings_.warm_start && have_warm_) {
      builder_->ShiftSolution(z_prev_, y_prev_, &z_warm_, &y_warm_);
      solver_->WarmStart(z_warm_, y_warm_);
    }
  }
  const QpResult& res = solver_->Solve();
  report_.status = res.status;
  report_.iterations = res.iterations;
  report_.solve_time_s = res.solve_time_s;
  const bool ok =
      (res.status == QpStatus::kSolved ||
       (settings_.accept_inaccurate && res.status == QpStatus::kSolvedInaccurate)) &&
      res.x.size() == builder_->qp().n() && res.x.allFinite();
  if (ok) {
    builder_->ExtractPlan(res.x, &plan_);
    have_plan_ = true;
    plan_age_ = 0;
    z_prev_ = res.x;
    if (res.y.size() == y_prev_.size() && res.y.allFinite()) {
      y_prev_ = res.y;
    } else {
      y_prev_.setZero();
    }
    have_warm_ = true;
    report_.u = plan_.u.col(0);
    report_.slack = plan_.max_slack;
    report_.cost = plan_.cost;
    report_.fallback = MpcFallback::kNone;
  } else {
    Fallback(data);
    // Keep shifting the last good solution so the next warm start stays aligned.
    if (have_warm_) {
      builder_->ShiftSolution(z_prev_, y_prev_, &z_warm_, &y_warm_);
      z_prev_.swap(z_warm_);
      y_prev_.swap(y_warm_);
    }
  }
  report_.step_time_s = Seconds(start);
  return report_;
}

void MpcSolver::Fallback(const MpcStepData& data) {
  ++report_.fallback_count;
  report_.slack = std::numeric_limits<double>::quiet_NaN();
  report_.cost = std::numeric_limits<double>::quiet_NaN();
  if (have_plan_ && plan_age_ + 1 < problem_.prediction_horizon) {
    ++plan_age_;
    report_.u = plan_.u.col(plan_age_);
    report_.fallback = MpcFallback::kShiftedPlan;
  } else {
    have_plan_ = false;
    report_.u = data.u_prev;
    report_.fallback = MpcFallback::kHoldInput;
  }
}

void AdaptiveMpcSettings::Validate() const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("AdaptiveMpcSettings: " + what);
  };
  if (!(ts > 0.0) || !std::isfinite(ts)) fail("ts must be finite and > 0");
  if (disturbance_inputs.empty()) fail("disturbance_inputs is empty");
  if (!(initial_covariance > 0.0) || !std::isfinite(initial_covariance)) {
    fail("initial_covariance must be finite and > 0");
  }
  solver.Validate();
}

AdaptiveMpcSettings AdaptiveMpcSettings::PaperTable8() {
  AdaptiveMpcSettings s;
  s.ts = 0.01;
  s.mpc.prediction_horizon = 10;
  s.mpc.control_horizon = 2;
  s.mpc.output_weight = Eigen::MatrixXd::Ones(1, 1);
  s.mpc.input_weight = Eigen::MatrixXd::Zero(1, 1);
  s.mpc.input_rate_weight = Eigen::MatrixXd::Constant(1, 1, 0.1);
  s.disturbance_inputs = {1};
  return s;
}

AdaptiveMpcController::AdaptiveMpcController(const LpvModel& model,
                                             AdaptiveMpcSettings settings)
    : settings_(std::move(settings)) {
  settings_.Validate();
  if (model.empty())
    throw std::invalid_argument("AdaptiveMpcController: empty LPV model");
  nx_plant_ = model.nx();
  const int nd = static_cast<int>(settings_.disturbance_inputs.size());
  std::vector<LpvPoint> points;
  DisturbanceAugmentedModel aug;
  for (const LpvPoint& pt : model.points()) {
    ThrowIfInterrupted();  // a design per grid point: a large grid stops promptly
    StateSpace d = pt.model;
    if (!d.IsDiscrete()) {
      d = DiscretizeZoh(d, settings_.ts);
    } else if (std::abs(d.ts - settings_.ts) > 1e-12 * settings_.ts) {
      throw std::invalid_argument(
          "AdaptiveMpcController: LPV model is discrete at ts = " + std::to_string(d.ts) +
          " s, settings.ts = " + std::to_string(settings_.ts) + " s");
    }
    aug = AugmentInputDisturbance(d, settings_.disturbance_inputs);
    if (aug.model.D.cwiseAbs().maxCoeff() > 0.0) {
      throw std::invalid_argument(
          "AdaptiveMpcController: the model has feedthrough from a manipulated input "
          "(the MPC prediction model needs D_u = 0)");
    }
    points.push_back({pt.rho, aug.model, {}, {}});
  }
  augmented_ = LpvModel(model.parameter_name(), std::move(points));
  if (settings_.discretization == LpvDiscretization::kExact &&
      !model.points().front().model.IsDiscrete() && model.points().size() > 1) {
    continuous_ = model;
  }
  G_ = aug.G;
  const int nxa = augmented_.nx(), nu = augmented_.nu(), ny = augmented_.ny();
  if (nu < 1) {
    throw std::invalid_argument(
        "AdaptiveMpcController: every input is a disturbance; none left to manipulate");
  }
  const auto check_square = [](const Eigen::MatrixXd& m, int n, const char* name) {
    if (m.size() != 0 && (m.rows() != n || m.cols() != n)) {
      throw std::invalid_argument(std::string("AdaptiveMpcSettings: ") + name + " is " +
                                  SizeString(m) + ", expected " + std::to_string(n) +
                                  "×" + std::to_string(n));
    }
  };
  check_square(settings_.state_noise, nx_plant_, "state_noise");
  check_square(settings_.disturbance_noise, nd, "disturbance_noise");
  check_square(settings_.measurement_noise, ny, "measurement_noise");
  Q_ = Eigen::MatrixXd::Zero(nxa, nxa);
  if (settings_.state_noise.size() != 0) {
    Q_.topLeftCorner(nx_plant_, nx_plant_) = settings_.state_noise;
  }
  const Eigen::MatrixXd Qd = settings_.disturbance_noise.size() != 0
                                 ? settings_.disturbance_noise
                                 : Eigen::MatrixXd::Identity(nd, nd);
  Q_ += G_ * Qd * G_.transpose();
  const Eigen::MatrixXd R = settings_.measurement_noise.size() != 0
                                ? settings_.measurement_noise
                                : Eigen::MatrixXd::Identity(ny, ny);
  filter_ = std::make_unique<TimeVaryingKalmanFilter>(
      Q_, R, Eigen::MatrixXd(), Eigen::VectorXd::Zero(nxa),
      settings_.initial_covariance * Eigen::MatrixXd::Identity(nxa, nxa));

  MpcProblem pr = settings_.mpc;
  pr.nx = nxa;
  pr.nu = nu;
  pr.nv = 0;
  pr.ny = ny;
  mpc_ = std::make_unique<MpcSolver>(std::move(pr), settings_.solver);
  settings_.mpc = mpc_->problem();

  model_ = augmented_.points().front().model;
  data_.models.resize(1);
  data_.models[0].A = model_.A;
  data_.models[0].Bu = model_.B;
  data_.models[0].Bv.resize(nxa, 0);
  data_.models[0].C = model_.C;
  data_.models[0].Dv.resize(ny, 0);
  data_.x0 = Eigen::VectorXd::Zero(nxa);
  data_.u_prev = Eigen::VectorXd::Zero(nu);
  data_.y_ref = Eigen::MatrixXd::Zero(ny, 1);
  u_prev_ = Eigen::VectorXd::Zero(nu);
}

void AdaptiveMpcController::Reset(const Eigen::VectorXd& x0,
                                  const Eigen::VectorXd& u_prev) {
  const int nxa = augmented_.nx();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(nxa);
  if (x0.size() == nxa) {
    x = x0;
  } else if (x0.size() == nx_plant_) {
    x.head(nx_plant_) = x0;
  } else if (x0.size() != 0) {
    throw std::invalid_argument("AdaptiveMpcController::Reset: x0 has size " +
                                std::to_string(x0.size()) + ", expected " +
                                std::to_string(nxa) + " or " + std::to_string(nx_plant_));
  }
  if (u_prev.size() != 0 && u_prev.size() != u_prev_.size()) {
    throw std::invalid_argument("AdaptiveMpcController::Reset: u_prev has size " +
                                std::to_string(u_prev.size()) + ", expected " +
                                std::to_string(u_prev_.size()));
  }
  u_prev_ = u_prev.size() != 0 ? u_prev : Eigen::VectorXd::Zero(u_prev_.size());
  filter_->Reset(x, settings_.initial_covariance * Eigen::MatrixXd::Identity(nxa, nxa));
  mpc_->Reset();
}

const MpcStepReport& AdaptiveMpcController::Step(const Eigen::VectorXd& y, double rho,
                                                 const Eigen::MatrixXd& reference) {
  // A non-finite y would enter the estimate and stay there (every later x̂ and u NaN):
  // refused, like a non-finite ρ or reference, before anything changes.
  if (!y.allFinite()) {
    throw std::invalid_argument("AdaptiveMpcController::Step: y: not finite");
  }
  if (!std::isfinite(rho)) {
    throw std::invalid_argument("AdaptiveMpcController::Step: rho: not finite");
  }
  if (!reference.allFinite()) {
    throw std::invalid_argument("AdaptiveMpcController::Step: reference: not finite");
  }
  if (continuous_.empty()) {
    augmented_.AtInto(rho, &model_, settings_.extrapolation);
  } else {
    continuous_.AtInto(rho, &continuous_at_, settings_.extrapolation);
    model_ = AugmentInputDisturbance(DiscretizeZoh(continuous_at_, settings_.ts),
                                     settings_.disturbance_inputs)
                 .model;
  }
  const Eigen::VectorXd& x_hat = filter_->Correct(model_, y);
  MpcStageModel& m = data_.models[0];
  m.A = model_.A;
  m.Bu = model_.B;
  m.C = model_.C;
  data_.x0 = x_hat;
  data_.u_prev = u_prev_;
  data_.y_ref = reference;
  const MpcStepReport& report = mpc_->Solve(data_);
  mpc_->MarkScheduleClamped(
      augmented_.points().size() > 1 &&
      (rho < augmented_.points().front().rho || rho > augmented_.points().back().rho));
  u_prev_ = report.u;
  filter_->Predict(model_, u_prev_);
  return report;
}

}  // namespace ampc
