// The ipm backend's Newton-system engines on a mass-chain MPC QP (StageQp): 8 masses
// in a row joined by springs (n_x = 16: positions and velocities), forces on 4 of them
// (n_u = 4), box bounds on states and inputs, horizon N. One cold solve per benchmark
// iteration; the counter us_per_ipm_iteration is the solve time over the ipm iterations
// (setup excluded); allocations_per_solve counts heap allocations in Solve. Args: {N,
// engine} with engine 1 = kkt, 4 = riccati (IpmEngine).
//
// BM_IpmScalingFamily: the same counters on the first stage-wise QP of the scaling
// study's mass chain (MakeMassChainMpc: u_{k−1} in the state, output and Δu bounds),
// the family behind `ampc qp-bench --mpc-scaling`. Args: {nx, nu, p, engine}.
//
// BM_IpmScalingFamilySetup: Setup alone of the same QP, one per benchmark iteration on
// one solver (as an adaptive MPC sets up again when its model's pattern moves). Args:
// {nx, nu, p, engine}.
//
// BM_IpmRiccatiModes: set-up + cold solve on a fresh solver per benchmark iteration (as
// `ampc qp-bench --mpc-scaling` times it) of the same QP at nx = 16, Riccati engine, in
// the mode IpmSettings::mode (0 = robust, 1 = speed). Counters: ipm_iterations,
// objective. Args: {nu, p, mode}. Run with --benchmark_enable_random_interleaving=true
// and --benchmark_repetitions to compare the modes in one run on a shared machine.

#include <memory>
#include <stdexcept>
#include <string>

#include <benchmark/benchmark.h>

#include "alloc_counter_internal.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/solvers/ipm/ipm_solver.h"
#include "ampc/solvers/qp/stage_qp.h"
#include "ampc/studies/benchmarks/mpc_scaling.h"

namespace {

ampc::StageQp MassChain(int horizon) {
  constexpr int kMasses = 8;
  constexpr int nx = 2 * kMasses;
  constexpr int nu = 4;
  constexpr double dt = 0.2;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(kMasses, kMasses);  // Springs, walls at ends.
  for (int i = 0; i < kMasses; ++i) {
    K(i, i) = -2.0;
    if (i > 0) K(i, i - 1) = 1.0;
    if (i + 1 < kMasses) K(i, i + 1) = 1.0;
  }
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(nx, nx);
  Ac.topRightCorner(kMasses, kMasses).setIdentity();
  Ac.bottomLeftCorner(kMasses, kMasses) = K;
  Ac.bottomRightCorner(kMasses, kMasses) =
      -0.1 * Eigen::MatrixXd::Identity(kMasses, kMasses);
  Eigen::MatrixXd Bc = Eigen::MatrixXd::Zero(nx, nu);
  for (int j = 0; j < nu; ++j) Bc(kMasses + 2 * j, j) = 1.0;
  // Second-order Taylor discretization (accurate enough for a benchmark).
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nx, nx);
  const Eigen::MatrixXd A = I + dt * Ac + 0.5 * dt * dt * Ac * Ac;
  const Eigen::MatrixXd B = (dt * I + 0.5 * dt * dt * Ac) * Bc;
  ampc::StageQp qp;
  qp.stages.resize(horizon + 1);
  for (int k = 0; k <= horizon; ++k) {
    ampc::StageQpStage& s = qp.stages[k];
    const int m = k < horizon ? nu : 0;
    s.Q = Eigen::MatrixXd::Identity(nx, nx);
    s.S = Eigen::MatrixXd::Zero(m, nx);
    s.R = Eigen::MatrixXd::Identity(m, m);
    s.q = Eigen::VectorXd::Zero(nx);
    s.r = Eigen::VectorXd::Zero(m);
    if (k < horizon) {
      s.A = A;
      s.B = B;
      s.b = Eigen::VectorXd::Zero(nx);
      s.u_min = Eigen::VectorXd::Constant(m, -0.5);
      s.u_max = Eigen::VectorXd::Constant(m, 0.5);
    }
    s.x_min = Eigen::VectorXd::Constant(nx, -4.0);
    s.x_max = Eigen::VectorXd::Constant(nx, 4.0);
    s.x_min.tail(kMasses).setConstant(-2.0);  // Velocities.
    s.x_max.tail(kMasses).setConstant(2.0);
  }
  qp.x0 = Eigen::VectorXd::Zero(nx);
  for (int i = 0; i < kMasses; ++i) qp.x0[i] = i % 2 == 0 ? 0.5 : -0.5;
  return qp;
}

