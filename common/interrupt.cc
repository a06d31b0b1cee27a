#include "ampc/common/interrupt.h"

#include <atomic>
#include <csignal>

namespace ampc {
namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free);

struct sigaction g_old_int;
struct sigaction g_old_term;

extern "C" void OnSignal(int sig) {
  if (g_signal.exchange(sig) != 0) {
    // A second signal: the user insists; end now with the default action.
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
}

}  // namespace

std::string Interrupted::signal_name() const {
  if (signal_ == SIGINT) return "SIGINT";
  if (signal_ == SIGTERM) return "SIGTERM";
  return "signal " + std::to_string(signal_);
}

InterruptHandler::InterruptHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}

InterruptHandler::~InterruptHandler() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}

int InterruptSignal() { return g_signal.load(std::memory_order_relaxed); }

void ThrowIfInterrupted(const std::string& resume) {
  if (const int sig = InterruptSignal(); sig != 0) throw Interrupted(sig, resume);
}

void ClearInterrupt() { g_signal.store(0); }

}  // namespace ampc
