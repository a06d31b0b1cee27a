#include "ampc/studies/sweeps/job_runner.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "ampc/common/input_error.h"

namespace ampc {
namespace {

// A thread count outside 1 … kMaxThreads is bad input, refused before any thread starts
// (a million threads used to crash the thread library).
TEST(JobRunnerTest, ThreadCountsOutsideTheirRangeAreRefused) {
  for (const int threads : {0, -1, -5, kMaxThreads + 1, 1000000}) {
    int calls = 0;
    EXPECT_THROW(ForEachJob(3, threads, [&](std::size_t) { ++calls; }), InputError)
        << threads;
    EXPECT_EQ(calls, 0) << threads;
    EXPECT_THROW(MakeThreadRunner(threads), InputError) << threads;
    EXPECT_THROW(CheckThreadCount(threads, "--threads"), InputError) << threads;
  }
  try {
    CheckThreadCount(1000000, "--threads");
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--threads");
    EXPECT_NE(std::string(e.what()).find("1..256"), std::string::npos) << e.what();
  }
  for (const int threads : {1, 2, kMaxThreads}) {
    EXPECT_NO_THROW(CheckThreadCount(threads, "--threads"));
    EXPECT_EQ(RunJobs<int>(2, threads, [](std::size_t i) { return int(i); }).size(), 2u);
  }
}

TEST(JobRunnerTest, RunJobsReturnsTheResultsInIndexOrder) {
  // Later jobs finish first: the order of the results is the index order regardless.
  const auto job = [](std::size_t i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2 * (8 - i)));
    return std::to_string(i * i);
  };
  for (const int threads : {1, 4}) {
    const std::vector<std::string> r = RunJobs<std::string>(8, threads, job);
    ASSERT_EQ(r.size(), 8u);
    for (std::size_t i = 0; i < r.size(); ++i) EXPECT_EQ(r[i], std::to_string(i * i));
  }
  EXPECT_TRUE(RunJobs<int>(0, 2, [](std::size_t) { return 1; }).empty());
}

TEST(JobRunnerTest, ForEachJobRunsEveryIndexOnceOnSeveralThreads) {
  std::vector<std::atomic<int>> calls(50);
  std::atomic<int> running{0}, most{0};
  ForEachJob(calls.size(), 3, [&](std::size_t i) {
    const int now = ++running;
    for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ++calls[i];
    --running;
  });
  for (const std::atomic<int>& c : calls) EXPECT_EQ(c.load(), 1);
  EXPECT_LE(most.load(), 3);
}

TEST(JobRunnerTest, AJobThatThrowsPropagates) {
  EXPECT_THROW(ForEachJob(10, 2,
                          [](std::size_t i) {
                            if (i == 3) throw std::runtime_error("job 3");
                          }),
               std::runtime_error);
}

}  // namespace
}  // namespace ampc
