// The per-step path of the MPC builders does not allocate after set-up. This file
// interposes malloc, calloc and realloc for ampc_core_tests with counting versions that
// forward to glibc's __libc_* functions (operator new and Eigen's aligned_malloc both
// end in malloc); counting is armed only inside the measured scopes. Under
// AddressSanitizer, which owns malloc itself, the counting tests are skipped (stated).

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/core/mpc/mpc_condensed.h"
#include "ampc/core/mpc/mpc_controller.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/mpc/mpc_sparse.h"
#include "ampc/core/mpc/nmpc_rti.h"
#include "ampc/core/systems/discretize.h"
#include "ampc/core/systems/lpv_model.h"
#include "ampc/solvers/ipm/ipm_solver.h"
#include "support/mpc_test_util.h"
#include "support/nmpc_cart_pole.h"
#include "support/two_mass.h"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_armed{false};
}  // namespace

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kCanCount = false;
#else
constexpr bool kCanCount = true;
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* malloc(std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  return __libc_realloc(p, size);
}
}
#endif

namespace ampc {
namespace {

// Counts heap allocations (malloc, calloc, realloc) while alive.
class AllocationCounter {
 public:
  AllocationCounter() {
    g_allocations = 0;
    g_armed = true;
  }
  ~AllocationCounter() { g_armed = false; }
  long count() const { return g_allocations.load(); }
};

MpcProblem Problem() {
  MpcProblem pr;
  pr.nx = 5;
  pr.nu = 1;
  pr.ny = 1;
  pr.nv = 1;
  pr.prediction_horizon = 10;
  pr.control_horizon = 2;
  pr.output_weight = Eigen::MatrixXd::Ones(1, 1);
  pr.input_rate_weight = Eigen::MatrixXd::Constant(1, 1, 0.1);
  pr.u_min = Eigen::VectorXd::Constant(1, -15.0);
  pr.u_max = Eigen::VectorXd::Constant(1, 15.0);
  pr.du_min = Eigen::VectorXd::Constant(1, -1.0);
  pr.du_max = Eigen::VectorXd::Constant(1, 1.0);
  pr.y_min = Eigen::VectorXd::Constant(1, -0.5);
  pr.y_max = Eigen::VectorXd::Constant(1, 0.5);
  pr.y_min_soft = {true};
  pr.y_max_soft = {true};
  return pr;
}

TEST(MpcAllocation, BuilderUpdateShiftAndExtractDoNotAllocate) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  std::mt19937 rng(4);
  const MpcProblem pr = Problem();
  MpcStepData d;
  d.models = {testing::RandomStage(&rng, 5, 1, 1, 1)};
  d.x0 = testing::RandomMatrix(&rng, 5, 1);
  d.u_prev = Eigen::VectorXd::Zero(1);
  d.y_ref = Eigen::MatrixXd::Zero(1, 10);
  d.v = Eigen::MatrixXd::Zero(1, 11);
  MpcStepData d2 = d;
  d2.models = {testing::RandomStage(&rng, 5, 1, 1, 1)};
  d2.x0 *= 2.0;
  for (MpcFormulation f : testing::AllFormulations()) {
    std::unique_ptr<MpcQpBuilder> b = MakeMpcQpBuilder(f);
    b->Setup(pr, d);
    MpcPlan plan;
    Eigen::VectorXd z = Eigen::VectorXd::Ones(b->qp().n());
    Eigen::VectorXd y = Eigen::VectorXd::Ones(b->qp().m());
    Eigen::VectorXd zn(z.size()), yn(y.size());
    b->ExtractPlan(z, &plan);  // sizes the plan
    long count = 0;
    {
      AllocationCounter counter;
      for (int k = 0; k < 10; ++k) {
        b->Update(k % 2 == 0 ? d2 : d);  // model changes every step
        b->ShiftSolution(z, y, &zn, &yn);
        b->ExtractPlan(z, &plan);
      }
      count = counter.count();
    }
    EXPECT_EQ(count, 0) << to_string(f);
  }
}

// The whole adaptive step (LPV interpolation, Kalman correction, condensing, the QP
// matrices rewritten, warm start, solve, plan, prediction) with ρ moving every sample
// (so every step is a model change) and the bounds active part of the time.
TEST(MpcAllocation, AdaptiveStepWithModelChangeEverySampleDoesNotAllocate) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  // The plant of bench/mpc_bench.cc (support/two_mass.h): paper-size (Table 8).
  const LpvModel model = testing::TwoMassLpv();
  for (MpcFormulation f : testing::AllFormulations()) {
    AdaptiveMpcController mpc(model, testing::TwoMassMpcSettings("active_set", f, 0.1));
    const StateSpace plant = DiscretizeZoh(model.At(0.3), 0.01);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(4);
    Eigen::VectorXd y(1), w(2), x_next(4);
    Eigen::MatrixXd r(1, 1);
    int changes = 0, active = 0, solved = 0;
    long count = 0;
    const auto run = [&](int from, int to) {
      for (int k = from; k < to; ++k) {
        const double t = 0.01 * k;
        r(0, 0) = std::fmod(t, 4.0) < 2.0 ? 1.0 : -1.0;
        y.noalias() = plant.C * x;
        const MpcStepReport& rep = mpc.Step(y, 0.3 + 0.1 * std::sin(0.5 * t + 0.1), r);
        changes += rep.model_changed ? 1 : 0;
        solved += rep.status == QpStatus::kSolved ? 1 : 0;
        // A bound is active: a nonzero multiplier on a row that is not an equality.
        const QpProblem& qp = mpc.mpc().qp_solver().problem();
        const Eigen::VectorXd& mult = mpc.mpc().qp_solver().result().y;
        bool bound_active = false;
        for (int i = 0; i < qp.m(); ++i) {
          bound_active |= mult(i) != 0.0 && qp.l(i) != qp.u(i);
        }
        active += bound_active ? 1 : 0;
        w << rep.u(0), 0.5;
        x_next.noalias() = plant.A * x;
        x_next.noalias() += plant.B * w;
        x.swap(x_next);
      }
    };
    run(0, 5);  // set-up happens on the first step
    changes = active = solved = 0;
    {
      AllocationCounter counter;
      run(5, 405);
      count = counter.count();
    }
    EXPECT_EQ(count, 0) << to_string(f);
    EXPECT_EQ(changes, 400) << to_string(f) << ": ρ moves, so every step changes the QP";
    EXPECT_EQ(solved, 400) << to_string(f);
    EXPECT_GT(active, 10) << to_string(f) << ": bounds enter and leave the working set";
  }
  // The counter sees what allocates on this path: the exact discretization (a matrix
  // exponential per sample) is the option that does.
  AdaptiveMpcSettings exact =
      testing::TwoMassMpcSettings("active_set", MpcFormulation::kCondensed, 0.1);
  exact.discretization = LpvDiscretization::kExact;
  AdaptiveMpcController mpc(model, exact);
  const Eigen::VectorXd y = Eigen::VectorXd::Zero(1);
  const Eigen::MatrixXd r = Eigen::MatrixXd::Ones(1, 1);
  mpc.Step(y, 0.25, r);
  long count = 0;
  {
    AllocationCounter counter;
    mpc.Step(y, 0.35, r);
    count = counter.count();
  }
  EXPECT_GT(count, 0);
}

