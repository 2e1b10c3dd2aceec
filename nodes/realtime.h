#pragma once
/// Real-time scheduling for a node's loop thread: SCHED_FIFO at a priority, the least timer slack and
/// locked memory, so that absolute deadlines hold on a loaded machine. Needs root or CAP_SYS_NICE /
/// RLIMIT_RTPRIO; a node that cannot get it says so and runs on at normal priority.

#include <string>

namespace mimic::nodes {

/// Sets the calling thread's timer slack to 1 ns (PR_SET_TIMERSLACK), puts it under SCHED_FIFO at
/// `priority` (1-99; 0 leaves the thread alone) and locks the process's current and future pages in
/// memory. Returns "" on success, else what failed (the slack is set even when SCHED_FIFO is not
/// permitted).
std::string EnterRealtime(int priority);

/// A PM QoS request on /dev/cpu_dma_latency: while it lives, the kernel keeps every CPU out of idle
/// states that take longer than `max_us` to leave (0: CPUs poll when idle instead of halting). On a
/// virtual machine a halted vCPU is woken through the hypervisor, which put 100-250 us into each
/// cross-process hand-over of the pipeline on the project's 2-core VM; polling idle vCPUs removes
/// that. The cost: idle CPUs spin (full power, or the host's CPU time). The request ends when the
/// object is destroyed or the process exits, however it exits. Needs root (or write access to the
/// device); otherwise error() says why and nothing is requested.
class CpuLatencyRequest {
 public:
  /// `max_us` >= 0 requests; < 0 requests nothing (active() false, error() empty).
  explicit CpuLatencyRequest(int max_us);
  ~CpuLatencyRequest();
  CpuLatencyRequest(const CpuLatencyRequest&) = delete;
  CpuLatencyRequest& operator=(const CpuLatencyRequest&) = delete;

  bool active() const { return fd_ >= 0; }
  /// Why the request could not be made ("" when it was, or none was asked for).
  const std::string& error() const { return error_; }

 private:
  int fd_ = -1;
  std::string error_;
};

}  // namespace mimic::nodes
