#include "ampc/core/mpc/nmpc.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

namespace ampc {

std::string_view to_string(NmpcMode mode) {
  switch (mode) {
    case NmpcMode::kIpopt:
      return "ipopt";
    case NmpcMode::kRealTimeIteration:
      return "rti";
  }
  return "unknown";
}

void NmpcSettings::Validate(int nx, int nu) const {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("NmpcSettings: " + what);
  };
  const auto check = [&](const Eigen::VectorXd& v, int size, const char* name) {
    if (v.size() != size) {
      fail(std::string(name) + " has " + std::to_string(v.size()) +
           " entries, expected " + std::to_string(size));
    }
    if (!(v.array() >= 0.0).all() || !v.allFinite()) {
      fail(std::string(name) + " must be finite and >= 0");
    }
  };
  if (horizon < 1) fail("horizon must be >= 1");
  check(state_weight, nx, "state_weight");
  check(terminal_weight, nx, "terminal_weight");
  check(input_weight, nu, "input_weight");
  check(input_rate_weight, nu, "input_rate_weight");
  if (u_min.size() != nu || u_max.size() != nu) fail("u_min and u_max need nu entries");
  if (!(u_min.array() <= u_max.array()).all()) fail("u_min must be <= u_max");
  if (soft_state < -1 || soft_state >= nx) fail("soft_state must be -1 or a state index");
  if (soft_state >= 0 && !(soft_lower <= soft_upper))
    fail("soft_lower must be <= soft_upper");
  if (!(slack_weight > 0.0) || !std::isfinite(slack_weight))
    fail("slack_weight must be > 0");
  if (!(slack_linear_weight >= 0.0) || !std::isfinite(slack_linear_weight)) {
    fail("slack_linear_weight must be >= 0");
  }
  nlp.Validate();
  qp.Validate();
}

// --- The NLP -------------------------------------------------------------------------

MultipleShootingNlp::MultipleShootingNlp(const ShootingDynamics& dynamics,
                                         const NmpcSettings& settings)
    : f_(dynamics),
      settings_(settings),
      nx_(dynamics.nx()),
      nu_(dynamics.nu()),
      n_(settings.horizon),
      stage_(dynamics.nx() + dynamics.nu() + 1),
      soft_(settings.soft_state >= 0) {
  settings_.Validate(nx_, nu_);
  s0_ = Eigen::VectorXd::Zero(nx_);
  s_ref_ = Eigen::VectorXd::Zero(nx_);
  u_prev_ = Eigen::VectorXd::Zero(nu_);
}

void MultipleShootingNlp::SetData(const Eigen::VectorXd& s0, const Eigen::VectorXd& s_ref,
                                  const Eigen::VectorXd& u_prev,
                                  const Eigen::VectorXd& p) {
  if (s0.size() != nx_ || s_ref.size() != nx_ || u_prev.size() != nu_) {
    throw std::invalid_argument(
        "MultipleShootingNlp::SetData: expected s0 and s_ref of " + std::to_string(nx_) +
        " and u_prev of " + std::to_string(nu_) + ", got " + std::to_string(s0.size()) +
        ", " + std::to_string(s_ref.size()) + ", " + std::to_string(u_prev.size()));
  }
  s0_ = s0;
  s_ref_ = s_ref;
  u_prev_ = u_prev;
  p_ = p;
}

int MultipleShootingNlp::num_variables() const { return n_ * stage_ + nx_ + 1; }

int MultipleShootingNlp::num_constraints() const {
  return nx_ + n_ * nx_ + (soft_ ? 2 * (n_ + 1) : 0);
}

