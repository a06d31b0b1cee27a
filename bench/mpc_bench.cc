// Per-step time of the paper-size adaptive MPC (Table 8: Ts 0.01 s, p 10, m 2, 4 plant
// states + 1 disturbance state, 1 manipulated input, 1 measured output) through each
// QP backend and formulation. One benchmark iteration is one closed-loop sample:
// LPV interpolation at ρ(k), Kalman correction, QP update + warm start + solve,
// Kalman prediction (and the plant's 4×4 update, negligible beside it).
//
// The plant is a synthetic LPV two-mass spring–damper whose first mass is ρ ∈ [0.2, 0.4]
// kg (the toolkit's core knows no robot); ρ moves every sample in the "lpv" cases (the
// QP matrices are rewritten every step) and is constant in the "lti" cases (vectors
// only). Bounds on u, Δu and soft bounds on y are active part of the time.
//
// AmpcStepSplit: the same step made of its parts, called one by one exactly as
// AdaptiveMpcController::Step calls them, each timed (steady_clock, ~25 ns per reading:
// the sum is a little above AmpcStep): LPV interpolation of the discrete models, Kalman
// correction + prediction, condensing/update of the QP (builder), the QP update at the
// seam (matrices when the model changed, vectors, warm start), the QP solve
// (QpResult::solve_time_s, what the study traces report as qp_time_us) and the expansion
// of the solution into the plan. The counters are µs per step.
// AmpcDiscretization: the model at ρ(k) made by interpolating the grid's discrete models
// (the default) or by ZOH-discretizing the interpolated continuous model (the exact
// path). LqgStep: one step of the LQG loop on the same 4-state plant, for scale.
//
// Run: build/release/bench/bench_mpc --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true   (quote the _median rows)

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ampc/core/loops/lqg_loop.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"
#include "ampc/solvers/active_set/active_set_solver.h"
#include "support/two_mass.h"

