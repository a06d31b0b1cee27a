#pragma once

/// @file
/// The one place that spreads independent jobs over threads and MPI ranks. A study's
/// runs, a fair study's tunings and a study over seeds are indexed jobs on the threads
/// of one process (ForEachJob, RunJobs: results in memory, in index order). A sweep's
/// runs and an autotuning candidate's scenarios go through a JobRunner, on threads or on
/// MPI ranks each with its threads; there a job's result is text (a CSV row, a cost in
/// round-trip form), so it travels between processes unchanged. Either way the results
/// are the same whatever the thread or rank count.

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ampc/common/limits.h"  // kMaxThreads

namespace ampc {

/// Computes jobs where it was made to: one process with a pool of threads, or every rank
/// of an MPI job (static round-robin over the ranks, each rank's share on its threads,
/// the results gathered on rank 0, the root, and handed back to every rank).
class JobRunner {
 public:
  virtual ~JobRunner() = default;

  /// Computes run(i) for every i of `jobs` and returns the results in the order of
  /// `jobs`, on every process. `on_result`, when given, is called on the root only,
  /// one call at a time, as each result arrives (in no fixed order): for checkpoints.
  /// `run` is called from several threads at once and should not throw; if it does, the
  /// exception propagates (threads) or the MPI job is aborted.
  virtual std::vector<std::string> Run(
      const std::vector<std::size_t>& jobs,
      const std::function<std::string(std::size_t)>& run,
      const std::function<void(std::size_t, const std::string&)>& on_result = {}) = 0;

  /// `text` of the root, on every process.
  virtual std::string Broadcast(const std::string& text) = 0;

  /// Whether this process writes the outputs (rank 0; always for threads).
  virtual bool root() const = 0;
  /// Processes taking part (1 for threads).
  virtual int processes() const = 0;
  /// Threads per process.
  virtual int threads() const = 0;

  /// Ends the job on every process with `status` (MPI_Abort); exits for threads.
  [[noreturn]] virtual void Abort(int status) = 0;
};

/// Refuses a thread count outside 1 … kMaxThreads.
/// @throws InputError naming `field` (e.g. "--threads") and the allowed range.
void CheckThreadCount(int threads, const std::string& field);

/// Calls run(i) for every i in [0, count) on up to `threads` threads of this process, one
/// task per job (jobs are long, so the load balances), and returns when all are done.
/// Each call has its own thread pool, so it may be called from several threads at once
/// (and from Python with the GIL released). `run` is called from several threads at
/// once; if it throws, the jobs not yet started are skipped and the exception
/// propagates.
/// @throws InputError for a thread count outside 1 … kMaxThreads (CheckThreadCount).
void ForEachJob(std::size_t count, int threads,
                const std::function<void(std::size_t)>& run);

/// The results run(0), …, run(count − 1), computed as ForEachJob does, in index order
/// whatever the thread count.
template <typename Result>
std::vector<Result> RunJobs(std::size_t count, int threads,
                            const std::function<Result(std::size_t)>& run) {
  std::vector<std::optional<Result>> slots(count);
  ForEachJob(count, threads, [&](std::size_t i) { slots[i].emplace(run(i)); });
  std::vector<Result> results;
  results.reserve(count);
  for (std::optional<Result>& r : slots) results.push_back(std::move(*r));
  return results;
}

/// Jobs on up to `threads` threads of this process.
std::unique_ptr<JobRunner> MakeThreadRunner(int threads);

/// Whether this build can run on MPI ranks.
bool MpiAvailable();

/// Whether this process was started by an MPI launcher (mpirun, srun) among more than
/// one process.
bool LaunchedByMpi();

/// Jobs over the ranks of MPI_COMM_WORLD, `threads` threads each. Initializes MPI (one
/// runner per process; MPI is finalized when it is destroyed).
/// @throws InputError("--mpi", …) when this build has no MPI.
std::unique_ptr<JobRunner> MakeMpiRunner(int threads);

}  // namespace ampc
