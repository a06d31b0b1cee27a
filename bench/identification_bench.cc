// Timing of the local-model fit on closed-loop data of the unstable pendulum
// (θ-dynamics of docs/plant.md sampled at 0.01 s), N samples, order 2, innovation form.

#include <random>

#include <benchmark/benchmark.h>

#include "ampc/core/systems/discretize.h"
#include "ampc/identification/fit_local_model.h"

namespace {

ampc::IoSegment ClosedLoopData(int n) {
  const double Me = 19.0, m = 2.8, l = 0.24431, R = 0.15, g = 9.81;
  Eigen::Matrix2d A;
  A << 0, 1, (Me + m) * g / (Me * l), 0;
  const ampc::StateSpace sys =
      ampc::DiscretizeZoh(ampc::MakeStateSpace(A, Eigen::Vector2d(0, -1.0 / (R * Me * l)),
                                               Eigen::RowVector2d(1, 0)),
                          0.01);
  std::mt19937 rng(1);
  std::normal_distribution<double> r(0.0, 10.0), v(0.0, 1e-3);
  ampc::IoSegment d{Eigen::MatrixXd(n, 1), Eigen::MatrixXd(n, 1)};
  Eigen::Vector2d x(0.02, 0.0);
  double prev = 0.0;
  for (int k = 0; k < n; ++k) {
    d.y(k) = x(0) + v(rng);
    const double deriv = k == 0 ? 0.0 : (d.y(k) - prev) / 0.01;
    prev = d.y(k);
    d.u(k) = 101.0 * d.y(k) + 9.7 * deriv + r(rng);
    x = sys.A * x + sys.B * d.u(k);
  }
  return d;
}

void BM_FitLocalModel(benchmark::State& state) {
  const ampc::IoSegment data = ClosedLoopData(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    benchmark::DoNotOptimize(ampc::FitLocalModel({data}, 0.01));
  }
}
BENCHMARK(BM_FitLocalModel)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);

}  // namespace
