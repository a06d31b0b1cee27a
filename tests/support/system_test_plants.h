#pragma once

// Test helper: a small plant of the plant table for the closed loop on any plant
// (studies/engine/system_loop.h) and a proportional controller for it.
//
// "engine_first_order": one state x (the output y = x), one input u,
//   ẋ = −c·x + b·u + a,
// parameters c ≥ 0 (leak), b ≥ 0 (gain), a (drift, the one that may step during a run),
// u_max > 0 (|u| ≤ u_max) and x_fail > 0 (the run fails once |x| > x_fail). Its
// equilibrium keeps x = 0 with u = −a / b (u = 0 when b = 0). With c = 0 and a held input
// the state is a polynomial of degree one in t, which RK4 integrates exactly: the tests
// check events and saturation against closed forms.

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Dense>

#include "ampc/models/plants/autodiff_plant.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc::testing {

/// Parameter indices of the engine_first_order plant.
enum EngineFirstOrderParameter {
  kLeak = 0,
  kGain = 1,
  kDrift = 2,
  kUMax = 3,
  kXFail = 4
};

/// The right-hand side ẋ = −c·x + b·u + a.
struct EngineFirstOrderRhs {
  template <typename T>
  Eigen::Matrix<T, 1, 1> operator()(const Eigen::Matrix<T, 1, 1>& x,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    Eigen::Matrix<T, 1, 1> d;
    d(0) = -p(kLeak) * x(0) + p(kGain) * u(0) + p(kDrift);
    return d;
  }
};

/// The engine_first_order plant (see the file comment).
inline std::shared_ptr<const Plant> MakeEngineFirstOrderPlant() {
  PlantRowInfo info;
  info.name = "engine_first_order";
  const double inf = std::numeric_limits<double>::infinity();
  info.parameters = {
      {"c", 0.0, "1/s", "leak", 0.0, inf, false, false},
      {"b", 1.0, "1/s", "input gain", 0.0, inf, false, false},
      {"a", 0.0, "m/s", "drift", -inf, inf, false, true},
      {"u_max", 10.0, "", "input limit", 0.0, inf, true, false},
      {"x_fail", 100.0, "m", "failure bound", 0.0, inf, true, false},
  };
  info.states = {{"x", "m", "position"}};
  info.inputs = {{"u", "", "input"}};
  info.outputs = {{"x", "m", "position"}};
  info.output_states = {0};
  info.input_limits = [](const Eigen::VectorXd& p, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Constant(1, -p(kUMax));
    *hi = Eigen::VectorXd::Constant(1, p(kUMax));
  };
  info.equilibrium = [](const Eigen::VectorXd& p) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(1);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
    if (p(kGain) != 0.0) u(0) = -p(kDrift) / p(kGain);
    return std::make_pair(x, u);
  };
  info.failure = [](const Eigen::VectorXd& x, const Eigen::VectorXd& p) {
    return std::abs(x(0)) > p(kXFail) ? std::string("|x| > x_fail") : std::string();
  };
  return std::make_shared<AutoDiffPlant<EngineFirstOrderRhs, 1, 1>>(
      std::move(info), EngineFirstOrderRhs{});
}

/// The default parameters of engine_first_order with some replaced.
inline Eigen::VectorXd EngineFirstOrderParameters(double c = 0.0, double b = 1.0,
                                                  double a = 0.0, double u_max = 10.0,
                                                  double x_fail = 100.0) {
  Eigen::VectorXd p(5);
  p << c, b, a, u_max, x_fail;
  return p;
}

/// u = u_eq + k·(r − y) + bias on every output/input pair (ny = nu), optionally a NaN
/// from `nan_from` s on; records what it was given.
class ProportionalTestController final : public SystemController {
 public:
  /// @param u_eq the equilibrium input; @param k the gain; @param bias added to u.
  ProportionalTestController(Eigen::VectorXd u_eq, double k, double bias = 0.0,
                             double nan_from = std::numeric_limits<double>::infinity())
      : u_eq_(std::move(u_eq)), k_(k), bias_(bias), nan_from_(nan_from) {}

  std::string_view name() const override { return "engine_p"; }

  const SystemControlOutput& Step(double t, const Eigen::VectorXd& y,
                                  const Eigen::VectorXd& r,
                                  const Eigen::VectorXd& scheduling) override {
    ++steps_;
    last_scheduling_ = scheduling;
    out_.u = u_eq_ + k_ * (r - y) + Eigen::VectorXd::Constant(u_eq_.size(), bias_);
    if (t >= nan_from_) out_.u(0) = std::numeric_limits<double>::quiet_NaN();
    return out_;
  }

  void Reset() override {
    steps_ = 0;
    ++resets_;
  }

  int steps() const { return steps_; }    ///< Steps since Reset.
  int resets() const { return resets_; }  ///< Resets so far.
  /// The scheduling values of the last step.
  const Eigen::VectorXd& last_scheduling() const { return last_scheduling_; }

 private:
  Eigen::VectorXd u_eq_;
  double k_, bias_, nan_from_;
  SystemControlOutput out_;
  Eigen::VectorXd last_scheduling_;
  int steps_ = 0, resets_ = 0;
};

}  // namespace ampc::testing