// ipm's Solve after Setup, on a QP with |f| ≈ 6e6 (the gap meets the relative tolerance
// long before eps_abs, so the best such iterate is kept as the fallback): no allocation,
// the first solve included (the fallback and the dense factor were once sized on first
// use).
TEST(MpcAllocation, IpmSolveDoesNotAllocateAfterSetup) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  constexpr int n = 6;
  QpProblem p;
  const Eigen::MatrixXd P =
      Eigen::MatrixXd::Identity(n, n) + 0.3 * Eigen::MatrixXd::Ones(n, n);
  p.P = Eigen::MatrixXd(1e6 * P);
  p.q.resize(n);
  for (int i = 0; i < n; ++i) p.q[i] = 1e6 * ((i % 3) - 1.0) * (1.0 + 0.37 * i);
  p.A = Eigen::MatrixXd(Eigen::MatrixXd::Identity(n, n));
  p.l = Eigen::VectorXd::Constant(n, -1.0);
  p.u = Eigen::VectorXd::Constant(n, 1.0);
  QpSettings s;
  s.eps_abs = 1e-6;
  const QpResult ref = MakeQpSolver("active_set")->Solve(p, s);
  ASSERT_EQ(ref.status, QpStatus::kSolved) << ref.message;
  const double reference = ref.objective;
  for (IpmEngine engine : {IpmEngine::kKkt, IpmEngine::kDense}) {
    s.ipm.engine = engine;
    IpmSolver ipm;
    ASSERT_EQ(ipm.Setup(p, s), QpStatus::kNotSolved);
    long count = 0;
    QpStatus status = QpStatus::kNotSolved;
    {
      AllocationCounter counter;
      status = ipm.Solve().status;
      count = counter.count();
    }
    ASSERT_EQ(status, QpStatus::kSolved) << ipm.result().message;
    EXPECT_NEAR(ipm.result().objective, reference, 1e-6 * std::abs(reference));
    EXPECT_EQ(count, 0) << "engine " << to_string(engine);
  }
}

