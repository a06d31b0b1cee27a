#include "ampc/core/estimation/kalman.h"

#include <stdexcept>
#include <string>

#include "ampc/core/design/riccati.h"
#include "ampc/core/systems/analysis_internal.h"

namespace ampc {

namespace {

using internal::Dims;

void Expect(const Eigen::MatrixXd& m, Eigen::Index r, Eigen::Index c, const char* name,
            const char* who) {
  if (m.rows() != r || m.cols() != c) {
    throw std::invalid_argument(std::string(who) + ": " + name + " is " + SizeString(m) +
                                ", expected " + Dims(r, c));
  }
}

void ExpectVector(const Eigen::VectorXd& v, Eigen::Index n, const char* name,
                  const char* who) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string(who) + ": " + name + " has " +
                                std::to_string(v.size()) + " entries, expected " +
                                std::to_string(n));
  }
}

struct Dual {
  Eigen::MatrixXd q;  // G Qn Gᵀ
  Eigen::MatrixXd n;  // G Nn (or empty)
};

Dual CheckAndDual(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                  const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qn,
                  const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn, const char* who) {
  const Eigen::Index n = A.rows();
  Expect(A, n, n, "A", who);
  if (G.rows() != n) {
    throw std::invalid_argument(std::string(who) + ": G is " + SizeString(G) +
                                ", expected " + std::to_string(n) + "×nw");
  }
  const Eigen::Index nw = G.cols();
  if (C.cols() != n) {
    throw std::invalid_argument(std::string(who) + ": C is " + SizeString(C) +
                                ", expected ny×" + std::to_string(n));
  }
  const Eigen::Index ny = C.rows();
  Expect(Qn, nw, nw, "Qn", who);
  Expect(Rn, ny, ny, "Rn", who);
  if (Nn.size() != 0) Expect(Nn, nw, ny, "Nn", who);
  Dual d;
  d.q = G * Qn * G.transpose();
  d.q = 0.5 * (d.q + d.q.transpose());
  if (Nn.size() != 0) d.n = G * Nn;
  return d;
}

}  // namespace

KalmanGainResult Dlqe(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                      const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qn,
                      const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn) {
  const Dual d = CheckAndDual(A, G, C, Qn, Rn, Nn, "Dlqe");
  KalmanGainResult r;
  r.P = SolveDare(A.transpose(), C.transpose(), d.q, Rn, d.n).X;
  const Eigen::MatrixXd pct = r.P * C.transpose();
  const Eigen::MatrixXd s = C * pct + Rn;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(0.5 * (s + s.transpose()));
  Eigen::MatrixXd apct = A * pct;
  if (d.n.size() != 0) apct += d.n;
  r.L = ldlt.solve(apct.transpose()).transpose();
  r.M = ldlt.solve(pct.transpose()).transpose();
  r.Z = r.P - r.M * C * r.P;
  r.Z = 0.5 * (r.Z + r.Z.transpose());
  return r;
}

KalmanGainResult Lqe(const Eigen::MatrixXd& A, const Eigen::MatrixXd& G,
                     const Eigen::MatrixXd& C, const Eigen::MatrixXd& Qn,
                     const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn) {
  const Dual d = CheckAndDual(A, G, C, Qn, Rn, Nn, "Lqe");
  KalmanGainResult r;
  r.P = SolveCare(A.transpose(), C.transpose(), d.q, Rn, d.n).X;
  Eigen::MatrixXd pct = r.P * C.transpose();
  if (d.n.size() != 0) pct += d.n;
  r.L = Eigen::LLT<Eigen::MatrixXd>(0.5 * (Rn + Rn.transpose()))
            .solve(pct.transpose())
            .transpose();
  return r;
}

// ---------------------------------------------------------------------------------------
// SteadyStateKalmanFilter

