#include "nodes/stop_signal.h"

#include <atomic>
#include <csignal>
#include <unistd.h>

namespace mimic::nodes {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the signal handler needs lock-free atomics");

void OnSignal(int sig) {
  // second signal while stopping: the user insists, leave now
  if (g_stop.exchange(true)) _exit(128 + sig);
  g_signal.store(sig);
}

}  // namespace

void InstallStopHandler() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

bool StopRequested() { return g_stop.load(std::memory_order_relaxed); }
void RequestStop() { g_stop.store(true); }
void ClearStopRequest() {
  g_stop.store(false);
  g_signal.store(0);
}
int StopSignalNumber() { return g_signal.load(); }

}  // namespace mimic::nodes
