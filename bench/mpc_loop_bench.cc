// The C++ side of the Python-overhead comparison (bench/mpc_loop.py is the Python side,
// the same loop through the `ampc` module): 1000 closed-loop samples of the paper-size
// adaptive MPC (Table 8: p 10, m 2; active_set, condensed) on the synthetic LPV
// two-mass plant of mpc_bench.cc, ρ moving every sample, |u| ≤ 15. One benchmark
// iteration is the whole loop of 1000 samples (the controller is built, untimed, before
// each); per-sample time = reported time / 1000.
//
// Run: build/release/bench/bench_mpc_loop --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true   (quote the _median row)

#include <cmath>

#include <benchmark/benchmark.h>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {
namespace {

StateSpace LoopTwoMass(double m1) {
  const double m2 = 0.5, k = 20.0, c = 0.5;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4);
  A(0, 2) = A(1, 3) = 1.0;
  A(2, 0) = -2.0 * k / m1;
  A(2, 1) = k / m1;
  A(2, 2) = -c / m1;
  A(3, 0) = k / m2;
  A(3, 1) = -k / m2;
  A(3, 3) = -c / m2;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(4, 2);
  B(2, 0) = B(2, 1) = 1.0 / m1;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(1, 4);
  C(0, 1) = 1.0;
  return MakeStateSpace(A, B, C);
}

void BM_MpcLoop1000(benchmark::State& state) {
  std::vector<LpvPoint> points;
  for (double rho : {0.2, 0.3, 0.4}) points.push_back({rho, LoopTwoMass(rho), {}, {}});
  const LpvModel model("rho", points);
  AdaptiveMpcSettings s = AdaptiveMpcSettings::PaperTable8();
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -15.0);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, 15.0);
  s.measurement_noise = Eigen::MatrixXd::Constant(1, 1, 1e-4);
  const StateSpace plant = DiscretizeZoh(model.At(0.3), s.ts);
  double checksum = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    AdaptiveMpcController mpc(model, s);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
    Eigen::VectorXd y(1), w(2);
    Eigen::MatrixXd r(1, 1);
    state.ResumeTiming();
    for (int k = 0; k < 1000; ++k) {
      const double t = 0.01 * k;
      const double rho = 0.3 + 0.1 * std::sin(0.5 * t);
      r(0, 0) = std::fmod(t, 4.0) < 2.0 ? 1.0 : -1.0;
      y.noalias() = plant.C * x;
      const MpcStepReport& rep = mpc.Step(y, rho, r);
      w << rep.u(0), 0.5;
      x = plant.A * x + plant.B * w;
    }
    checksum += x(1);
  }
  benchmark::DoNotOptimize(checksum);
  state.counters["final_y"] = checksum / static_cast<double>(state.iterations());
}
BENCHMARK(BM_MpcLoop1000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ampc