// ipm's Riccati engine on the stage-wise builder's QP: Solve allocates nothing, neither
// after Setup nor after a values-only update of the matrices (the stage blocks and their
// arena are sized at Setup; StageValues rewrites them in place).
TEST(MpcAllocation, IpmRiccatiSolveDoesNotAllocateAfterSetupOrAnUpdate) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  std::mt19937 rng(7);
  const MpcProblem pr = Problem();
  MpcStepData d;
  d.models = {testing::RandomStage(&rng, 5, 1, 1, 1)};
  d.x0 = testing::RandomMatrix(&rng, 5, 1);
  d.u_prev = Eigen::VectorXd::Zero(1);
  d.y_ref = Eigen::MatrixXd::Constant(1, 10, 0.4);
  d.v = Eigen::MatrixXd::Zero(1, 11);
  MpcStepData d2 = d;
  d2.models = {testing::RandomStage(&rng, 5, 1, 1, 1)};
  d2.x0 *= -1.5;
  std::unique_ptr<MpcQpBuilder> b = MakeMpcQpBuilder(MpcFormulation::kStagewise);
  b->Setup(pr, d);
  QpSettings s;
  s.eps_abs = 1e-6;
  s.ipm.engine = IpmEngine::kRiccati;
  IpmSolver ipm;
  ASSERT_EQ(ipm.Setup(b->qp(), s), QpStatus::kNotSolved) << ipm.result().message;
  ASSERT_TRUE(ipm.uses_riccati());
  for (int step = 0; step < 2; ++step) {
    if (step == 1) {  // The next sample's model and state, values only.
      b->Update(d2);
      ipm.UpdateMatrices(b->qp().P, b->qp().A);
      ipm.UpdateVectors(b->qp().q, b->qp().l, b->qp().u);
      ASSERT_TRUE(ipm.uses_riccati());
    }
    long count = 0;
    QpStatus status = QpStatus::kNotSolved;
    {
      AllocationCounter counter;
      status = ipm.Solve().status;
      count = counter.count();
    }
    ASSERT_EQ(status, QpStatus::kSolved)
        << "step " << step << ": " << ipm.result().message;
    EXPECT_EQ(count, 0) << "step " << step;
    // The same QP through the sparse engine, set up afresh: the same optimum.
    QpSettings kkt = s;
    kkt.ipm.engine = IpmEngine::kKkt;
    const QpResult ref = IpmSolver().Solve(b->qp(), kkt);
    ASSERT_EQ(ref.status, QpStatus::kSolved) << ref.message;
    EXPECT_NEAR(ipm.result().objective, ref.objective,
                1e-6 * (1.0 + std::abs(ref.objective)))
        << "step " << step;
  }
}

