#include "nodes/realtime.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

namespace mimic::nodes {

std::string EnterRealtime(int priority) {
  if (priority <= 0) return "";
  if (priority > 99) return "real-time priority " + std::to_string(priority) + " is above 99";
  // timers of this thread fire at their expiry, not up to 50 us later (the normal scheduler's
  // default slack; SCHED_FIFO threads have none): this holds even if SCHED_FIFO is refused
  if (prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL) != 0) return std::string("PR_SET_TIMERSLACK: ") + std::strerror(errno);
  sched_param param{};
  param.sched_priority = priority;
  if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param); rc != 0) {
    return std::string("SCHED_FIFO ") + std::to_string(priority) + ": " + std::strerror(rc);
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return std::string("mlockall: ") + std::strerror(errno);
  return "";
}

CpuLatencyRequest::CpuLatencyRequest(int max_us) {
  if (max_us < 0) return;
  constexpr const char* kDevice = "/dev/cpu_dma_latency";
  const int fd = open(kDevice, O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    error_ = std::string(kDevice) + ": " + std::strerror(errno);
    return;
  }
  // the device takes the limit as a binary 32-bit integer, in microseconds
  const int32_t value = max_us;
  if (write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    error_ = std::string(kDevice) + ": " + std::strerror(errno);
    close(fd);
    return;
  }
  fd_ = fd;
}

CpuLatencyRequest::~CpuLatencyRequest() {
  if (fd_ >= 0) close(fd_);
}

}  // namespace mimic::nodes
