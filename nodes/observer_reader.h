#pragma once
/// A reader for observers of a stream (the dashboard, mimic-record, the plant's fidelity figures):
/// it reads topic T whether its writers offer shared or exclusive ownership.
///
/// A hot standby (tools/launch.sh --standby) writes mimic/body_pose with EXCLUSIVE ownership, and
/// exclusive writers do not match shared readers (DDS 1.4, 2.2.3.23): a plain Reader<T> sees no
/// sample in that mode. An ObserverReader holds one reader of each kind; in a given deployment the
/// one whose kind the writers offer matches, and the exclusive one delivers the strongest live
/// writer's samples, the stream the limiter follows. Both hand their samples to one handler, one at
/// a time (a mutex: the two readers' Fast DDS threads may differ). The counters are the two
/// readers' sums.

#include <cstdint>
#include <mutex>
#include <utility>

#include "nodes/endpoint.h"

namespace mimic::nodes {

template <class T>
class ObserverReader {
 public:
  using Msg = typename T::Msg;
  using Handler = typename Reader<T>::Handler;

  /// Throws DdsError naming the topic when either reader cannot be created.
  ObserverReader(Participant& participant, Handler handler)
      : handler_(std::move(handler)),
        shared_(participant, [this](const Msg& m, int64_t rx) { Deliver(m, rx); }),
        exclusive_(participant, [this](const Msg& m, int64_t rx) { Deliver(m, rx); }, Ownership{true, 0}) {}
  ObserverReader(const ObserverReader&) = delete;
  ObserverReader& operator=(const ObserverReader&) = delete;

  /// Writers matched now, of either kind.
  int matched() const { return shared_.matched() + exclusive_.matched(); }
  /// Matched writers whose liveliness holds now, of either kind.
  int alive_writers() const { return shared_.alive_writers() + exclusive_.alive_writers(); }
  /// Samples handed to the handler, cumulative.
  uint64_t received() const { return shared_.received() + exclusive_.received(); }
  /// Samples Fast DDS knows were lost on the way, cumulative.
  uint64_t samples_lost() const { return shared_.samples_lost() + exclusive_.samples_lost(); }

  /// Waits until at least `count` writers of either kind match, a stop is requested or
  /// CLOCK_MONOTONIC reaches `deadline_ns`; true when matched.
  bool WaitForMatch(int count, int64_t deadline_ns) const {
    while (matched() < count) {
      if (StopRequested() || MonotonicNs() >= deadline_ns) return false;
      SleepUntilNs(MonotonicNs() + 5'000'000);
    }
    return true;
  }

 private:
  void Deliver(const Msg& m, int64_t receive_ns) {
    std::lock_guard<std::mutex> lock(mutex_);
    handler_(m, receive_ns);
  }

  Handler handler_;
  std::mutex mutex_;
  // last: their handlers use the members above (and are destroyed first)
  Reader<T> shared_;
  Reader<T> exclusive_;
};

}  // namespace mimic::nodes
