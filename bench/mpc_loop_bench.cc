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
#include "support/two_mass.h"

namespace ampc {
namespace {

void BM_MpcLoop1000(benchmark::State& state) {
  const LpvModel model = testing::TwoMassLpv();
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
