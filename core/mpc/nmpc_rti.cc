// The real-time iteration of NonlinearMpc (nmpc.h): its QP in the sparse form (built
// from the NLP's Jacobian every sample) or the stage-wise form (RtiStagewiseQp,
// nmpc_rti.h: set up once, values only after).

#include "ampc/core/mpc/nmpc_rti.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ampc {

std::string_view to_string(NmpcRtiQp form) {
  switch (form) {
    case NmpcRtiQp::kStagewise:
      return "stagewise";
    case NmpcRtiQp::kSparse:
      return "sparse";
  }
  return "unknown";
}

// --- The stage-wise QP ---------------------------------------------------------------

RtiStagewiseQp::RtiStagewiseQp(const MultipleShootingNlp& nlp)
    : nlp_(nlp),
      nx_(nlp.dynamics().nx()),
      nu_(nlp.dynamics().nu()),
      n_(nlp.horizon()),
      ns_(nlp.settings().soft_state >= 0 ? 1 : 0) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const NmpcSettings& set = nlp.settings();
  input_bounds_ =
      ns_ > 0 || set.u_min.array().isFinite().any() || set.u_max.array().isFinite().any();
  const int nxa = nx_ + nu_;
  sqp_.stages.resize(n_ + 1);
  for (int k = 0; k <= n_; ++k) {
    StageQpStage& S = sqp_.stages[k];
    const bool last = k == n_;
    const int nxk = last ? nx_ + ns_ : nxa;
    const int nvk = last ? 0 : nu_ + ns_ + (k + 1 == n_ ? ns_ : 0);
    const int nxn = k + 1 == n_ ? nx_ + ns_ : nxa;  // size of x̃_{k+1}
    S.Q.setZero(nxk, nxk);
    S.S.setZero(nvk, nxk);
    S.R.setZero(nvk, nvk);
    S.q.setZero(nxk);
    S.r.setZero(nvk);
    if (!last) {
      S.A.setZero(nxn, nxk);
      S.B.setZero(nxn, nvk);
      S.b.setZero(nxn);
      if (k + 1 < n_) {
        S.B.block(nx_, 0, nu_, nu_).setIdentity();  // x̃_{k+1} carries Δu_k
      } else if (ns_ > 0) {
        S.B(nx_, nu_ + 1) = 1.0;  // x̃_N carries Δε_N
      }
      if (input_bounds_) {
        S.u_min.setConstant(nvk, -kInf);
        S.u_max.setConstant(nvk, kInf);
      }
    }
    // Cost Hessian (constant).
    const Eigen::VectorXd& q = last ? set.terminal_weight : set.state_weight;
    S.Q.topLeftCorner(nx_, nx_).diagonal() = 2.0 * q;
    if (!last) {
      S.Q.block(nx_, nx_, nu_, nu_).diagonal() = 2.0 * set.input_rate_weight;
      S.S.block(0, nx_, nu_, nu_).diagonal() = -2.0 * set.input_rate_weight;
      S.R.topLeftCorner(nu_, nu_).diagonal() =
          2.0 * (set.input_weight + set.input_rate_weight);
      if (ns_ > 0) S.R(nu_, nu_) = 2.0 * set.slack_weight;  // ε_N's is on x̃_N
    } else if (ns_ > 0) {
      S.Q(nx_, nx_) = 2.0 * set.slack_weight;
    }
    // The soft bound's two rows: s_i − ε ≤ b̄, then s_i + ε ≥ b̲.
    const int ng = 2 * ns_;
    S.C.setZero(ng, nxk);
    S.D.setZero(ng, nvk);
    S.g_min.setZero(ng);
    S.g_max.setZero(ng);
    if (ns_ > 0) {
      S.C(0, set.soft_state) = 1.0;
      S.C(1, set.soft_state) = 1.0;
      if (last) {
        S.C(0, nx_) = -1.0;
        S.C(1, nx_) = 1.0;
      } else {
        S.D(0, nu_) = -1.0;
        S.D(1, nu_) = 1.0;
      }
      S.g_min(0) = -kInf;
      S.g_max(1) = kInf;
    }
  }
  sqp_.x0.setZero(nxa);
  s_.setZero(nx_);
  u_.setZero(nu_);
  next_.setZero(nx_);
  jac_.setZero(nx_, nx_ + nu_);
  qp_ = sqp_.ToQpProblem();
  qp_.name = "nmpc_rti_stagewise";
}