// Cold solves of p with the engine; the counters of the file comment.
void RunIpm(benchmark::State& state, const ampc::QpProblem& p, ampc::IpmEngine engine) {
  ampc::QpSettings s;
  s.ipm.engine = engine;
  s.warm_start = false;
  ampc::IpmSolver ipm;
  if (ipm.Setup(p, s) != ampc::QpStatus::kNotSolved) throw std::runtime_error("setup");
  if (ipm.uses_riccati() != (s.ipm.engine == ampc::IpmEngine::kRiccati))
    throw std::runtime_error("engine");
  double seconds = 0.0;
  long iterations = 0;
  const long allocations = ampc::bench::AllocationCount();
  for (auto _ : state) {
    const ampc::QpResult& r = ipm.Solve();
    if (r.status != ampc::QpStatus::kSolved)
      throw std::runtime_error(std::string(ampc::to_string(r.status)));
    seconds += r.solve_time_s;
    iterations += r.iterations;
  }
  state.counters["allocations_per_solve"] =
      static_cast<double>(ampc::bench::AllocationCount() - allocations) /
      static_cast<double>(state.iterations());
  state.counters["ipm_iterations"] =
      static_cast<double>(iterations) / static_cast<double>(state.iterations());
  state.counters["us_per_ipm_iteration"] =
      1e6 * seconds / static_cast<double>(iterations);
}

void BM_IpmMassChain(benchmark::State& state) {
  RunIpm(state, MassChain(static_cast<int>(state.range(0))).ToQpProblem(),
         static_cast<ampc::IpmEngine>(state.range(1)));
}
BENCHMARK(BM_IpmMassChain)
    ->ArgsProduct({{20, 50, 100, 200}, {1, 4}})
    ->Unit(benchmark::kMillisecond);

// The scaling study's first stage-wise QP at {nx, nu, p} = the state's first three
// arguments.
ampc::QpProblem ScalingFamilyQp(const benchmark::State& state) {
  const ampc::MassChainMpc mc = ampc::MakeMassChainMpc(static_cast<int>(state.range(0)),
                                                       static_cast<int>(state.range(1)),
                                                       static_cast<int>(state.range(2)));
  const std::unique_ptr<ampc::MpcQpBuilder> builder =
      ampc::MakeMpcQpBuilder(ampc::MpcFormulation::kStagewise);
  builder->Setup(mc.problem, mc.data);
  return builder->qp();
}

void BM_IpmScalingFamily(benchmark::State& state) {
  RunIpm(state, ScalingFamilyQp(state), static_cast<ampc::IpmEngine>(state.range(3)));
}
BENCHMARK(BM_IpmScalingFamily)
    ->ArgsProduct({{16, 32}, {1, 2, 4}, {20, 50, 100, 200}, {1, 4}})
    ->Unit(benchmark::kMillisecond);

void BM_IpmScalingFamilySetup(benchmark::State& state) {
  const ampc::QpProblem qp = ScalingFamilyQp(state);
  ampc::QpSettings s;
  s.ipm.engine = static_cast<ampc::IpmEngine>(state.range(3));
  ampc::IpmSolver ipm;
  for (auto _ : state) {
    if (ipm.Setup(qp, s) != ampc::QpStatus::kNotSolved) throw std::runtime_error("setup");
  }
  if (ipm.uses_riccati() != (s.ipm.engine == ampc::IpmEngine::kRiccati))
    throw std::runtime_error("engine");
}
BENCHMARK(BM_IpmScalingFamilySetup)
    ->ArgsProduct({{16, 32}, {1, 2, 4}, {50, 100, 200}, {1, 4}})
    ->Unit(benchmark::kMillisecond);

void BM_IpmRiccatiModes(benchmark::State& state) {
  const ampc::MassChainMpc mc = ampc::MakeMassChainMpc(
      16, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const std::unique_ptr<ampc::MpcQpBuilder> builder =
      ampc::MakeMpcQpBuilder(ampc::MpcFormulation::kStagewise);
  builder->Setup(mc.problem, mc.data);
  const ampc::QpProblem& qp = builder->qp();
  ampc::QpSettings s;
  s.ipm.engine = ampc::IpmEngine::kRiccati;
  s.ipm.mode = state.range(2) == 0 ? ampc::IpmMode::kRobust : ampc::IpmMode::kSpeed;
  s.warm_start = false;
  int iterations = 0;
  double objective = 0.0;
  for (auto _ : state) {
    ampc::IpmSolver ipm;
    const ampc::QpResult& r = ipm.Solve(qp, s);
    if (r.status != ampc::QpStatus::kSolved)
      throw std::runtime_error(std::string(ampc::to_string(r.status)));
    iterations = r.iterations;
    objective = r.objective;
  }
  state.counters["ipm_iterations"] = iterations;
  state.counters["objective"] = objective;
}
BENCHMARK(BM_IpmRiccatiModes)
    ->ArgsProduct({{1, 2, 4}, {50, 100, 200}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
