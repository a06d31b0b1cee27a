// Costs of the plant: one right-hand-side evaluation per fidelity, one simulated second
// of the full model at 1 ms RK4 (real time is 1 s: the ratio is the speed-up), and the
// upright linearization.

#include <cmath>

#include <benchmark/benchmark.h>

#include "ampc/models/plant_simulator.h"
#include "ampc/models/robot_linearization.h"
#include "ampc/models/robot_models.h"

namespace {

using ampc::ModelVector;

ampc::JointState Initial() {
  ampc::JointState j;
  j.q = Eigen::VectorXd::Zero(5);
  j.qd = Eigen::VectorXd::Zero(5);
  j.q << 0.0, -0.17453292519943295, 0.17453292519943295, 0.17453292519943295,
      0.17453292519943295;
  j.qd << 0.1, 0.2, -0.3, 0.1, 0.05;
  return j;
}

template <typename Model>
void BM_Rhs(benchmark::State& state) {
  const ampc::PlantParameters p;
  ModelVector<double> x = Model::FromJoints(Initial(), p);
  double u = 1.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    benchmark::DoNotOptimize(u);
    ModelVector<double> f = Model::template Derivative<double>(0.0, x, u, p);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_Rhs<ampc::FullModel>)->Name("BM_FullRhs");
BENCHMARK(BM_Rhs<ampc::RigidModel>)->Name("BM_RigidRhs");
BENCHMARK(BM_Rhs<ampc::PendulumModel>)->Name("BM_PendulumRhs");

// One simulated second: 100 control samples of 10 RK4 steps each, through the
// PlantSimulator (saturation, event splitting and fall check included).
void BM_SimulatedSecond(benchmark::State& state) {
  const ampc::PlantParameters p;
  ampc::SimulatorSettings s;
  s.plant = static_cast<ampc::PlantFidelity>(state.range(0));
  s.integrator = static_cast<ampc::IntegratorKind>(state.range(1));
  for (auto _ : state) {
    ampc::JointState j = Initial();
    j.q(1) = 1e-3 - ampc::LockedArmBody(p).offset;  // Near upright: no fall within 1 s.
    j.qd.setZero();
    ampc::PlantSimulator sim(p, s, j);
    for (int k = 0; k < 100; ++k) sim.Step(0.5 * std::sin(0.1 * k));
    if (sim.fallen()) state.SkipWithError("fell: not a full simulated second");
    benchmark::DoNotOptimize(sim.state());
  }
  state.counters["x_real_time"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_SimulatedSecond)
    ->ArgNames({"plant", "integrator"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Unit(benchmark::kMillisecond);

void BM_LinearizeFull(benchmark::State& state) {
  const ampc::PlantParameters p;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ampc::LinearizeUpright(ampc::PlantFidelity::kFull, p));
  }
}
BENCHMARK(BM_LinearizeFull)->Unit(benchmark::kMicrosecond);

}  // namespace
