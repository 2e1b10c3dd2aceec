#pragma once
/// The one-line periodic status every node prints (issue 6): rate, drops, latency percentiles, and
/// node-specific extras, e.g.
///
///   mimic-limiter: 120.0 Hz, 0 dropped, latency p50 0.31 ms p99 0.52 ms (capture->limited) | sat 3 | tracking
///
/// Call from the node's own (non-real-time) thread. Counting and AddLatency never allocate; printing
/// formats one string per period.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace mimic::nodes {

/// Latencies seen in one status period; percentiles by selection over a preallocated buffer (the
/// newest values win once the buffer is full).
class LatencyWindow {
 public:
  explicit LatencyWindow(size_t capacity = 16384);
  void Add(int64_t ns);
  void Reset();
  size_t count() const { return count_; }
  /// The p-th percentile (0 <= p <= 100) of the values since Reset, ns; 0 when empty.
  int64_t Percentile(double p);

 private:
  std::vector<int64_t> values_;
  std::vector<int64_t> scratch_;
  size_t count_ = 0;  // values added since Reset (may exceed the capacity)
};

class StatusReporter {
 public:
  /// `node` heads every line; `period_s` <= 0 disables printing; `latency_label` names what the
  /// latency measures ("capture->limited").
  StatusReporter(std::string node, double period_s, std::string latency_label);

  void CountEvent(uint64_t n = 1) { events_ += n; }
  void CountDrop(uint64_t n = 1) { drops_ += n; }
  void AddLatency(int64_t ns) { latency_.Add(ns); }

  /// If a period has passed since the last line, prints one line (stdout, flushed) with `extra`
  /// appended and starts a new period. Returns whether it printed.
  bool MaybePrint(int64_t now_ns, std::string_view extra = {});
  /// Whether MaybePrint(now_ns) would print (a period has passed): build a costly `extra` only then.
  bool Due(int64_t now_ns) const { return period_ns_ > 0 && window_start_ns_ >= 0 && now_ns - window_start_ns_ >= period_ns_; }
  /// Formats the line for the period ending at `now_ns` without printing or resetting.
  std::string Format(int64_t now_ns, std::string_view extra);

  uint64_t total_events() const { return total_events_ + events_; }
  uint64_t total_drops() const { return total_drops_ + drops_; }

 private:
  std::string node_;
  int64_t period_ns_;
  std::string latency_label_;
  int64_t window_start_ns_ = -1;
  uint64_t events_ = 0;
  uint64_t drops_ = 0;
  uint64_t total_events_ = 0;
  uint64_t total_drops_ = 0;
  LatencyWindow latency_;
};

}  // namespace mimic::nodes
