// Per-step time of the generic controllers (studies/controllers/generic_*.cc) on the
// built-in cart-pole at 50 Hz: one benchmark iteration is one controller sample
// (SystemController::Step) on a measurement of the closed loop, whose plant is advanced
// by one RK4 sample outside the timing. GenericAmpcStep: the `ampc` row scheduled on
// the payload (LPV of 3 linearizations, interpolated at a payload that moves every
// sample, so the QP matrices are rewritten every step), active_set backend, condensed
// formulation, p 40, m 10. GenericLqgStep: the `lqg` row (Kalman correction, the
// steady-state target, the gain, the prediction).
//
// Run: build/release/bench/bench_generic --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true   (quote the _median rows)

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ampc/models/plants/plant.h"
#include "ampc/models/plants/plant_simulation.h"
#include "ampc/studies/controllers/registry.h"

namespace ampc {
namespace {

SystemContext CartPoleContext() {
  SystemContext c;
  c.plant = GetPlant("cart_pole", "", "plant");
  c.parameters = c.plant->DefaultParameters();
  c.ts = 0.02;
  for (const PlantParameterSpec& s : c.plant->parameters()) {
    if (s.steps) c.scheduling_names.push_back(s.name);
  }
  std::tie(c.x_eq, c.u_eq) = c.plant->Equilibrium(c.parameters);
  return c;
}

void BM_GenericStep(benchmark::State& state, const std::string& name) {
  const SystemContext c = CartPoleContext();
  ControllerSettings s = DefaultSettings(name);
  if (name == "ampc") {
    s.SetText("backend", "active_set");
    s.SetText("formulation", "condensed");
  }
  std::unique_ptr<SystemController> controller = s.BuildSystem(c);
  const Plant& plant = *c.plant;
  const int payload = plant.ParameterIndex("payload");
  Eigen::VectorXd x = c.x_eq;
  x(plant.StateIndex("theta")) = 0.05;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(plant.ny());
  Eigen::VectorXd p = c.parameters;
  Eigen::VectorXd sched =
      Eigen::VectorXd::Zero(static_cast<Eigen::Index>(c.scheduling_names.size()));
  long k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    // The payload sways within [0, 0.1] kg; the reference steps every 2 s.
    p(payload) = 0.05 + 0.05 * std::sin(0.1 * static_cast<double>(k));
    for (Eigen::Index i = 0; i < sched.size(); ++i) {
      sched(i) = p(plant.ParameterIndex(c.scheduling_names[static_cast<std::size_t>(i)]));
    }
    r(plant.OutputIndex("x")) = (k / 100) % 2 == 0 ? 0.0 : 0.3;
    const Eigen::VectorXd y = plant.Outputs(x, p);
    state.ResumeTiming();
    const SystemControlOutput& out =
        controller->Step(0.02 * static_cast<double>(k), y, r, sched);
    state.PauseTiming();
    x = StepPlantRk4(plant, x, out.u, p, c.ts, 4);
    if (!plant.Failure(x, p).empty() || !x.allFinite()) {
      controller->Reset();
      x = c.x_eq;
    }
    ++k;
    state.ResumeTiming();
  }
}

BENCHMARK_CAPTURE(BM_GenericStep, GenericAmpcStep, std::string("ampc"))
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_GenericStep, GenericLqgStep, std::string("lqg"))
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace ampc
