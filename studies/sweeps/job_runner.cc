#include "ampc/studies/sweeps/job_runner.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <exception>
#include <iostream>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

#include "ampc/common/input_error.h"
#include "ampc/studies/engine/interrupt.h"

#ifndef AMPC_HAVE_MPI
#define AMPC_HAVE_MPI 0
#endif
#if AMPC_HAVE_MPI
#include <mpi.h>
#endif

namespace ampc {

void CheckThreadCount(int threads, const std::string& field) {
  if (threads < 1 || threads > kMaxThreads) {
    throw InputError("", field,
                     "is " + std::to_string(threads) + ": must be in 1.." +
                         std::to_string(kMaxThreads));
  }
}

void ForEachJob(std::size_t count, int threads,
                const std::function<void(std::size_t)>& run) {
  CheckThreadCount(threads, "threads");
  // TBB never runs more threads than its default concurrency (the cores this process
  // may use) and asked for more prints a "TBB Warning" on stderr, --quiet or not: the
  // arena asks for no more than it would get.
  tbb::task_arena arena(std::min(threads, tbb::info::default_concurrency()));
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, count, 1),
        [&](const tbb::blocked_range<std::size_t>& r) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) run(i);
        },
        tbb::simple_partitioner());
  });
}

namespace {

// Calls compute(k) for every k of `positions` on `threads` threads.
void ForEachOnThreads(int threads, const std::vector<std::size_t>& positions,
                      const std::function<void(std::size_t)>& compute) {
  ForEachJob(positions.size(), threads, [&](std::size_t i) { compute(positions[i]); });
}

class ThreadRunner final : public JobRunner {
 public:
  explicit ThreadRunner(int threads) : threads_(threads) {
    CheckThreadCount(threads, "threads");
  }

  std::vector<std::string> Run(
      const std::vector<std::size_t>& jobs,
      const std::function<std::string(std::size_t)>& run,
      const std::function<void(std::size_t, const std::string&)>& on_result) override {
    std::vector<std::string> out(jobs.size());
    std::vector<std::size_t> positions(jobs.size());
    for (std::size_t k = 0; k < jobs.size(); ++k) positions[k] = k;
    std::mutex mutex;
    ForEachOnThreads(threads_, positions, [&](std::size_t k) {
      out[k] = run(jobs[k]);
      if (on_result) {
        const std::lock_guard<std::mutex> lock(mutex);
        on_result(jobs[k], out[k]);
      }
    });
    return out;
  }

  std::string Broadcast(const std::string& text) override { return text; }
  bool root() const override { return true; }
  int processes() const override { return 1; }
  int threads() const override { return threads_; }
  [[noreturn]] void Abort(int status) override { std::exit(status); }