namespace ampc {
namespace {

bool Available(benchmark::State& state, const std::string& backend) {
  bool available = false;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    available |= info.id == backend && info.available;
  }
  if (!available) {
    state.SkipWithError(("backend " + backend + " not available in this build").c_str());
  }
  return available;
}

void BM_AmpcStep(benchmark::State& state, const std::string& backend,
                 MpcFormulation formulation, bool lpv) {
  if (!Available(state, backend)) return;
  const LpvModel model = testing::TwoMassLpv();
  const AdaptiveMpcSettings s = testing::TwoMassMpcSettings(backend, formulation, 2.0);
  AdaptiveMpcController mpc(model, s);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
  Eigen::VectorXd y(1), w(2);
  Eigen::MatrixXd r(1, 1);
  StateSpace plant = DiscretizeZoh(model.At(0.3), s.ts);
  long k = 0;
  double iterations = 0.0, fallbacks = 0.0, qp_time = 0.0;
  for (auto _ : state) {
    const double t = 0.01 * static_cast<double>(k);
    const double rho = lpv ? 0.3 + 0.1 * std::sin(0.5 * t) : 0.3;
    r(0, 0) = std::fmod(t, 4.0) < 2.0 ? 1.0 : -1.0;
    y.noalias() = plant.C * x;
    const MpcStepReport& rep = mpc.Step(y, rho, r);
    w << rep.u(0), 0.5;
    x = plant.A * x + plant.B * w;
    iterations += rep.iterations;
    qp_time += rep.solve_time_s;
    fallbacks += rep.fallback != MpcFallback::kNone;
    ++k;
  }
  state.counters["qp_iterations"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["qp_solve_us"] =
      benchmark::Counter(1e6 * qp_time, benchmark::Counter::kAvgIterations);
  state.counters["fallbacks"] = fallbacks;
}

double Since(std::chrono::steady_clock::time_point* t) {
  const auto now = std::chrono::steady_clock::now();
  const double d = std::chrono::duration<double>(now - *t).count();
  *t = now;
  return d;
}

// The parts of AdaptiveMpcController::Step (mpc_controller.cc) and MpcSolver::Solve,
// called in the same order on the same objects' public interfaces.
void BM_AmpcStepSplit(benchmark::State& state, const std::string& backend,
                      MpcFormulation formulation, bool lpv) {
  if (!Available(state, backend)) return;
  const LpvModel model = testing::TwoMassLpv();
  const AdaptiveMpcSettings s = testing::TwoMassMpcSettings(backend, formulation, 2.0);
  const AdaptiveMpcController reference(model,
                                        s);  // its augmented model, filter, problem
  const LpvModel& augmented = reference.augmented_model();
  TimeVaryingKalmanFilter filter = reference.filter();
  const MpcProblem& problem = reference.mpc().problem();
  std::unique_ptr<MpcQpBuilder> builder = MakeMpcQpBuilder(formulation);
  std::unique_ptr<QpSolver> solver = MakeQpSolver(backend);
  StateSpace m = augmented.points().front().model;
  MpcStepData data;
  data.models.resize(1);
  data.models[0].A = m.A;
  data.models[0].Bu = m.B;
  data.models[0].Bv.resize(m.nx(), 0);
  data.models[0].C = m.C;
  data.models[0].Dv.resize(m.ny(), 0);
  data.x0 = Eigen::VectorXd::Zero(m.nx());
  data.u_prev = Eigen::VectorXd::Zero(1);
  data.y_ref = Eigen::MatrixXd::Zero(1, 1);
  builder->Setup(problem, data);
  solver->Setup(builder->qp(), s.solver.qp);
  MpcPlan plan;
  Eigen::VectorXd z_prev = Eigen::VectorXd::Zero(builder->qp().n());
  Eigen::VectorXd y_prev = Eigen::VectorXd::Zero(builder->qp().m());
  Eigen::VectorXd z_warm = z_prev, y_warm = y_prev;
  bool warm = false;
  builder->ExtractPlan(z_prev, &plan);

  Eigen::VectorXd x = Eigen::VectorXd::Zero(4), x_next(4);
  Eigen::VectorXd y(1), w(2), u = Eigen::VectorXd::Zero(1);
  const StateSpace plant = DiscretizeZoh(model.At(0.3), s.ts);
  double t_interp = 0, t_kalman = 0, t_condense = 0, t_update = 0, t_solve = 0,
         t_expand = 0, t_qp_solve_seam = 0, outer = 0;
  const auto* active_set = dynamic_cast<const ActiveSetSolver*>(solver.get());
  long k = 0;
  for (auto _ : state) {
    const double t = 0.01 * static_cast<double>(k);
    const double rho = lpv ? 0.3 + 0.1 * std::sin(0.5 * t) : 0.3;
    data.y_ref(0, 0) = std::fmod(t, 4.0) < 2.0 ? 1.0 : -1.0;
    y.noalias() = plant.C * x;
    auto clock = std::chrono::steady_clock::now();
    const auto start = clock;
    augmented.AtInto(rho, &m);
    t_interp += Since(&clock);
    const Eigen::VectorXd& x_hat = filter.Correct(m, y);
    t_kalman += Since(&clock);
    data.models[0].A = m.A;
    data.models[0].Bu = m.B;
    data.models[0].C = m.C;
    data.x0 = x_hat;
    data.u_prev = u;
    const bool changed = builder->Update(data);
    t_condense += Since(&clock);
    const QpProblem& qp = builder->qp();
    if (changed) solver->UpdateMatrices(qp.P, qp.A);
    solver->UpdateVectors(qp.q, qp.l, qp.u);
    if (warm) {
      builder->ShiftSolution(z_prev, y_prev, &z_warm, &y_warm);
      solver->WarmStart(z_warm, y_warm);
    }
    t_update += Since(&clock);
    const QpResult& res = solver->Solve();
    t_solve += Since(&clock);
    t_qp_solve_seam += res.solve_time_s;
    if (active_set != nullptr) outer += active_set->proximal_iterations();
    if (res.status == QpStatus::kSolved || res.status == QpStatus::kSolvedInaccurate) {
      builder->ExtractPlan(res.x, &plan);
      z_prev = res.x;
      y_prev = res.y;
      warm = true;
      u = plan.u.col(0);
    }
    t_expand += Since(&clock);
    filter.Predict(m, u);
    t_kalman += Since(&clock);
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    w << u(0), 0.5;
    x_next.noalias() = plant.A * x;
    x_next.noalias() += plant.B * w;
    x.swap(x_next);
    ++k;
  }
  const auto us = [](double v) {
    return benchmark::Counter(1e6 * v, benchmark::Counter::kAvgIterations);
  };
  state.counters["interpolate_us"] = us(t_interp);
  state.counters["kalman_us"] = us(t_kalman);
  state.counters["condense_us"] = us(t_condense);
  state.counters["qp_update_us"] = us(t_update);
  state.counters["qp_solve_us"] = us(t_solve);
  state.counters["qp_solve_seam_us"] = us(t_qp_solve_seam);
  state.counters["expand_us"] = us(t_expand);
  if (active_set != nullptr) {
    state.counters["proximal_iterations"] =
        benchmark::Counter(outer, benchmark::Counter::kAvgIterations);
  }
}

// The discrete model at ρ(k): the grid's discrete models interpolated (default), or the
// interpolated continuous model discretized (ZOH, matrix exponential) and augmented with
// the disturbance state (LpvDiscretization::kExact).
void BM_AmpcDiscretization(benchmark::State& state, bool exact) {
  const LpvModel model = testing::TwoMassLpv();
  const AdaptiveMpcController reference(
      model, testing::TwoMassMpcSettings("active_set", MpcFormulation::kCondensed, 2.0));
  const LpvModel& augmented = reference.augmented_model();
  StateSpace continuous = model.points().front().model;
  StateSpace m = augmented.points().front().model;
  long k = 0;
  for (auto _ : state) {
    const double rho = 0.3 + 0.1 * std::sin(0.005 * static_cast<double>(k++));
    if (exact) {
      model.AtInto(rho, &continuous);
      m = AugmentInputDisturbance(DiscretizeZoh(continuous, 0.01), {1}).model;
    } else {
      augmented.AtInto(rho, &m);
    }
    benchmark::DoNotOptimize(m.A.data());
  }
}

// One step of the LQG loop (Kalman filter, LQR with integral action) on the same plant
// (input 0, output the measured position), for scale.
void BM_LqgStep(benchmark::State& state) {
  const StateSpace full = testing::TwoMass(0.3);
  const StateSpace plant = MakeStateSpace(full.A, full.B.col(0), full.C);
  LqgLoopSettings settings;
  settings.q = Eigen::VectorXd::Constant(1, 1.0);
  settings.qi = 0.1;
  LqgLoop lqg(plant, 0.01, settings);
  const StateSpace discrete = DiscretizeZoh(plant, 0.01);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4), x_next(4), u(1);
  long k = 0;
  for (auto _ : state) {
    const double r = std::fmod(0.01 * static_cast<double>(k++), 4.0) < 2.0 ? 1.0 : -1.0;
    u(0) = lqg.Step(r, (discrete.C * x)(0));
    x_next.noalias() = discrete.A * x;
    x_next.noalias() += discrete.B * u;
    x.swap(x_next);
  }
}

void Register() {
  for (const char* backend : {"active_set", "admm", "ipm", "ipopt"}) {
    for (MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse}) {
      for (bool lpv : {true, false}) {
        const std::string name = std::string("AmpcStep/") + backend + "/" +
                                 std::string(to_string(f)) + (lpv ? "/lpv" : "/lti");
        benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& st) {
          BM_AmpcStep(st, backend, f, lpv);
        })->Unit(benchmark::kMicrosecond);
        const std::string split = std::string("AmpcStepSplit/") + backend + "/" +
                                  std::string(to_string(f)) + (lpv ? "/lpv" : "/lti");
        benchmark::RegisterBenchmark(
            split.c_str(),
            [=](benchmark::State& st) { BM_AmpcStepSplit(st, backend, f, lpv); })
            ->UseManualTime()
            ->Unit(benchmark::kMicrosecond);
      }
    }
  }
}

BENCHMARK_CAPTURE(BM_AmpcDiscretization, interpolate, false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_AmpcDiscretization, exact, true)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LqgStep)->Unit(benchmark::kMicrosecond);

const bool kRegistered = (Register(), true);

}  // namespace
}  // namespace ampc
