#pragma once
/// A wake-up signal from a callback to a waiting loop: a POSIX semaphore, so posting never blocks
/// (sem_post) and waiting takes an absolute CLOCK_MONOTONIC deadline (sem_clockwait).

#include <cstdint>

#include <semaphore.h>

namespace mimic::nodes {

class Wakeup {
 public:
  Wakeup();
  ~Wakeup();
  Wakeup(const Wakeup&) = delete;
  Wakeup& operator=(const Wakeup&) = delete;

  /// Wakes the waiter (or lets the next wait return at once). Never blocks; safe from any thread.
  /// Posts coalesce: after several posts without a wait, one wait returns at once, the next waits.
  void Post();
  /// Waits until posted or until CLOCK_MONOTONIC reaches `deadline_ns`; true when posted.
  bool WaitUntil(int64_t deadline_ns);

 private:
  sem_t sem_;
};

}  // namespace mimic::nodes