SteadyStateKalmanFilter::SteadyStateKalmanFilter(
    const StateSpace& model, const Eigen::MatrixXd& G, const Eigen::MatrixXd& Qn,
    const Eigen::MatrixXd& Rn, const Eigen::MatrixXd& Nn, const Eigen::VectorXd& x0)
    : model_(model) {
  model_.Validate();
  if (!model_.IsDiscrete()) {
    throw std::invalid_argument(
        "SteadyStateKalmanFilter: the model must be discrete (ts > 0)");
  }
  gains_ = Dlqe(model_.A, G, model_.C, Qn, Rn, Nn);
  Reset(x0.size() == 0 ? Eigen::VectorXd::Zero(model_.nx()) : x0);
}

void SteadyStateKalmanFilter::Reset(const Eigen::VectorXd& x0) {
  ExpectVector(x0, model_.nx(), "x0", "SteadyStateKalmanFilter::Reset");
  x_predicted_ = x0;
  x_filtered_ = x0;
  innovation_ = Eigen::VectorXd::Zero(model_.ny());
}

const Eigen::VectorXd& SteadyStateKalmanFilter::Correct(
    const Eigen::VectorXd& y, const Eigen::VectorXd& u_feedthrough) {
  ExpectVector(y, model_.ny(), "y", "SteadyStateKalmanFilter::Correct");
  innovation_ = y;
  innovation_.noalias() -= model_.C * x_predicted_;
  if (u_feedthrough.size() != 0) {
    ExpectVector(u_feedthrough, model_.nu(), "u_feedthrough",
                 "SteadyStateKalmanFilter::Correct");
    innovation_.noalias() -= model_.D * u_feedthrough;
  }
  x_filtered_ = x_predicted_;
  x_filtered_.noalias() += gains_.M * innovation_;
  return x_filtered_;
}

void SteadyStateKalmanFilter::Predict(const Eigen::VectorXd& u) {
  ExpectVector(u, model_.nu(), "u", "SteadyStateKalmanFilter::Predict");
  // x_filtered_ is used as scratch: x_{k+1|k} = A x_{k|k-1} + B u + L e.
  x_filtered_.noalias() = model_.A * x_predicted_;
  x_filtered_.noalias() += model_.B * u;
  x_filtered_.noalias() += gains_.L * innovation_;
  x_predicted_.swap(x_filtered_);
  x_filtered_ = x_predicted_;
  innovation_.setZero();
}

// ---------------------------------------------------------------------------------------
// TimeVaryingKalmanFilter

TimeVaryingKalmanFilter::TimeVaryingKalmanFilter(const Eigen::MatrixXd& Q,
                                                 const Eigen::MatrixXd& R,
                                                 const Eigen::MatrixXd& N,
                                                 const Eigen::VectorXd& x0,
                                                 const Eigen::MatrixXd& P0) {
  const char* who = "TimeVaryingKalmanFilter";
  const Eigen::Index nx = Q.rows();
  Expect(Q, nx, nx, "Q", who);
  const Eigen::Index ny = R.rows();
  Expect(R, ny, ny, "R", who);
  if (nx == 0 || ny == 0) {
    throw std::invalid_argument("TimeVaryingKalmanFilter: Q and R must be non-empty");
  }
  if (N.size() != 0) Expect(N, nx, ny, "N", who);
  if (!Q.allFinite() || !R.allFinite() || !N.allFinite()) {
    throw std::invalid_argument("TimeVaryingKalmanFilter: Q, R, N must be finite");
  }
  Eigen::LLT<Eigen::MatrixXd> llt(0.5 * (R + R.transpose()));
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("TimeVaryingKalmanFilter: R must be positive definite");
  }
  Q_ = 0.5 * (Q + Q.transpose());
  R_ = 0.5 * (R + R.transpose());
  N_ = N.size() == 0 ? Eigen::MatrixXd::Zero(nx, ny) : N;
  L_ = Eigen::MatrixXd::Zero(nx, ny);
  M_ = Eigen::MatrixXd::Zero(nx, ny);
  pct_.resize(nx, ny);
  apct_.resize(nx, ny);
  s_.resize(ny, ny);
  ap_.resize(nx, nx);
  p_next_.resize(nx, nx);
  x_next_.resize(nx);
  innovation_ = Eigen::VectorXd::Zero(ny);
  s_llt_ = Eigen::LLT<Eigen::MatrixXd>(R_);  // sizes the factorization's storage
  Reset(x0, P0);
}