// The real-time iteration's stage-wise QP (nmpc_rti.h) sample by sample, a new
// linearization point every sample (so the matrices change every time): the QP's values,
// the step back to Δw and the objective allocate nothing; nor do the backend's solve
// (active_set, ipm's Riccati engine) and active_set's values-only updates. ipm's
// UpdateMatrices allocates (in solvers/ipm): its count is printed, not held.
TEST(MpcAllocation, RtiStagewiseSampleDoesNotAllocate) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  const testing::NmpcCartPoleDynamics f(testing::NmpcCartPole{}, 0.05, 1);
  NmpcSettings settings = testing::NmpcCartPoleSettings(20);
  MultipleShootingNlp nlp(f, settings);
  const Eigen::VectorXd p = testing::NmpcCartPoleParams(0.1);
  const Eigen::VectorXd s0 = Eigen::Vector4d(0.0, 0.25, 0.0, 0.0);
  const Eigen::VectorXd ref = Eigen::Vector4d::Zero();
  const Eigen::VectorXd u_prev = Eigen::VectorXd::Constant(1, 0.5);
  nlp.SetData(s0, ref, u_prev, p);
  // Linearization points: the crude guess moved a little every sample.
  std::vector<Eigen::VectorXd> points;
  for (int k = 0; k < 8; ++k) {
    Eigen::VectorXd w = nlp.InitialGuess();
    for (int j = 4; j < w.size(); ++j) w(j) += 0.01 * std::sin(0.7 * j + k);
    for (int i = 0; i <= settings.horizon; ++i) w(nlp.SlackIndex(i)) = 0.0;
    points.push_back(w);
  }
  // active_set, ipm's Riccati engine, ipm's KKT engine.
  for (const int backend : {0, 1, 2}) {
    const bool riccati = backend == 1;
    SCOPED_TRACE(backend == 0 ? "active_set" : riccati ? "ipm riccati" : "ipm kkt");
    QpSettings qs = QpSettings::ForMpc();
    qs.ipm.engine = riccati ? IpmEngine::kRiccati : IpmEngine::kKkt;
    std::unique_ptr<QpSolver> solver = MakeQpSolver(backend == 0 ? "active_set" : "ipm");
    RtiStagewiseQp qp(nlp);
    qp.Update(points[0]);
    ASSERT_EQ(solver->Setup(qp.qp(), qs), QpStatus::kNotSolved)
        << solver->result().message;
    Eigen::VectorXd dw(nlp.num_variables()), lambda(nlp.num_constraints());
    double cost = 0.0;
    int solved = 0;
    // Allocations of the three parts of a sample: the QP's values, step and objective
    // (nmpc_rti.cc); the backend's values-only updates; its solve.
    long ours = 0, updates = 0, solves = 0;
    const auto counted = [](long* total, const auto& part) {
      AllocationCounter counter;
      part();
      *total += counter.count();
    };
    const auto sample = [&](const Eigen::VectorXd& w) {
      counted(&ours, [&] { qp.Update(w); });
      counted(&updates, [&] {
        solver->UpdateMatrices(qp.qp().P, qp.qp().A);
        solver->UpdateVectors(qp.qp().q, qp.qp().l, qp.qp().u);
      });
      counted(&solves, [&] { solver->Solve(); });
      const QpResult& r = solver->result();
      solved += r.status == QpStatus::kSolved ? 1 : 0;
      counted(&ours, [&] {
        qp.Step(r.x, &dw);
        qp.Multipliers(r.y, &lambda);
        dw += w;
        cost += qp.Objective(dw);
      });
    };
    sample(points[1]);  // the first solve after Setup sizes what the backend keeps
    solved = 0;
    ours = updates = solves = 0;
    for (std::size_t k = 2; k < points.size(); ++k) sample(points[k]);
    EXPECT_EQ(ours, 0);
    EXPECT_EQ(solves, 0);
    EXPECT_EQ(updates, 0);  // values-only updates of the same pattern, every backend
    EXPECT_EQ(solved, static_cast<int>(points.size()) - 2);
    EXPECT_TRUE(std::isfinite(cost));
    if (backend > 0) {
      EXPECT_EQ(dynamic_cast<const IpmSolver&>(*solver).uses_riccati(), riccati);
    }
  }
}

TEST(MpcAllocation, CounterSeesAllocations) {
  if (!kCanCount) GTEST_SKIP() << "malloc cannot be interposed under AddressSanitizer";
  // The counter works: operator new and an Eigen heap matrix are both counted.
  long count = 0;
  double sum = 0.0;
  {
    AllocationCounter counter;
    auto* v = new std::vector<double>(100, 1.0);
    Eigen::MatrixXd m = Eigen::MatrixXd::Ones(7, 9);
    sum = m.sum() + (*v)[3];
    delete v;
    count = counter.count();
  }
  EXPECT_EQ(sum, 64.0);
  EXPECT_GE(count, 3);
}

}  // namespace
}  // namespace ampc
