#pragma once

/// @file
/// SIGINT and SIGTERM as an orderly stop: the handler only records the signal; long
/// work polls it at points where stopping loses nothing complete (between closed-loop
/// samples, evaluations, benchmark runs) and unwinds by throwing Interrupted, so every
/// temporary file and staging folder on the way is removed by its owner and no
/// half-written file replaces a good one. A second signal ends the process at once.
/// The flag lives here, below every module, so that core's long loops (design over a
/// grid, condensing over a horizon, reading a large file) poll it too; without a handler
/// installed (a library or Python caller) it is never set and polling costs one load.

#include <string>

namespace ampc {

/// Thrown by ThrowIfInterrupted once a signal arrived. Deliberately not a
/// std::exception: the `catch (const std::exception&)` that turns a failed design or run
/// into data must not swallow a user's request to stop.
class Interrupted {
 public:
  /// @param signal SIGINT or SIGTERM.
  /// @param resume how to continue the work, for the user (may be empty).
  explicit Interrupted(int signal, std::string resume = "")
      : signal_(signal), resume_(std::move(resume)) {}
  int signal() const { return signal_; }                 ///< The signal received.
  const std::string& resume() const { return resume_; }  ///< How to continue.
  /// The exit status of a process ended by it: 128 + signal (130, 143).
  int exit_status() const { return 128 + signal_; }
  /// "SIGINT" or "SIGTERM".
  std::string signal_name() const;

 private:
  int signal_;
  std::string resume_;
};

/// While alive, SIGINT and SIGTERM set the flag that InterruptSignal reads instead of
/// ending the process (a second one ends it with the default action); the previous
/// handlers are restored on destruction. Not nestable across threads: one per process,
/// held by the command that runs.
class InterruptHandler {
 public:
  InterruptHandler();
  ~InterruptHandler();
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;
};

/// The signal received since the handler was installed, 0 when none. Safe from any
/// thread, cheap enough to call every sample.
int InterruptSignal();

/// @throws Interrupted (with `resume`) when a signal arrived.
void ThrowIfInterrupted(const std::string& resume = "");

/// For tests: forgets a recorded signal.
void ClearInterrupt();

}  // namespace ampc
