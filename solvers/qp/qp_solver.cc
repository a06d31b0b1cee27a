#include "ampc/solvers/qp/qp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace ampc {

std::string_view to_string(IpmEngine engine) {
  switch (engine) {
    case IpmEngine::kAuto:
      return "auto";
    case IpmEngine::kKkt:
      return "kkt";
    case IpmEngine::kNormal:
      return "normal";
    case IpmEngine::kDense:
      return "dense";
    case IpmEngine::kRiccati:
      return "riccati";
  }
  return "auto";
}

IpmEngine ParseIpmEngine(std::string_view name) {
  for (IpmEngine e : {IpmEngine::kAuto, IpmEngine::kKkt, IpmEngine::kNormal,
                      IpmEngine::kDense, IpmEngine::kRiccati}) {
    if (name == to_string(e)) return e;
  }
  throw std::invalid_argument("settings.ipm.engine: unknown engine '" +
                              std::string(name) +
                              "' (expected auto, kkt, normal, dense or riccati)");
}

std::string_view to_string(IpmMode mode) {
  return mode == IpmMode::kSpeed ? "speed" : "robust";
}

IpmMode ParseIpmMode(std::string_view name) {
  for (IpmMode m : {IpmMode::kRobust, IpmMode::kSpeed}) {
    if (name == to_string(m)) return m;
  }
  throw std::invalid_argument("settings.ipm.mode: unknown mode '" + std::string(name) +
                              "' (expected robust or speed)");
}

std::string_view to_string(QpStatus status) {
  switch (status) {
    case QpStatus::kNotSolved:
      return "not_solved";
    case QpStatus::kSolved:
      return "solved";
    case QpStatus::kSolvedInaccurate:
      return "solved_inaccurate";
    case QpStatus::kPrimalInfeasible:
      return "primal_infeasible";
    case QpStatus::kDualInfeasible:
      return "dual_infeasible";
    case QpStatus::kMaxIterations:
      return "max_iterations";
    case QpStatus::kTimeLimit:
      return "time_limit";
    case QpStatus::kNumericalError:
      return "numerical_error";
    case QpStatus::kInvalidInput:
      return "invalid_input";
    case QpStatus::kUnsupported:
      return "unsupported";
  }
  return "not_solved";
}

namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("settings." + field + " must be " + what);
}

bool Positive(double v) { return v > 0.0 && std::isfinite(v); }

}  // namespace

void AdmmSettings::Validate() const {
  if (!Positive(rho)) Fail("admm.rho", "> 0");
  if (!(alpha > 0.0 && alpha < 2.0)) Fail("admm.alpha", "in (0, 2)");
  if (scaling_iterations < 0) Fail("admm.scaling_iterations", ">= 0");
}

void IpmSettings::Validate() const {
  if (scaling_iterations < 0) Fail("ipm.scaling_iterations", ">= 0");
  if (!Positive(rho_init)) Fail("ipm.rho_init", "> 0");
  if (!Positive(delta_init)) Fail("ipm.delta_init", "> 0");
  if (!Positive(reg_min)) Fail("ipm.reg_min", "> 0");
  if (!(Positive(delta_min) && delta_min <= reg_min))
    Fail("ipm.delta_min", "in (0, reg_min]");
  if (!(std::isfinite(reg_max) && reg_max >= reg_min)) Fail("ipm.reg_max", ">= reg_min");
  if (!(tau > 0.0 && tau < 1.0)) Fail("ipm.tau", "in (0, 1)");
  if (!Positive(eps_infeasible)) Fail("ipm.eps_infeasible", "> 0");
  if (infeasible_iterations < 1) Fail("ipm.infeasible_iterations", ">= 1");
  if (!(inaccurate_factor >= 1.0)) Fail("ipm.inaccurate_factor", ">= 1");
  if (!Positive(warm_margin)) Fail("ipm.warm_margin", "> 0");
  if (dense_max_n < 1) Fail("ipm.dense_max_n", ">= 1");
  if (refinements < 0) Fail("ipm.refinements", ">= 0");
  if (!(normal_min_flops >= 0.0)) Fail("ipm.normal_min_flops", ">= 0");
  if (!(normal_flop_ratio > 0.0)) Fail("ipm.normal_flop_ratio", "> 0");
  if (!(normal_max_entries >= 0.0)) Fail("ipm.normal_max_entries", ">= 0");
  if (!Positive(mu_floor)) Fail("ipm.mu_floor", "> 0");
  if (relative_gap_iterations < 1) Fail("ipm.relative_gap_iterations", ">= 1");
  if (primal_stall_iterations < 1) Fail("ipm.primal_stall_iterations", ">= 1");
  if (dual_stall_iterations < 1) Fail("ipm.dual_stall_iterations", ">= 1");
}