void RtiStagewiseQp::Update(const Eigen::VectorXd& w) {
  const MultipleShootingNlp& p = nlp_;
  if (w.size() != p.num_variables()) {
    throw std::invalid_argument("RtiStagewiseQp::Update: w has size " +
                                std::to_string(w.size()) + ", expected " +
                                std::to_string(p.num_variables()));
  }
  const NmpcSettings& set = p.settings();
  const Eigen::VectorXd& s_ref = p.reference();
  const Eigen::VectorXd& u_prev = p.previous_input();
  sqp_.x0.head(nx_) = p.initial_state() - w.head(nx_);
  sqp_.x0.tail(nu_).setZero();
  for (int k = 0; k <= n_; ++k) {
    StageQpStage& S = sqp_.stages[k];
    const bool last = k == n_;
    const auto sk = w.segment(p.StateIndex(k), nx_);
    const Eigen::VectorXd& q = last ? set.terminal_weight : set.state_weight;
    S.q.head(nx_) = 2.0 * q.cwiseProduct(sk - s_ref);
    const double eps = w(p.SlackIndex(k));
    const double eps_grad = 2.0 * set.slack_weight * eps + set.slack_linear_weight;
    if (!last) {
      const auto uk = w.segment(p.InputIndex(k), nu_);
      for (int j = 0; j < nu_; ++j) {
        const double before = k == 0 ? u_prev(j) : w(p.InputIndex(k - 1) + j);
        const double rate = 2.0 * set.input_rate_weight(j) * (uk(j) - before);
        S.q(nx_ + j) = -rate;
        S.r(j) = 2.0 * set.input_weight(j) * uk(j) + rate;
      }
      if (ns_ > 0) S.r(nu_) = eps_grad;
      // The dynamics of interval k at (s̄_k, ū_k).
      s_ = sk;
      u_ = uk;
      p.dynamics().Evaluate(s_, u_, p.parameters(), &next_, &jac_);
      S.A.topLeftCorner(nx_, nx_) = jac_.leftCols(nx_);
      S.B.topLeftCorner(nx_, nu_) = jac_.rightCols(nu_);
      S.b.head(nx_) = next_ - w.segment(p.StateIndex(k + 1), nx_);
      if (input_bounds_) {
        S.u_min.head(nu_) = set.u_min - uk;
        S.u_max.head(nu_) = set.u_max - uk;
        if (ns_ > 0) S.u_min(nu_) = -eps;
        if (ns_ > 0 && k + 1 == n_) S.u_min(nu_ + 1) = -w(p.SlackIndex(n_));
      }
    } else if (ns_ > 0) {
      S.q(nx_) = eps_grad;
    }
    if (ns_ > 0) {
      const double si = sk(set.soft_state);
      S.g_max(0) = set.soft_upper - (si - eps);
      S.g_min(1) = set.soft_lower - (si + eps);
    }
  }
  sqp_.WriteValues(&qp_);
}

void RtiStagewiseQp::Step(const Eigen::VectorXd& z, Eigen::VectorXd* dw) const {
  const MultipleShootingNlp& p = nlp_;
  const QpStageStructure& st = *qp_.stages;
  dw->resize(p.num_variables());
  dw->setZero();
  dw->head(nx_) = sqp_.x0.head(nx_);
  for (int k = 1; k <= n_; ++k) {
    dw->segment(p.StateIndex(k), nx_) = z.segment(st.x_offset[k], nx_);
  }
  for (int k = 0; k < n_; ++k) {
    dw->segment(p.InputIndex(k), nu_) = z.segment(st.u_offset[k], nu_);
    if (ns_ > 0) (*dw)(p.SlackIndex(k)) = z(st.u_offset[k] + nu_);
  }
  if (ns_ > 0) (*dw)(p.SlackIndex(n_)) = z(st.x_offset[n_] + nx_);
}

void RtiStagewiseQp::Multipliers(const Eigen::VectorXd& y,
                                 Eigen::VectorXd* lambda) const {
  const MultipleShootingNlp& p = nlp_;
  const QpStageStructure& st = *qp_.stages;
  lambda->resize(p.num_constraints());
  lambda->setZero();
  for (int k = 0; k < n_; ++k) {
    lambda->segment(p.DynamicsRow(k), nx_) = y.segment(st.dynamics_row[k], nx_);
  }
  if (ns_ > 0) {
    const int base = nx_ + n_ * nx_;
    for (int k = 0; k <= n_; ++k) {
      lambda->segment(base + 2 * k, 2) = y.segment(st.general_row[k], 2);
    }
  }
}

double RtiStagewiseQp::Objective(const Eigen::VectorXd& w) const {
  const MultipleShootingNlp& p = nlp_;
  const NmpcSettings& set = p.settings();
  const Eigen::VectorXd& s_ref = p.reference();
  const Eigen::VectorXd& u_prev = p.previous_input();
  double f = 0.0;
  for (int k = 0; k <= n_; ++k) {
    const Eigen::VectorXd& q = k < n_ ? set.state_weight : set.terminal_weight;
    for (int i = 0; i < nx_; ++i) {
      const double e = w(p.StateIndex(k) + i) - s_ref(i);
      f += e * q(i) * e;
    }
    const double eps = w(p.SlackIndex(k));
    f += set.slack_weight * eps * eps + set.slack_linear_weight * eps;
    if (k == n_) break;
    for (int j = 0; j < nu_; ++j) {
      const double u = w(p.InputIndex(k) + j);
      const double du = u - (k == 0 ? u_prev(j) : w(p.InputIndex(k - 1) + j));
      f += u * set.input_weight(j) * u + du * set.input_rate_weight(j) * du;
    }
  }
  return f;
}

// --- NonlinearMpc's real-time iteration ------------------------------------------------