 private:
  int threads_;
};

#if AMPC_HAVE_MPI

constexpr int kTagResult = 1;

// A finished job's result waiting for the main thread (which alone calls MPI).
struct Finished {
  std::size_t position;
  std::string text;
};

class MpiRunner final : public JobRunner {
 public:
  explicit MpiRunner(int threads) : threads_(std::max(1, threads)) {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiRunner() override { MPI_Finalize(); }
  MpiRunner(const MpiRunner&) = delete;
  MpiRunner& operator=(const MpiRunner&) = delete;

  std::vector<std::string> Run(
      const std::vector<std::size_t>& jobs,
      const std::function<std::string(std::size_t)>& run,
      const std::function<void(std::size_t, const std::string&)>& on_result) override {
    std::vector<std::size_t> mine;  // round-robin: position k goes to rank k mod size
    for (std::size_t k = static_cast<std::size_t>(rank_); k < jobs.size();
         k += static_cast<std::size_t>(size_)) {
      mine.push_back(k);
    }
    std::mutex mutex;
    std::condition_variable ready;
    std::deque<Finished> queue;
    bool done = false;
    std::exception_ptr failure;
    std::thread worker([&] {
      try {
        ForEachOnThreads(threads_, mine, [&](std::size_t k) {
          std::string text = run(jobs[k]);
          const std::lock_guard<std::mutex> lock(mutex);
          queue.push_back({k, std::move(text)});
          ready.notify_one();
        });
      } catch (...) {
        const std::lock_guard<std::mutex> lock(mutex);
        failure = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      done = true;
      ready.notify_one();
    });

    std::vector<std::string> out(jobs.size());
    std::size_t remaining = jobs.size();
    const auto take = [&](std::size_t k, std::string text) {
      out[k] = std::move(text);
      if (on_result) on_result(jobs[k], out[k]);
      --remaining;
    };
    std::size_t local_left = mine.size();
    while (rank_ == 0 ? remaining > 0 : local_left > 0) {
      std::deque<Finished> batch;
      {
        std::unique_lock<std::mutex> lock(mutex);
        // Sleeps while nothing is ready (the root polls the others every 1 ms).
        ready.wait_for(lock, std::chrono::milliseconds(1),
                       [&] { return !queue.empty() || failure != nullptr; });
        if (failure) Fail(failure);
        batch.swap(queue);
        if (done && batch.empty() && local_left > 0 && rank_ != 0) {
          Fail(std::make_exception_ptr(std::runtime_error("a job was lost")));
        }
      }
      for (Finished& f : batch) {
        --local_left;
        if (rank_ == 0) {
          take(f.position, std::move(f.text));
        } else {
          Send(f);
        }
      }
      if (rank_ != 0) continue;
      for (int flag = 1; flag;) {  // every result that has arrived from the others
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &status);
        if (!flag) break;
        int bytes = 0;
        MPI_Get_count(&status, MPI_CHAR, &bytes);
        std::string buffer(static_cast<std::size_t>(bytes), '\0');
        MPI_Recv(buffer.data(), bytes, MPI_CHAR, status.MPI_SOURCE, kTagResult,
                 MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        std::uint64_t k = 0;
        std::memcpy(&k, buffer.data(), sizeof k);
        take(static_cast<std::size_t>(k), buffer.substr(sizeof k));
      }
    }
    worker.join();
    if (failure) Fail(failure);

    // Every process gets the results, in order (length-prefixed).
    std::string all;
    if (rank_ == 0) {
      for (const std::string& s : out) {
        const std::uint64_t n = s.size();
        all.append(reinterpret_cast<const char*>(&n), sizeof n);
        all += s;
      }
    }
    all = Broadcast(all);
    if (rank_ != 0) {
      std::size_t at = 0;
      for (std::string& s : out) {
        std::uint64_t n = 0;
        std::memcpy(&n, all.data() + at, sizeof n);
        at += sizeof n;
        s = all.substr(at, static_cast<std::size_t>(n));
        at += static_cast<std::size_t>(n);
      }
    }
    return out;
  }

  std::string Broadcast(const std::string& text) override {
    std::uint64_t n = text.size();
    MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    std::string out = rank_ == 0 ? text : std::string(static_cast<std::size_t>(n), '\0');
    for (std::uint64_t at = 0; at < n;) {  // in pieces below INT_MAX bytes
      const int piece = static_cast<int>(std::min<std::uint64_t>(n - at, 1u << 30));
      MPI_Bcast(out.data() + at, piece, MPI_CHAR, 0, MPI_COMM_WORLD);
      at += static_cast<std::uint64_t>(piece);
    }
    return out;
  }

  bool root() const override { return rank_ == 0; }
  int processes() const override { return size_; }
  int threads() const override { return threads_; }
  [[noreturn]] void Abort(int status) override {
    MPI_Abort(MPI_COMM_WORLD, status);
    std::exit(status);
  }

 private:
  void Send(const Finished& f) {
    const std::uint64_t k = f.position;
    std::string buffer(reinterpret_cast<const char*>(&k), sizeof k);
    buffer += f.text;
    MPI_Send(buffer.data(), static_cast<int>(buffer.size()), MPI_CHAR, 0, kTagResult,
             MPI_COMM_WORLD);
  }

  [[noreturn]] void Fail(const std::exception_ptr& e) {
    try {
      std::rethrow_exception(e);
    } catch (const Interrupted& x) {  // every rank got the signal: end them all alike
      if (rank_ == 0) {
        std::cerr << "ampc: interrupted by " << x.signal_name()
                  << ": what was finished is kept (a sweep: rerun with --resume)\n";
      }
      Abort(x.exit_status());
    } catch (const std::exception& x) {
      std::cerr << "ampc: error: rank " << rank_ << ": " << x.what() << "\n";
    } catch (...) {
      std::cerr << "ampc: error: rank " << rank_ << ": unknown failure\n";
    }
    Abort(1);
  }

  int threads_;
  int rank_ = 0;
  int size_ = 1;
};

#endif  // AMPC_HAVE_MPI

}  // namespace

std::unique_ptr<JobRunner> MakeThreadRunner(int threads) {
  return std::make_unique<ThreadRunner>(threads);
}

bool MpiAvailable() { return AMPC_HAVE_MPI != 0; }

bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "MPI_LOCALNRANKS"}) {
    if (const char* v = std::getenv(name); v != nullptr && std::atoi(v) > 1) return true;
  }
  return false;
}

std::unique_ptr<JobRunner> MakeMpiRunner(int threads) {
#if AMPC_HAVE_MPI
  return std::make_unique<MpiRunner>(threads);
#else
  (void)threads;
  throw InputError("--mpi", "",
                   "this ampc was built without MPI (install libopenmpi-dev and "
                   "openmpi-bin, then rebuild); run on threads with --threads");
#endif
}

}  // namespace ampc
