#pragma once

// Plants for the tests of the generic controllers, made with AutoDiffPlant: an unstable
// cart-pole-like plant (4 states, 1 input, the pole mass steps) and a stable 2×2 MIMO
// plant (the first state's decay rate steps), and a closed loop by RK4 on a Plant.

#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "ampc/models/plants/autodiff_plant.h"
#include "ampc/studies/controllers/system_controller.h"

namespace ampc::test {

// Cart-pole, θ = 0 upright: p = [pole_mass (steps), cart_mass, length, g].
struct TestCartPoleRhs {
  template <typename T>
  Eigen::Matrix<T, 4, 1> operator()(const Eigen::Matrix<T, 4, 1>& x,
                                    const Eigen::Matrix<T, 1, 1>& u,
                                    const Eigen::VectorXd& p) const {
    using std::cos;
    using std::sin;
    const double m = p(0), mc = p(1), l = p(2), g = p(3);
    const T s = sin(x(2)), c = cos(x(2));
    const T den = mc + m * s * s;
    Eigen::Matrix<T, 4, 1> dx;
    dx(0) = x(1);
    dx(1) = (u(0) + m * l * x(3) * x(3) * s - m * g * s * c) / den;
    dx(2) = x(3);
    dx(3) = (-u(0) * c - m * l * x(3) * x(3) * s * c + (mc + m) * g * s) / (l * den);
    return dx;
  }
};

// x1' = −k x1 + u1 + 0.3 u2 − 0.05 x1 x2, x2' = −1.5 x2 + 0.2 u1 + u2: p = [k (steps)].
struct TestMimoRhs {
  template <typename T>
  Eigen::Matrix<T, 2, 1> operator()(const Eigen::Matrix<T, 2, 1>& x,
                                    const Eigen::Matrix<T, 2, 1>& u,
                                    const Eigen::VectorXd& p) const {
    Eigen::Matrix<T, 2, 1> dx;
    dx(0) = -p(0) * x(0) + u(0) + 0.3 * u(1) - 0.05 * x(0) * x(1);
    dx(1) = -1.5 * x(1) + 0.2 * u(0) + u(1);
    return dx;
  }
};

inline std::shared_ptr<const Plant> TestCartPole() {
  PlantRowInfo info;
  info.name = "test_cart_pole";
  PlantParameterSpec m{"pole_mass", 0.2, "kg", "pole mass", 0.0, 5.0, true, true};
  PlantParameterSpec mc{"cart_mass", 1.0, "kg", "cart mass", 0.0, 10.0, true, false};
  PlantParameterSpec l{"length", 0.5, "m", "pole length", 0.0, 5.0, true, false};
  PlantParameterSpec g{"g", 9.81, "m/s^2", "gravity", 0.0, 20.0, true, false};
  info.parameters = {m, mc, l, g};
  info.states = {
      {"x", "m", ""}, {"v", "m/s", ""}, {"theta", "rad", ""}, {"omega", "rad/s", ""}};
  info.inputs = {{"force", "N", ""}};
  info.outputs = {{"x", "m", ""}, {"theta", "rad", ""}};
  info.output_states = {0, 2};
  info.input_limits = [](const Eigen::VectorXd&, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Constant(1, -30.0);
    *hi = Eigen::VectorXd::Constant(1, 30.0);
  };
  info.equilibrium = [](const Eigen::VectorXd&) {
    return std::make_pair(Eigen::VectorXd::Zero(4).eval(),
                          Eigen::VectorXd::Zero(1).eval());
  };
  info.failure = [](const Eigen::VectorXd& x, const Eigen::VectorXd&) {
    return std::abs(x(2)) > 1.0 ? std::string("|theta| > 1 rad") : std::string();
  };
  return std::make_shared<AutoDiffPlant<TestCartPoleRhs, 4, 1>>(std::move(info),
                                                                TestCartPoleRhs{});
}

inline std::shared_ptr<const Plant> TestMimo(bool stepping = true) {
  PlantRowInfo info;
  info.name = "test_mimo";
  PlantParameterSpec k{"k", 1.0, "1/s", "decay rate of x1", 0.0, 10.0, true, stepping};
  info.parameters = {k};
  info.states = {{"x1", "", ""}, {"x2", "", ""}};
  info.inputs = {{"u1", "", ""}, {"u2", "", ""}};
  info.outputs = {{"y1", "", ""}, {"y2", "", ""}};
  info.output_states = {0, 1};
  info.input_limits = [](const Eigen::VectorXd&, Eigen::VectorXd* lo,
                         Eigen::VectorXd* hi) {
    *lo = Eigen::VectorXd::Constant(2, 0.0);
    *hi = Eigen::VectorXd::Constant(2, 10.0);
  };
  // At x = (1, 1): u solves [1 0.3; 0.2 1] u = (k + 0.05, 1.5).
  info.equilibrium = [](const Eigen::VectorXd& p) {
    Eigen::Matrix2d b;
    b << 1.0, 0.3, 0.2, 1.0;
    const Eigen::Vector2d u = b.lu().solve(Eigen::Vector2d(p(0) + 0.05, 1.5));
    return std::make_pair(Eigen::VectorXd::Ones(2).eval(), Eigen::VectorXd(u));
  };
  info.failure = [](const Eigen::VectorXd&, const Eigen::VectorXd&) {
    return std::string();
  };
  return std::make_shared<AutoDiffPlant<TestMimoRhs, 2, 2>>(std::move(info),
                                                            TestMimoRhs{});
}

// The nominal parameters of `plant` (its defaults).
inline Eigen::VectorXd Defaults(const Plant& plant) {
  Eigen::VectorXd p(plant.parameters().size());
  for (std::size_t i = 0; i < plant.parameters().size(); ++i) {
    p(static_cast<Eigen::Index>(i)) = plant.parameters()[i].value;
  }
  return p;
}

// The context of `plant` at its defaults, sample time ts.
inline SystemContext ContextOf(std::shared_ptr<const Plant> plant, double ts) {
  SystemContext c;
  c.plant = plant;
  c.parameters = Defaults(*plant);
  c.ts = ts;
  for (const PlantParameterSpec& s : plant->parameters()) {
    if (s.steps) c.scheduling_names.push_back(s.name);
  }
  std::tie(c.x_eq, c.u_eq) = plant->Equilibrium(c.parameters);
  return c;
}

// What a test loop records.
struct TestRun {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> y, u;
  bool failed = false;
  std::string failure;  // why the run stopped (Plant::Failure), if it did
  double max_abs_output(int i) const {
    double m = 0;
    for (const auto& v : y) m = std::max(m, std::abs(v(i)));
    return m;
  }
};

// Runs `controller` on `plant` from x0 for `duration` s: the reference r(t), the
// parameters p(t) (also the scheduling values), the input saturated to the limits and
// held over each sample, 10 RK4 steps per sample.
template <typename Reference, typename Parameters>
TestRun RunTestLoop(const Plant& plant, SystemController& controller, double ts,
                    double duration, Eigen::VectorXd x, Reference reference,
                    Parameters parameters, const std::vector<int>& scheduling_index) {
  TestRun run;
  controller.Reset();
  const int n = static_cast<int>(std::lround(duration / ts));
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    const Eigen::VectorXd p = parameters(t);
    Eigen::VectorXd sched(static_cast<Eigen::Index>(scheduling_index.size()));
    for (std::size_t i = 0; i < scheduling_index.size(); ++i) {
      sched(static_cast<Eigen::Index>(i)) = p(scheduling_index[i]);
    }
    const Eigen::VectorXd y = plant.Outputs(x, p);
    Eigen::VectorXd u = controller.Step(t, y, reference(t), sched).u;
    Eigen::VectorXd lo, hi;
    plant.InputLimits(p, &lo, &hi);
    u = u.cwiseMax(lo).cwiseMin(hi);
    run.t.push_back(t);
    run.y.push_back(y);
    run.u.push_back(u);
    const double h = ts / 10;
    for (int i = 0; i < 10; ++i) {
      const Eigen::VectorXd k1 = plant.Derivative(x, u, p);
      const Eigen::VectorXd k2 = plant.Derivative(x + 0.5 * h * k1, u, p);
      const Eigen::VectorXd k3 = plant.Derivative(x + 0.5 * h * k2, u, p);
      const Eigen::VectorXd k4 = plant.Derivative(x + h * k3, u, p);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    if (!plant.Failure(x, p).empty() || !x.allFinite()) {
      run.failed = true;
      run.failure = "t = " + std::to_string(t) + ": " + plant.Failure(x, p);
      break;
    }
  }
  return run;
}

}  // namespace ampc::test