void ActiveSetSettings::Validate() const {
  if (!Positive(proximal)) Fail("active_set.proximal", "> 0");
}

void QpSettings::Validate() const {
  if (!(eps_abs > 0.0)) Fail("eps_abs", "> 0");
  if (!(eps_rel >= 0.0)) Fail("eps_rel", ">= 0");
  if (max_iterations < 1) Fail("max_iterations", ">= 1");
  if (!(time_limit_s > 0.0)) Fail("time_limit_s", "> 0");
  admm.Validate();
  ipm.Validate();
  active_set.Validate();
}

QpSettings QpSettings::ForMpc() {
  QpSettings s;
  s.eps_abs = 1e-6;
  s.max_iterations = 500;
  s.warm_start = true;
  s.admm.polish = true;
  return s;
}

QpSettings QpSettings::HighAccuracy() {
  QpSettings s;
  s.eps_abs = 1e-9;
  s.max_iterations = 100000;
  s.active_set.proximal = 1e-10;
  return s;
}

QpCapability QpSolver::DoCanSolve(const QpProblem& /*problem*/) const { return {}; }

QpCapability QpSolver::CanSolve(const QpProblem& problem) const {
  return DoCanSolve(problem);
}

void QpSolver::RejectProblem(std::string reason) {
  rejected_ = true;
  rejection_ = std::move(reason);
}

bool QpSolver::TakeRejection() {
  if (!rejected_) return false;
  rejected_ = false;
  setup_ok_ = false;
  result_.status = QpStatus::kInvalidInput;
  result_.message = std::move(rejection_);
  rejection_.clear();
  return true;
}

QpStatus QpSolver::Setup(const QpProblem& problem, const QpSettings& settings) {
  settings.Validate();
  const auto start = std::chrono::steady_clock::now();
  // Every return, also a refusal, reports the time spent.
  const auto done = [this, start] {
    result_.setup_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result_.status;
  };
  problem_ = problem;
  settings_ = settings;
  result_ = QpResult{};
  is_setup_ = true;
  setup_ok_ = false;
  vectors_invalid_ = false;
  std::string why = ValidateQpData(problem_);
  if (why.empty() && settings_.check_convexity)
    why = CheckPositiveSemidefinite(problem_.P);
  if (!why.empty()) {
    result_.status = QpStatus::kInvalidInput;
    result_.message = std::move(why);
    return done();
  }
  if (QpCapability cap = DoCanSolve(problem_); !cap.ok) {
    result_.status = QpStatus::kUnsupported;
    result_.message = std::move(cap.reason);
    return done();
  }
  rejected_ = false;
  DoSetup();
  if (TakeRejection()) return done();
  setup_ok_ = true;
  // Size what Solve writes, so that Solve after Setup does not allocate.
  result_.x.setZero(problem_.n());
  result_.y.setZero(problem_.m());
  residual_workspace_.ax.setZero(problem_.m());
  residual_workspace_.px.setZero(problem_.n());
  residual_workspace_.grad.setZero(problem_.n());
  return done();
}

