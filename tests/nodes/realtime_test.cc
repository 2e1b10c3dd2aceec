// Real-time set-up of the nodes: SCHED_FIFO with the least timer slack, and the PM QoS request that
// keeps idle CPUs from halting. Needs root (or the capabilities) for the parts that change the
// system; those parts skip with a message otherwise.
#include "nodes/realtime.h"

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

TEST(Realtime, PriorityZeroLeavesTheThreadAlone) {
  std::thread t([] {
    EXPECT_EQ(EnterRealtime(0), "");
    EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);
  });
  t.join();
  EXPECT_NE(EnterRealtime(100), "");  // above 99: refused, said why
}

TEST(Realtime, FifoAndTimerSlackOnTheCallingThreadOnly) {
  std::thread t([] {
    const std::string failed = EnterRealtime(10);
    // 1 ns as set, or 0 where the kernel gives SCHED_FIFO threads no slack at all (not the default 50 us)
    EXPECT_LE(prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0), 1) << "the slack is set even without SCHED_FIFO";
    if (!failed.empty()) GTEST_SKIP() << "SCHED_FIFO not permitted here: " << failed;
    int policy = 0;
    sched_param p{};
    ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy, &p), 0);
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(p.sched_priority, 10);
  });
  t.join();
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER) << "the test's main thread is not changed";
}

// The kernel's current limit: the smallest of all requests (in microseconds, binary).
int32_t CurrentCpuLatencyLimit() {
  const int fd = open("/dev/cpu_dma_latency", O_RDONLY);
  if (fd < 0) return -1;
  int32_t value = -1;
  if (read(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) value = -1;
  close(fd);
  return value;
}

TEST(Realtime, CpuLatencyRequestHoldsWhileItLives) {
  {
    const CpuLatencyRequest none(-1);
    EXPECT_FALSE(none.active());
    EXPECT_EQ(none.error(), "");
  }
  const CpuLatencyRequest request(0);
  if (!request.active()) GTEST_SKIP() << "no PM QoS request possible here: " << request.error();
  EXPECT_EQ(request.error(), "");
  EXPECT_EQ(CurrentCpuLatencyLimit(), 0) << "the kernel's limit while the request lives";
}

}  // namespace
}  // namespace mimic::nodes