void MultipleShootingNlp::Bounds(Eigen::Ref<Eigen::VectorXd> x_lower,
                                 Eigen::Ref<Eigen::VectorXd> x_upper,
                                 Eigen::Ref<Eigen::VectorXd> g_lower,
                                 Eigen::Ref<Eigen::VectorXd> g_upper) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  x_lower.setConstant(-kInf);
  x_upper.setConstant(kInf);
  for (int k = 0; k < n_; ++k) {
    x_lower.segment(InputIndex(k), nu_) = settings_.u_min;
    x_upper.segment(InputIndex(k), nu_) = settings_.u_max;
  }
  for (int k = 0; k <= n_; ++k) {
    x_lower(SlackIndex(k)) = 0.0;
    // Without a soft bound the slacks are unused: fixed at 0.
    if (!soft_) x_upper(SlackIndex(k)) = 0.0;
  }
  g_lower.head(nx_) = s0_;
  g_upper.head(nx_) = s0_;
  g_lower.segment(nx_, n_ * nx_).setZero();
  g_upper.segment(nx_, n_ * nx_).setZero();
  if (soft_) {
    const int base = nx_ + n_ * nx_;
    for (int k = 0; k <= n_; ++k) {
      g_lower(base + 2 * k) = -kInf;  // s_i − ε ≤ b̄
      g_upper(base + 2 * k) = settings_.soft_upper;
      g_lower(base + 2 * k + 1) = settings_.soft_lower;  // s_i + ε ≥ b̲
      g_upper(base + 2 * k + 1) = kInf;
    }
  }
}

Eigen::VectorXd MultipleShootingNlp::InitialGuess() const {
  Eigen::VectorXd w = Eigen::VectorXd::Zero(num_variables());
  const Eigen::VectorXd u = u_prev_.cwiseMax(settings_.u_min).cwiseMin(settings_.u_max);
  for (int k = 0; k <= n_; ++k) {
    w.segment(StateIndex(k), nx_) = s0_;
    if (k < n_) w.segment(InputIndex(k), nu_) = u;
  }
  return w;
}

double MultipleShootingNlp::Objective(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const NmpcSettings& s = settings_;
  double f = 0.0;
  for (int k = 0; k <= n_; ++k) {
    const Eigen::VectorXd e = x.segment(StateIndex(k), nx_) - s_ref_;
    const Eigen::VectorXd& q = k < n_ ? s.state_weight : s.terminal_weight;
    f += e.dot(q.cwiseProduct(e));
    const double eps = x(SlackIndex(k));
    f += s.slack_weight * eps * eps + s.slack_linear_weight * eps;
    if (k == n_) break;
    const auto u = x.segment(InputIndex(k), nu_);
    const Eigen::VectorXd du =
        u - (k == 0 ? Eigen::VectorXd(u_prev_)
                    : Eigen::VectorXd(x.segment(InputIndex(k - 1), nu_)));
    f += u.dot(s.input_weight.cwiseProduct(u)) +
         du.dot(s.input_rate_weight.cwiseProduct(du));
  }
  return f;
}

void MultipleShootingNlp::Gradient(const Eigen::Ref<const Eigen::VectorXd>& x,
                                   Eigen::Ref<Eigen::VectorXd> gradient) const {
  const NmpcSettings& s = settings_;
  gradient.setZero();
  for (int k = 0; k <= n_; ++k) {
    const Eigen::VectorXd& q = k < n_ ? s.state_weight : s.terminal_weight;
    gradient.segment(StateIndex(k), nx_) =
        2.0 * q.cwiseProduct(x.segment(StateIndex(k), nx_) - s_ref_);
    const double eps = x(SlackIndex(k));
    gradient(SlackIndex(k)) = 2.0 * s.slack_weight * eps + s.slack_linear_weight;
    if (k == n_) break;
    const Eigen::VectorXd u = x.segment(InputIndex(k), nu_);
    gradient.segment(InputIndex(k), nu_) += 2.0 * s.input_weight.cwiseProduct(u);
    const Eigen::VectorXd before =
        k == 0 ? u_prev_ : Eigen::VectorXd(x.segment(InputIndex(k - 1), nu_));
    const Eigen::VectorXd rate = 2.0 * s.input_rate_weight.cwiseProduct(u - before);
    gradient.segment(InputIndex(k), nu_) += rate;
    if (k > 0) gradient.segment(InputIndex(k - 1), nu_) -= rate;
  }
}

