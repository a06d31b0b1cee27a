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
// Run: build/release/bench/bench_mpc --benchmark_repetitions=10
//        --benchmark_report_aggregates_only=true   (quote the _median rows)

#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/core/systems/state_space.h"

namespace ampc {
namespace {

StateSpace TwoMass(double m1) {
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

void BM_AmpcStep(benchmark::State& state, const std::string& backend,
                 MpcFormulation formulation, bool lpv) {
  bool available = false;
  for (const QpSolverInfo& info : ListQpSolvers()) {
    available |= info.id == backend && info.available;
  }
  if (!available) {
    state.SkipWithError(("backend " + backend + " not available in this build").c_str());
    return;
  }
  std::vector<LpvPoint> points;
  for (double rho : {0.2, 0.3, 0.4}) points.push_back({rho, TwoMass(rho), {}, {}});
  const LpvModel model("rho", points);
  AdaptiveMpcSettings s = AdaptiveMpcSettings::PaperTable8();
  s.solver.backend = backend;
  s.solver.formulation = formulation;
  s.mpc.u_min = Eigen::VectorXd::Constant(1, -15.0);
  s.mpc.u_max = Eigen::VectorXd::Constant(1, 15.0);
  s.mpc.du_min = Eigen::VectorXd::Constant(1, -2.0);
  s.mpc.du_max = Eigen::VectorXd::Constant(1, 2.0);
  s.mpc.y_min = Eigen::VectorXd::Constant(1, -1.05);
  s.mpc.y_max = Eigen::VectorXd::Constant(1, 1.05);
  s.mpc.y_min_soft = {true};
  s.mpc.y_max_soft = {true};
  s.measurement_noise = Eigen::MatrixXd::Constant(1, 1, 1e-4);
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

void Register() {
  for (const char* backend : {"active_set", "admm", "ipopt"}) {
    for (MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse}) {
      for (bool lpv : {true, false}) {
        const std::string name = std::string("AmpcStep/") + backend + "/" +
                                 std::string(to_string(f)) + (lpv ? "/lpv" : "/lti");
        benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& st) {
          BM_AmpcStep(st, backend, f, lpv);
        })->Unit(benchmark::kMicrosecond);
      }
    }
  }
}

const bool kRegistered = (Register(), true);

}  // namespace
}  // namespace ampc
