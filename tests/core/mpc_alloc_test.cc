// The per-step path of the MPC builders does not allocate after set-up. This file
// interposes malloc, calloc and realloc for ampc_core_tests with counting versions that
// forward to glibc's __libc_* functions (operator new and Eigen's aligned_malloc both
// end in malloc); counting is armed only inside the measured scopes. Under
// AddressSanitizer, which owns malloc itself, the counting tests are skipped (stated).

#include <atomic>
#include <cstdlib>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/core/mpc/mpc_condensed.h"
#include "ampc/core/mpc/mpc_problem.h"
#include "ampc/core/mpc/mpc_sparse.h"
#include "mpc_test_util.h"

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
  for (MpcFormulation f : {MpcFormulation::kCondensed, MpcFormulation::kSparse}) {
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