void MultipleShootingNlp::Constraints(const Eigen::Ref<const Eigen::VectorXd>& x,
                                      Eigen::Ref<Eigen::VectorXd> g) const {
  g.head(nx_) = x.head(nx_);
  Eigen::VectorXd next;
  for (int k = 0; k < n_; ++k) {
    f_.Evaluate(x.segment(StateIndex(k), nx_), x.segment(InputIndex(k), nu_), p_, &next,
                nullptr);
    g.segment(DynamicsRow(k), nx_) = x.segment(StateIndex(k + 1), nx_) - next;
  }
  if (soft_) {
    const int base = nx_ + n_ * nx_;
    const int i = settings_.soft_state;
    for (int k = 0; k <= n_; ++k) {
      const double si = x(StateIndex(k) + i);
      const double eps = x(SlackIndex(k));
      g(base + 2 * k) = si - eps;
      g(base + 2 * k + 1) = si + eps;
    }
  }
}

NlpSparsity MultipleShootingNlp::JacobianStructure() const {
  NlpSparsity j;
  const auto add = [&j](int r, int c) {
    j.rows.push_back(r);
    j.cols.push_back(c);
  };
  for (int i = 0; i < nx_; ++i) add(i, i);
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < nx_; ++i) {
      for (int c = 0; c < nx_ + nu_; ++c) add(DynamicsRow(k) + i, StateIndex(k) + c);
      add(DynamicsRow(k) + i, StateIndex(k + 1) + i);
    }
  }
  if (soft_) {
    const int base = nx_ + n_ * nx_;
    for (int k = 0; k <= n_; ++k) {
      add(base + 2 * k, StateIndex(k) + settings_.soft_state);
      add(base + 2 * k, SlackIndex(k));
      add(base + 2 * k + 1, StateIndex(k) + settings_.soft_state);
      add(base + 2 * k + 1, SlackIndex(k));
    }
  }
  return j;
}

void MultipleShootingNlp::JacobianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                                         Eigen::Ref<Eigen::VectorXd> values) const {
  int v = 0;
  for (int i = 0; i < nx_; ++i) values(v++) = 1.0;
  Eigen::VectorXd next;
  Eigen::MatrixXd jac;
  for (int k = 0; k < n_; ++k) {
    f_.Evaluate(x.segment(StateIndex(k), nx_), x.segment(InputIndex(k), nu_), p_, &next,
                &jac);
    for (int i = 0; i < nx_; ++i) {
      for (int c = 0; c < nx_ + nu_; ++c) values(v++) = -jac(i, c);
      values(v++) = 1.0;
    }
  }
  if (soft_) {
    for (int k = 0; k <= n_; ++k) {
      values(v++) = 1.0;
      values(v++) = -1.0;
      values(v++) = 1.0;
      values(v++) = 1.0;
    }
  }
}

NlpSparsity MultipleShootingNlp::HessianStructure() const {
  NlpSparsity h;
  const auto add = [&h](int r, int c) {
    h.rows.push_back(r);
    h.cols.push_back(c);
  };
  const int nz = nx_ + nu_;
  for (int k = 0; k < n_; ++k) {
    for (int a = 0; a < nz; ++a) {
      for (int b = 0; b <= a; ++b) add(StateIndex(k) + a, StateIndex(k) + b);
    }
    if (k > 0) {
      for (int j = 0; j < nu_; ++j) add(InputIndex(k) + j, InputIndex(k - 1) + j);
    }
    add(SlackIndex(k), SlackIndex(k));
  }
  for (int a = 0; a < nx_; ++a) add(StateIndex(n_) + a, StateIndex(n_) + a);
  add(SlackIndex(n_), SlackIndex(n_));
  return h;
}

