#pragma once

/// @file
/// Explicit integrators for ẋ = f(t, x), generic over the state type (any fixed- or
/// dynamic-size Eigen vector) and the right-hand side (any callable
/// `Vector f(double t, const Vector& x)`): fixed-step classical Runge–Kutta 4 and the
/// adaptive Dormand–Prince 5(4) pair with error control and dense output.
///
/// Events: both integrate exactly from t0 to t1 and never step past t1, so a caller
/// splits at an event (a payload change, a new torque sample) by integrating up to it,
/// changing the right-hand side, and continuing from it.

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace ampc {

/// One classical RK4 step of length h from (t, x):
/// @f[ x^+ = x + \tfrac{h}{6}(k_1 + 2k_2 + 2k_3 + k_4). @f]
template <typename Vector, typename F>
Vector Rk4Step(const F& f, double t, const Vector& x, double h) {
  const Vector k1 = f(t, x);
  const Vector k2 = f(t + 0.5 * h, Vector(x + (0.5 * h) * k1));
  const Vector k3 = f(t + 0.5 * h, Vector(x + (0.5 * h) * k2));
  const Vector k4 = f(t + h, Vector(x + h * k3));
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

/// Integrates from t0 to t1 with RK4 in ceil((t1 − t0)/dt) equal steps (each ≤ dt, so
/// the last one ends exactly at t1; t1 − t0 an integer multiple of dt gives steps of
/// exactly dt up to rounding). Returns the number of steps taken; t1 == t0 takes none.
/// @throws std::invalid_argument when dt ≤ 0 or t1 < t0.
template <typename Vector, typename F>
int IntegrateRk4(const F& f, double t0, double t1, Vector* x, double dt) {
  if (!(dt > 0.0)) throw std::invalid_argument("IntegrateRk4: dt must be > 0");
  if (!(t1 >= t0)) throw std::invalid_argument("IntegrateRk4: t1 must be >= t0");
  if (t1 == t0) return 0;
  const double span = t1 - t0;
  // The 1e-9 slack keeps a span that is a multiple of dt from gaining a sliver step.
  const int steps = std::max(1, static_cast<int>(std::ceil(span / dt - 1e-9)));
  const double h = span / steps;
  for (int i = 0; i < steps; ++i) {
    const double t = (i + 1 == steps) ? t1 - h : t0 + i * h;
    *x = Rk4Step(f, t, *x, h);
  }
  return steps;
}

/// Settings of the Dormand–Prince 5(4) integrator.
struct Dopri5Settings {
  double rel_tol = 1e-9;    ///< Relative tolerance per component, > 0.
  double abs_tol = 1e-12;   ///< Absolute tolerance per component, > 0.
  double initial_step = 0;  ///< First step in s; 0 picks one from f (≥ 0).
  double max_step = std::numeric_limits<double>::infinity();  ///< Largest step, s, > 0.
  long max_steps =
      10000000;  ///< Most steps (accepted + rejected) per Integrate call, > 0.

  /// Tight settings for reference runs and invariants: rel_tol = abs_tol = 1e-12.
  static Dopri5Settings Reference() {
    Dopri5Settings s;
    s.rel_tol = 1e-12;
    s.abs_tol = 1e-12;
    return s;
  }

  /// @throws std::invalid_argument naming the bad field.
  void Validate() const {
    if (!(rel_tol > 0.0)) throw std::invalid_argument("rel_tol: must be > 0");
    if (!(abs_tol > 0.0)) throw std::invalid_argument("abs_tol: must be > 0");
    if (!(initial_step >= 0.0)) throw std::invalid_argument("initial_step: must be >= 0");
    if (!(max_step > 0.0)) throw std::invalid_argument("max_step: must be > 0");
    if (max_steps <= 0) throw std::invalid_argument("max_steps: must be > 0");
  }
};

/// Counters of a Dormand–Prince integrator since construction.
struct Dopri5Stats {
  long accepted = 0;     ///< Accepted steps.
  long rejected = 0;     ///< Rejected steps.
  long evaluations = 0;  ///< Right-hand-side evaluations.
};

/// The continuous extension of one accepted Dormand–Prince step (Hairer, Nørsett &
/// Wanner, Solving ODEs I, §II.6; the DOPRI5 code's fourth-order dense output):
/// @f[ x(t_0 + \sigma h) = r_1 + \sigma(r_2 + (1-\sigma)(r_3 + \sigma(r_4 +
///     (1-\sigma) r_5))). @f]
template <typename Vector>
struct Dopri5DenseStep {
  double t0 = 0.0;  ///< Start of the step, s.
  double h = 0.0;   ///< Length of the step, s.
  ///@{
  Vector r1, r2, r3, r4, r5;  ///< Interpolation coefficients.
  ///@}

  /// The interpolated state at t ∈ [t0, t0 + h].
  Vector Evaluate(double t) const {
    const double s = (t - t0) / h;
    const double s1 = 1.0 - s;
    return r1 + s * (r2 + s1 * (r3 + s * (r4 + s1 * r5)));
  }
};

/// Adaptive Dormand–Prince 5(4) with local extrapolation (the fifth-order solution is
/// propagated), FSAL within one Integrate call, the error norm
/// @f[ \|e\| = \sqrt{\tfrac1n \sum_i (e_i / (a + r \max(|x_i|, |x_i^+|)))^2} @f]
/// and step control h ← h·min(5, max(0.2, 0.9‖e‖^{−1/5})). Holds the step-size estimate
/// between calls, so successive control samples continue smoothly.
template <typename Vector>
class Dopri5Integrator {
 public:
  /// @throws std::invalid_argument when settings fail Validate().
  explicit Dopri5Integrator(Dopri5Settings settings = {}) : settings_(settings) {
    settings_.Validate();
  }

  /// Integrates *x from t0 to t1 (≥ t0), never stepping past t1; after every accepted
  /// step calls `observer(const Dopri5DenseStep<Vector>&)` when one is given.
  /// @throws std::runtime_error when the step size underflows or max_steps is reached
  ///         (e.g. a non-finite right-hand side).
  template <typename F>
  void Integrate(const F& f, double t0, double t1, Vector* x) {
    Integrate(f, t0, t1, x, [](const Dopri5DenseStep<Vector>&) {});
  }

  /// As above, with an observer of the dense output.
  template <typename F, typename Observer>
  void Integrate(const F& f, double t0, double t1, Vector* x, Observer&& observer) {
    if (!(t1 >= t0)) throw std::invalid_argument("Dopri5Integrator: t1 must be >= t0");
    if (t1 == t0) return;
    double t = t0;
    Vector k1 = f(t, *x);
    ++stats_.evaluations;
    if (h_ <= 0.0) h_ = InitialStep(*x, k1, t1 - t0);
    long steps = 0;
    bool last_rejected = false;
    while (t < t1) {
      if (++steps > settings_.max_steps) {
        throw std::runtime_error("Dopri5Integrator: more than max_steps steps");
      }
      double h = std::min(h_, settings_.max_step);
      const bool final_step = t + h >= t1 - 1e-14 * std::max(1.0, std::abs(t1));
      if (final_step) h = t1 - t;
      if (!(h > 1e-15 * std::max(1.0, std::abs(t)))) {
        throw std::runtime_error("Dopri5Integrator: step size underflow at t = " +
                                 std::to_string(t));
      }
      const Vector& y = *x;
      const Vector k2 = f(t + h / 5.0, Vector(y + h * (k1 / 5.0)));
      const Vector k3 =
          f(t + 3.0 * h / 10.0, Vector(y + h * (3.0 / 40.0 * k1 + 9.0 / 40.0 * k2)));
      const Vector k4 =
          f(t + 4.0 * h / 5.0,
            Vector(y + h * (44.0 / 45.0 * k1 - 56.0 / 15.0 * k2 + 32.0 / 9.0 * k3)));
      const Vector k5 = f(t + 8.0 * h / 9.0,
                          Vector(y + h * (19372.0 / 6561.0 * k1 - 25360.0 / 2187.0 * k2 +
                                          64448.0 / 6561.0 * k3 - 212.0 / 729.0 * k4)));
      const Vector k6 =
          f(t + h, Vector(y + h * (9017.0 / 3168.0 * k1 - 355.0 / 33.0 * k2 +
                                   46732.0 / 5247.0 * k3 + 49.0 / 176.0 * k4 -
                                   5103.0 / 18656.0 * k5)));
      const Vector y1 =
          y + h * (35.0 / 384.0 * k1 + 500.0 / 1113.0 * k3 + 125.0 / 192.0 * k4 -
                   2187.0 / 6784.0 * k5 + 11.0 / 84.0 * k6);
      const Vector k7 = f(t + h, y1);
      stats_.evaluations += 6;
      const Vector err =
          h * (71.0 / 57600.0 * k1 - 71.0 / 16695.0 * k3 + 71.0 / 1920.0 * k4 -
               17253.0 / 339200.0 * k5 + 22.0 / 525.0 * k6 - 1.0 / 40.0 * k7);
      double sum = 0.0;
      for (Eigen::Index i = 0; i < err.size(); ++i) {
        const double sc = settings_.abs_tol +
                          settings_.rel_tol * std::max(std::abs(y(i)), std::abs(y1(i)));
        sum += (err(i) / sc) * (err(i) / sc);
      }
      const double norm = std::sqrt(sum / static_cast<double>(err.size()));
      if (!std::isfinite(norm)) {
        // A non-finite stage: shrink hard and retry.
        ++stats_.rejected;
        h_ = h * 0.1;
        last_rejected = true;
        continue;
      }
      double factor = norm == 0.0 ? 5.0 : 0.9 * std::pow(norm, -0.2);
      factor = std::min(5.0, std::max(0.2, factor));
      if (norm <= 1.0) {
        ++stats_.accepted;
        Dopri5DenseStep<Vector> dense;
        dense.t0 = t;
        dense.h = h;
        dense.r1 = y;
        dense.r2 = y1 - y;
        dense.r3 = h * k1 - dense.r2;
        dense.r4 = dense.r2 - h * k7 - dense.r3;
        dense.r5 =
            h *
            (-12715105075.0 / 11282082432.0 * k1 + 87487479700.0 / 32700410799.0 * k3 -
             10690763975.0 / 1880347072.0 * k4 + 701980252875.0 / 199316789632.0 * k5 -
             1453857185.0 / 822651844.0 * k6 + 69997945.0 / 29380423.0 * k7);
        t = final_step ? t1 : t + h;
        *x = y1;
        k1 = k7;
        if (last_rejected) factor = std::min(1.0, factor);
        // Keep the controller's step estimate unless this step was clipped at t1.
        if (!final_step || h >= h_) h_ = h * factor;
        last_rejected = false;
        observer(dense);
      } else {
        ++stats_.rejected;
        h_ = h * factor;
        last_rejected = true;
      }
    }
  }

  /// Forgets the step-size estimate (the next call picks a fresh initial step).
  void Reset() { h_ = 0.0; }
  /// Counters since construction.
  const Dopri5Stats& stats() const { return stats_; }
  /// The settings in use.
  const Dopri5Settings& settings() const { return settings_; }

 private:
  double InitialStep(const Vector& x, const Vector& f0, double span) const {
    if (settings_.initial_step > 0.0) return std::min(settings_.initial_step, span);
    double d0 = 0.0;
    double d1 = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double sc = settings_.abs_tol + settings_.rel_tol * std::abs(x(i));
      d0 += (x(i) / sc) * (x(i) / sc);
      d1 += (f0(i) / sc) * (f0(i) / sc);
    }
    double h = (d0 < 1e-10 || d1 < 1e-10) ? 1e-6 : 0.01 * std::sqrt(d0 / d1);
    // A fifth-order method: scale the first guess down to the tolerance.
    h = std::min(h, std::pow(settings_.rel_tol, 0.2) * 0.1);
    return std::min({h, span, settings_.max_step});
  }

  Dopri5Settings settings_;
  Dopri5Stats stats_;
  double h_ = 0.0;
};

}  // namespace ampc