void TimeVaryingKalmanFilter::Reset(const Eigen::VectorXd& x0,
                                    const Eigen::MatrixXd& P0) {
  const char* who = "TimeVaryingKalmanFilter::Reset";
  ExpectVector(x0, Q_.rows(), "x0", who);
  Expect(P0, Q_.rows(), Q_.rows(), "P0", who);
  x_predicted_ = x0;
  x_filtered_ = x0;
  P_ = 0.5 * (P0 + P0.transpose());
  innovation_.setZero();
  gains_current_ = false;
}

void TimeVaryingKalmanFilter::CheckModel(const StateSpace& model) const {
  const char* who = "TimeVaryingKalmanFilter";
  const Eigen::Index nx = Q_.rows();
  const Eigen::Index ny = R_.rows();
  Expect(model.A, nx, nx, "model.A", who);
  if (model.B.rows() != nx) Expect(model.B, nx, model.B.cols(), "model.B", who);
  Expect(model.C, ny, nx, "model.C", who);
  if (model.D.size() != 0) Expect(model.D, ny, model.B.cols(), "model.D", who);
}

void TimeVaryingKalmanFilter::ComputeGains(const StateSpace& model) {
  pct_.noalias() = P_ * model.C.transpose();
  s_ = R_;
  s_.noalias() += model.C * pct_;
  apct_ = N_;
  apct_.noalias() += model.A * pct_;
  s_llt_.compute(s_);
  if (s_llt_.info() != Eigen::Success) {
    throw std::invalid_argument(
        "TimeVaryingKalmanFilter: the innovation covariance C P Cᵀ + R is not positive "
        "definite");
  }
  // L = apct S⁻¹, M = pct S⁻¹ (S symmetric): solve S Lᵀ = apctᵀ in place.
  L_ = apct_;
  M_ = pct_;
  s_llt_.matrixL().solveInPlace(L_.transpose());
  s_llt_.matrixU().solveInPlace(L_.transpose());
  s_llt_.matrixL().solveInPlace(M_.transpose());
  s_llt_.matrixU().solveInPlace(M_.transpose());
  gains_current_ = true;
}

const Eigen::VectorXd& TimeVaryingKalmanFilter::Correct(
    const StateSpace& model, const Eigen::VectorXd& y,
    const Eigen::VectorXd& u_feedthrough) {
  CheckModel(model);
  ExpectVector(y, R_.rows(), "y", "TimeVaryingKalmanFilter::Correct");
  ComputeGains(model);
  innovation_ = y;
  innovation_.noalias() -= model.C * x_predicted_;
  if (u_feedthrough.size() != 0 && model.D.size() != 0) {
    ExpectVector(u_feedthrough, model.D.cols(), "u_feedthrough",
                 "TimeVaryingKalmanFilter::Correct");
    innovation_.noalias() -= model.D * u_feedthrough;
  }
  x_filtered_ = x_predicted_;
  x_filtered_.noalias() += M_ * innovation_;
  return x_filtered_;
}

void TimeVaryingKalmanFilter::Predict(const StateSpace& model, const Eigen::VectorXd& u) {
  CheckModel(model);
  ExpectVector(u, model.B.cols(), "u", "TimeVaryingKalmanFilter::Predict");
  if (!gains_current_) {
    ComputeGains(model);
    innovation_.setZero();
  }
  x_next_.noalias() = model.A * x_predicted_;
  x_next_.noalias() += model.B * u;
  x_next_.noalias() += L_ * innovation_;
  x_predicted_.swap(x_next_);
  x_filtered_ = x_predicted_;
  // P⁺ = A P Aᵀ − (A P Cᵀ + N) Lᵀ + Q.
  ap_.noalias() = model.A * P_;
  p_next_ = Q_;
  p_next_.noalias() += ap_ * model.A.transpose();
  p_next_.noalias() -= apct_ * L_.transpose();
  P_ = 0.5 * (p_next_ + p_next_.transpose());
  innovation_.setZero();
  gains_current_ = false;
}

}  // namespace ampc