void MultipleShootingNlp::HessianValues(const Eigen::Ref<const Eigen::VectorXd>& x,
                                        double sigma,
                                        const Eigen::Ref<const Eigen::VectorXd>& lambda,
                                        Eigen::Ref<Eigen::VectorXd> values) const {
  const NmpcSettings& s = settings_;
  const int nz = nx_ + nu_;
  int v = 0;
  Eigen::MatrixXd h;
  Eigen::VectorXd cost_diag(nz);
  for (int k = 0; k < n_; ++k) {
    // g_k = s_{k+1} − F(s_k, u_k): its multipliers weight −∇²F.
    const Eigen::VectorXd lk = lambda.segment(DynamicsRow(k), nx_);
    if (lk.isZero(0.0)) {
      h.setZero(nz, nz);
    } else {
      f_.WeightedHessian(x.segment(StateIndex(k), nx_), x.segment(InputIndex(k), nu_), p_,
                         lk, &h);
      h = -h;
    }
    cost_diag.head(nx_) = 2.0 * s.state_weight;
    cost_diag.tail(nu_) = 2.0 * (s.input_weight + s.input_rate_weight);
    if (k + 1 < n_) cost_diag.tail(nu_) += 2.0 * s.input_rate_weight;
    for (int a = 0; a < nz; ++a) {
      for (int b = 0; b <= a; ++b) {
        values(v++) = h(a, b) + (a == b ? sigma * cost_diag(a) : 0.0);
      }
    }
    if (k > 0) {
      for (int j = 0; j < nu_; ++j) values(v++) = -2.0 * sigma * s.input_rate_weight(j);
    }
    values(v++) = 2.0 * sigma * s.slack_weight;
  }
  for (int a = 0; a < nx_; ++a) values(v++) = 2.0 * sigma * s.terminal_weight(a);
  values(v++) = 2.0 * sigma * s.slack_weight;
}

// --- The controller ------------------------------------------------------------------

NonlinearMpc::NonlinearMpc(std::shared_ptr<const ShootingDynamics> dynamics,
                           const NmpcSettings& settings, double ts)
    : dynamics_(std::move(dynamics)),
      settings_(settings),
      ts_(ts),
      problem_((dynamics_ ? *dynamics_
                          : throw std::invalid_argument("NonlinearMpc: no dynamics")),
               settings) {
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw std::invalid_argument("NonlinearMpc: ts must be > 0");
  }
  if (settings_.mode == NmpcMode::kIpopt) {
    nlp_solver_ = MakeIpoptNlpSolver();
  } else {
    qp_solver_ = MakeQpSolver(settings_.qp_backend);
    if (!qp_solver_) {
      throw std::invalid_argument("NonlinearMpc: QP backend '" + settings_.qp_backend +
                                  "' is not available");
    }
  }
  Reset();
}

void NonlinearMpc::set_nlp_settings(const NlpSettings& nlp) {
  nlp.Validate();
  settings_.nlp = nlp;
}

void NonlinearMpc::Reset() {
  rti_qp_.reset();  // A new run sets the stage-wise QP up again (no warm start carried).
  plan_.resize(0);
  plan_lambda_.resize(0);
  plan_z_.resize(0);
  age_ = 0;
  status_counts_.fill(0);
  fallback_counts_.fill(0);
  report_ = NmpcStepReport{};
}

std::size_t NonlinearMpc::status_count(QpStatus status) const {
  return status_counts_[static_cast<std::size_t>(status)];
}

std::size_t NonlinearMpc::fallback_count(MpcFallback fallback) const {
  return fallback_counts_[static_cast<std::size_t>(fallback)];
}

void NonlinearMpc::ShiftPrimal(const Eigen::VectorXd& w, int samples,
                               Eigen::VectorXd* shifted) const {
  const MultipleShootingNlp& p = problem_;
  const int nx = dynamics_->nx(), nu = dynamics_->nu(), n = p.horizon();
  const double shift = samples * ts_ / dynamics_->interval();
  Eigen::VectorXd& out = *shifted;
  out.resize(w.size());
  for (int k = 0; k <= n; ++k) {
    const double tau = k + shift;
    const int lo = std::min(static_cast<int>(std::floor(tau)), n);
    const double frac = lo >= n ? 0.0 : tau - lo;
    const int hi = std::min(lo + 1, n);
    out.segment(p.StateIndex(k), nx) = (1.0 - frac) * w.segment(p.StateIndex(lo), nx) +
                                       frac * w.segment(p.StateIndex(hi), nx);
    out(p.SlackIndex(k)) = w(p.SlackIndex(lo));
    if (k < n) {
      out.segment(p.InputIndex(k), nu) = w.segment(p.InputIndex(std::min(lo, n - 1)), nu);
    }
  }
}

