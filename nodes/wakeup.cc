#include "nodes/wakeup.h"

#include <cerrno>
#include <ctime>

#include "nodes/clock.h"

namespace mimic::nodes {

Wakeup::Wakeup() { sem_init(&sem_, 0, 0); }
Wakeup::~Wakeup() { sem_destroy(&sem_); }

void Wakeup::Post() {
  // keep the count at about one: a loop that drains everything per wake-up needs no more, and a
  // consumer that polls instead of waiting must not make it grow without bound
  int value = 0;
  sem_getvalue(&sem_, &value);
  if (value <= 0) sem_post(&sem_);
}

bool Wakeup::WaitUntil(int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerSecond);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerSecond);
  while (true) {
    if (sem_clockwait(&sem_, CLOCK_MONOTONIC, &ts) == 0) return true;
    if (errno != EINTR) return false;  // ETIMEDOUT
  }
}

}  // namespace mimic::nodes
