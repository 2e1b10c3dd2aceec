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

}  // namespace mimic::nodes