Eigen::VectorXd NonlinearMpc::ShiftStages(const Eigen::VectorXd& v, int samples,
                                          bool /*constraints*/) const {
  // Constraint multipliers: the initial-state rows kept, interval k's rows from interval
  // ⌊k + shift⌋ (the last repeated), the soft-bound rows of node k likewise.
  const MultipleShootingNlp& p = problem_;
  const int nx = dynamics_->nx(), n = p.horizon();
  const double shift = samples * ts_ / dynamics_->interval();
  Eigen::VectorXd out = v;
  for (int k = 0; k < n; ++k) {
    const int src = std::min(static_cast<int>(std::floor(k + shift)), n - 1);
    out.segment(p.DynamicsRow(k), nx) = v.segment(p.DynamicsRow(src), nx);
  }
  const int base = nx + n * nx;
  if (v.size() > base) {
    for (int k = 0; k <= n; ++k) {
      const int src = std::min(static_cast<int>(std::floor(k + shift)), n);
      out.segment(base + 2 * k, 2) = v.segment(base + 2 * src, 2);
    }
  }
  return out;
}

const NmpcStepReport& NonlinearMpc::Step(const Eigen::VectorXd& s0,
                                         const Eigen::VectorXd& s_ref,
                                         const Eigen::VectorXd& u_prev,
                                         const Eigen::VectorXd& p) {
  problem_.SetData(s0, s_ref, u_prev, p);
  u_prev_ = u_prev;
  // The report reset field by field: its input keeps its storage (no allocation per
  // step).
  report_.status = QpStatus::kNotSolved;
  report_.iterations = 0;
  report_.solve_time_s = 0.0;
  report_.cost = std::numeric_limits<double>::quiet_NaN();
  report_.slack = 0.0;
  report_.fallback = MpcFallback::kNone;
  if (plan_.size() > 0) ++age_;
  if (plan_.size() > 0) {
    ShiftPrimal(plan_, age_, &guess_);
  } else {
    guess_ = problem_.InitialGuess();
  }
  guess_.head(s0.size()) = s0;
  if (settings_.mode == NmpcMode::kIpopt) {
    SolveIpopt();
  } else {
    SolveRti();
  }
  const bool ok = (report_.status == QpStatus::kSolved ||
                   report_.status == QpStatus::kSolvedInaccurate) &&
                  solution_.allFinite();
  const MultipleShootingNlp& nlp = problem_;
  const int nu = dynamics_->nu();
  if (ok) {
    plan_ = solution_;
    plan_lambda_ = solution_lambda_;
    plan_z_ = solution_z_;
    age_ = 0;
    report_.u = plan_.segment(nlp.InputIndex(0), nu);
    report_.fallback = MpcFallback::kNone;
    double slack = 0.0;
    for (int k = 0; k <= nlp.horizon(); ++k)
      slack = std::max(slack, plan_(nlp.SlackIndex(k)));
    report_.slack = slack;
  } else {
    const int stage =
        plan_.size() > 0
            ? static_cast<int>(std::floor(age_ * ts_ / dynamics_->interval() + 1e-9))
            : nlp.horizon();
    if (stage < nlp.horizon()) {
      report_.u = plan_.segment(nlp.InputIndex(stage), nu);
      report_.fallback = MpcFallback::kShiftedPlan;
    } else {
      report_.u = u_prev;
      report_.fallback = MpcFallback::kHoldInput;
    }
  }
  report_.u = report_.u.cwiseMax(settings_.u_min).cwiseMin(settings_.u_max);
  ++status_counts_[static_cast<std::size_t>(report_.status)];
  ++fallback_counts_[static_cast<std::size_t>(report_.fallback)];
  return report_;
}

void NonlinearMpc::SolveIpopt() {
  NlpResult r;
  if (plan_.size() > 0) {
    NlpWarmStart warm;
    warm.x = guess_;
    warm.lambda = ShiftStages(plan_lambda_, age_, true);
    ShiftPrimal(plan_z_, age_, &warm.z);
    r = nlp_solver_->Solve(problem_, settings_.nlp, warm);
  } else {
    r = nlp_solver_->Solve(problem_, settings_.nlp);
  }
  report_.status = r.status;
  report_.iterations = r.iterations;
  report_.solve_time_s = r.solve_time_s;
  report_.cost = r.objective;
  solution_ = std::move(r.x);
  solution_lambda_ = std::move(r.lambda);
  solution_z_ = std::move(r.z);
}

}  // namespace ampc