NonlinearMpc::~NonlinearMpc() = default;

void NonlinearMpc::SolveRti() {
  if (settings_.rti_qp == NmpcRtiQp::kSparse) {
    SolveRtiSparse();
  } else {
    SolveRtiStagewise();
  }
}

void NonlinearMpc::SolveRtiStagewise() {
  const auto start = std::chrono::steady_clock::now();
  if (!rti_qp_) {
    // The first sample fixes the pattern; Setup once.
    rti_qp_ = std::make_unique<RtiStagewiseQp>(problem_);
    rti_qp_->Update(guess_);
    qp_solver_->Setup(rti_qp_->qp(), settings_.qp);
  } else {
    rti_qp_->Update(guess_);
    const QpProblem& qp = rti_qp_->qp();
    qp_solver_->UpdateMatrices(qp.P, qp.A);
    qp_solver_->UpdateVectors(qp.q, qp.l, qp.u);
  }
  const QpResult& r = qp_solver_->Solve();
  report_.status = r.status;
  report_.iterations = r.iterations;
  if (r.x.size() == rti_qp_->qp().n()) {
    rti_qp_->Step(r.x, &solution_);
    solution_ += guess_;
    if (r.y.size() == rti_qp_->qp().m()) {
      rti_qp_->Multipliers(r.y, &solution_lambda_);
    } else {
      solution_lambda_.setZero(problem_.num_constraints());
    }
    solution_z_.setZero(problem_.num_variables());
    report_.cost = rti_qp_->Objective(solution_);
  } else {
    // No step (e.g. a backend that refused the QP): Step applies the fallback.
    solution_.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  report_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void NonlinearMpc::SolveRtiSparse() {
  const auto start = std::chrono::steady_clock::now();
  const MultipleShootingNlp& p = problem_;
  const int n = p.num_variables(), m = p.num_constraints();
  const Eigen::VectorXd& w = guess_;
  // The QP of one Gauss–Newton SQP step in Δw: the cost is quadratic, so its Hessian is
  // the Gauss–Newton one (the constraints' curvature is dropped: λ = 0).
  Eigen::VectorXd xl(n), xu(n), gl(m), gu(m);
  p.Bounds(xl, xu, gl, gu);
  Eigen::VectorXd g(m), grad(n);
  p.Constraints(w, g);
  p.Gradient(w, grad);
  const NlpSparsity hs = p.HessianStructure();
  Eigen::VectorXd hv(hs.nonzeros());
  p.HessianValues(w, 1.0, Eigen::VectorXd::Zero(m), hv);
  const NlpSparsity js = p.JacobianStructure();
  Eigen::VectorXd jv(js.nonzeros());
  p.JacobianValues(w, jv);
  std::vector<Eigen::Triplet<double>> pt, at;
  for (int i = 0; i < hs.nonzeros(); ++i) {
    pt.emplace_back(hs.rows[i], hs.cols[i], hv(i));
    if (hs.rows[i] != hs.cols[i]) pt.emplace_back(hs.cols[i], hs.rows[i], hv(i));
  }
  for (int i = 0; i < js.nonzeros(); ++i) at.emplace_back(js.rows[i], js.cols[i], jv(i));
  std::vector<int> bounded;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(xl(i)) || std::isfinite(xu(i))) bounded.push_back(i);
  }
  const int rows = m + static_cast<int>(bounded.size());
  Eigen::VectorXd l(rows), u(rows);
  l.head(m) = gl - g;
  u.head(m) = gu - g;
  for (std::size_t b = 0; b < bounded.size(); ++b) {
    const int i = bounded[b];
    const int r = m + static_cast<int>(b);
    at.emplace_back(r, i, 1.0);
    l(r) = xl(i) - w(i);
    u(r) = xu(i) - w(i);
  }
  const auto clip = [](Eigen::VectorXd* v) {
    for (Eigen::Index i = 0; i < v->size(); ++i) {
      (*v)(i) = std::clamp((*v)(i), -kQpInfinity, kQpInfinity);
    }
  };
  clip(&l);
  clip(&u);
  SparseMatrixd P(n, n), A(rows, n);
  P.setFromTriplets(pt.begin(), pt.end());
  A.setFromTriplets(at.begin(), at.end());
  qp_.name = "nmpc_rti";
  qp_.P = QpMatrix(std::move(P));
  qp_.A = QpMatrix(std::move(A));
  qp_.q = grad;
  qp_.r = 0.0;
  qp_.l = std::move(l);
  qp_.u = std::move(u);
  QpResult r = qp_solver_->Solve(qp_, settings_.qp);
  report_.status = r.status;
  report_.iterations = r.iterations;
  if (r.x.size() == n) {
    solution_ = w + r.x;
    solution_lambda_ =
        r.y.size() >= m ? Eigen::VectorXd(r.y.head(m)) : Eigen::VectorXd::Zero(m);
    solution_z_ = Eigen::VectorXd::Zero(n);
    report_.cost = p.Objective(solution_);
  } else {
    solution_.resize(0);
  }
  report_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace ampc
