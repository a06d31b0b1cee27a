#include <benchmark/benchmark.h>

#include "ampc/core/systems/lpv_model.h"

namespace {

// Cost of one per-step LPV evaluation of a 4-state model, as the adaptive MPC does.
void BM_LpvAtInto(benchmark::State& state) {
  std::vector<ampc::LpvPoint> points;
  for (int i = 0; i < 3; ++i) {
    points.push_back({0.2 + 0.1 * i,
                      ampc::MakeStateSpace(Eigen::MatrixXd::Random(4, 4),
                                           Eigen::MatrixXd::Random(4, 2),
                                           Eigen::MatrixXd::Random(1, 4), {}, 0.01),
                      {},
                      {}});
  }
  const ampc::LpvModel lpv("rho", points);
  ampc::StateSpace out = lpv.At(0.2);
  double rho = 0.2;
  for (auto _ : state) {
    lpv.AtInto(rho, &out);
    benchmark::DoNotOptimize(out.A.data());
    rho = rho > 0.39 ? 0.2 : rho + 0.001;
  }
}
BENCHMARK(BM_LpvAtInto);

}  // namespace
