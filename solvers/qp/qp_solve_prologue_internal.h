#pragma once

// What the iterative QP backends (admm, ipm) do alike around their iteration: keep the
// warm start between solves, refuse to solve after a failed set-up, and time the solve
// against settings().time_limit_s.

#include <chrono>
#include <cmath>
#include <string>

#include <Eigen/Core>

#include "ampc/solvers/qp/qp_solver.h"

namespace ampc::internal {

// The warm start a backend keeps (unscaled): the last solution, or what WarmStart gave.
struct QpWarmStart {
  Eigen::VectorXd x, y;
  bool has_previous = false;  // x, y hold a previous solve's solution.
  bool user_x = false;        // x (y) was given by WarmStart for the next solve.
  bool user_y = false;

  // DoWarmStart: an empty vector leaves its part as it is.
  void Give(const Eigen::VectorXd& x_given, const Eigen::VectorXd& y_given) {
    if (x_given.size() > 0) {
      x = x_given;
      user_x = true;
    }
    if (y_given.size() > 0) {
      y = y_given;
      user_y = true;
    }
  }
  // No previous solution and nothing given; x, y zero of sizes n, m (a set-up).
  void Reset(int n, int m) {
    Forget();
    x.setZero(n);
    y.setZero(m);
  }
  // No previous solution and nothing given.
  void Forget() { has_previous = user_x = user_y = false; }
  // Whether a solve starts warm: from the previous solution (if settings().warm_start)
  // or from what was given.
  bool Warm(bool warm_start) const {
    return (warm_start && has_previous) || user_x || user_y;
  }
  // A solve took what was given.
  void Consumed() { user_x = user_y = false; }
  // A solve's solution (unscaled) for the next one.
  void Remember(const Eigen::VectorXd& x_solved, const Eigen::VectorXd& y_solved) {
    x = x_solved;
    y = y_solved;
    has_previous = true;
  }
  // After a new set-up: the solution of `before` (taken before it) is kept, usable as a
  // previous solution when `usable`; what was given is not.
  void KeepAcrossSetup(const QpWarmStart& before, bool usable) {
    x = before.x;
    y = before.y;
    has_previous = before.has_previous && usable;
  }
};

// The start of a backend's DoSolve: false (and result kNumericalError with `error`) when
// the set-up failed numerically.
inline bool QpSetupSucceeded(bool ok, const std::string& error, QpResult* result) {
  if (ok) return true;
  result->status = QpStatus::kNumericalError;
  result->message = error;
  return false;
}

// Wall time since the solve started, against settings().time_limit_s.
class QpSolveClock {
 public:
  explicit QpSolveClock(double time_limit_s)
      : start_(std::chrono::steady_clock::now()),
        limit_(time_limit_s),
        timed_(std::isfinite(time_limit_s)) {}

  bool timed() const { return timed_; }    ///< Whether a finite time limit is set.
  double limit() const { return limit_; }  ///< The limit, s.
  /// Seconds since construction.
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
  double limit_;
  bool timed_;
};

}  // namespace ampc::internal