namespace {

void CheckSize(const char* what, Eigen::Index actual, Eigen::Index expected) {
  if (actual != expected) {
    std::ostringstream s;
    s << "QpSolver: " << what << " has size " << actual << ", expected " << expected;
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

void QpSolver::UpdateVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& l,
                             const Eigen::VectorXd& u) {
  if (!is_setup_) throw std::invalid_argument("QpSolver::UpdateVectors before Setup");
  if (q.size() > 0) CheckSize("q", q.size(), problem_.n());
  if (l.size() > 0) CheckSize("l", l.size(), problem_.m());
  if (u.size() > 0) CheckSize("u", u.size(), problem_.m());
  if (q.size() > 0) problem_.q = q;
  if (l.size() > 0) problem_.l = l;
  if (u.size() > 0) problem_.u = u;
  // Refused at Setup or UpdateMatrices: only new matrices can make the problem valid.
  if (!setup_ok_ && !vectors_invalid_) return;
  if (!problem_.q.allFinite() || (problem_.l.array() > problem_.u.array()).any() ||
      problem_.l.hasNaN() || problem_.u.hasNaN()) {
    result_.status = QpStatus::kInvalidInput;
    result_.message = "updated vectors have NaN/Inf entries or l > u";
    setup_ok_ = false;
    vectors_invalid_ = true;
    return;
  }
  setup_ok_ = true;
  vectors_invalid_ = false;
  DoUpdateVectors();
}

void QpSolver::UpdateMatrices(const QpMatrix& P, const QpMatrix& A) {
  if (!is_setup_) throw std::invalid_argument("QpSolver::UpdateMatrices before Setup");
  const auto check = [](const char* name, const QpMatrix& next, const QpMatrix& now) {
    if (next.rows() != now.rows() || next.cols() != now.cols()) {
      std::ostringstream s;
      s << "QpSolver: " << name << " is " << next.rows() << "×" << next.cols()
        << ", expected " << now.rows() << "×" << now.cols();
      throw std::invalid_argument(s.str());
    }
    if (next.is_dense() != now.is_dense()) {
      throw std::invalid_argument(std::string("QpSolver: ") + name +
                                  " changes storage (dense/sparse) in an update");
    }
    if (!next.is_dense() &&
        (next.sparse().nonZeros() != now.sparse().nonZeros() ||
         !std::equal(now.sparse().outerIndexPtr(),
                     now.sparse().outerIndexPtr() + now.cols() + 1,
                     next.sparse().outerIndexPtr()) ||
         !std::equal(now.sparse().innerIndexPtr(),
                     now.sparse().innerIndexPtr() + now.sparse().nonZeros(),
                     next.sparse().innerIndexPtr()))) {
      throw std::invalid_argument(std::string("QpSolver: ") + name +
                                  " changes its sparsity pattern in an update");
    }
  };
  const bool has_p = P.rows() > 0 || P.cols() > 0;
  const bool has_a = A.rows() > 0 || A.cols() > 0;
  if (has_p) check("P", P, problem_.P);
  if (has_a) check("A", A, problem_.A);
  // Same storage, sizes and pattern (checked above): the values only, no allocation.
  if (has_p) problem_.P.AssignValues(P);
  if (has_a) problem_.A.AssignValues(A);
  // After invalid vectors the backend never saw the current ones: set it up afresh.
  const bool was_ok = setup_ok_;
  setup_ok_ = false;
  vectors_invalid_ = false;
  // A backend set up on valid data keeps its structure (sizes, pattern, vectors, all
  // checked already): only the new values are checked. Otherwise the whole problem is.
  std::string why = was_ok ? ValidateQpMatrixValues(problem_) : ValidateQpData(problem_);
  if (why.empty() && settings_.check_convexity)
    why = CheckPositiveSemidefinite(problem_.P);
  if (!why.empty()) {
    result_.status = QpStatus::kInvalidInput;
    result_.message = std::move(why);
    return;
  }
  if (!was_ok) {
    if (QpCapability cap = DoCanSolve(problem_); !cap.ok) {
      result_.status = QpStatus::kUnsupported;
      result_.message = std::move(cap.reason);
      return;
    }
  }
  // A backend whose Setup was refused (or whose data were invalidated) never ran DoSetup
  // on valid data: set it up instead of updating it.
  rejected_ = false;
  if (was_ok) {
    DoUpdateMatrices();
  } else {
    DoSetup();
  }
  if (TakeRejection()) return;
  setup_ok_ = true;
}

void QpSolver::WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  if (!is_setup_) throw std::invalid_argument("QpSolver::WarmStart before Setup");
  if (x.size() > 0) CheckSize("warm-start x", x.size(), problem_.n());
  if (y.size() > 0) CheckSize("warm-start y", y.size(), problem_.m());
  if (setup_ok_) DoWarmStart(x, y);
}

const QpResult& QpSolver::Solve() {
  if (!is_setup_) throw std::invalid_argument("QpSolver::Solve before Setup");
  if (!setup_ok_) return result_;  // kInvalidInput / kUnsupported with the reason.
  const auto start = std::chrono::steady_clock::now();
  result_.status = QpStatus::kNotSolved;
  result_.message.clear();
  result_.iterations = 0;
  DoSolve(&result_);
  result_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (result_.x.size() == problem_.n() && result_.y.size() == problem_.m() &&
      result_.x.allFinite() && result_.y.allFinite()) {
    const QpResiduals res =
        ComputeQpResiduals(problem_, result_.x, result_.y, &residual_workspace_);
    // ½xᵀPx + qᵀx + r with P x from the workspace (no allocation).
    result_.objective = 0.5 * result_.x.dot(residual_workspace_.px) +
                        problem_.q.dot(result_.x) + problem_.r;
    result_.primal_residual = res.primal;
    result_.dual_residual = res.dual;
    result_.duality_gap = res.duality_gap;
  } else {
    result_.objective = result_.primal_residual = result_.dual_residual =
        result_.duality_gap = std::numeric_limits<double>::quiet_NaN();
  }
  return result_;
}

QpResult QpSolver::Solve(const QpProblem& problem, const QpSettings& settings) {
  Setup(problem, settings);
  return Solve();
}

}  // namespace ampc
