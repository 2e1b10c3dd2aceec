#include "nodes/status.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/timing/percentile.h"

namespace mimic::nodes {

LatencyWindow::LatencyWindow(size_t capacity) : values_(capacity), scratch_(capacity) {}

void LatencyWindow::Add(int64_t ns) {
  values_[count_ % values_.size()] = ns;
  ++count_;
}

void LatencyWindow::Reset() { count_ = 0; }

int64_t LatencyWindow::Percentile(double p) {
  const size_t n = std::min(count_, values_.size());
  std::copy(values_.begin(), values_.begin() + static_cast<std::ptrdiff_t>(n), scratch_.begin());
  return PercentileInPlace(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(n), p, int64_t{0});
}

StatusReporter::StatusReporter(std::string node, double period_s, std::string latency_label)
    : node_(std::move(node)),
      period_ns_(period_s > 0 ? static_cast<int64_t>(period_s * 1e9) : 0),
      latency_label_(std::move(latency_label)) {}

std::string StatusReporter::Format(int64_t now_ns, std::string_view extra) {
  const double seconds = window_start_ns_ < 0 ? 0.0 : static_cast<double>(now_ns - window_start_ns_) * 1e-9;
  const double rate = seconds > 0 ? static_cast<double>(events_) / seconds : 0.0;
  char buf[512];
  int len;
  if (latency_.count() > 0) {
    len = std::snprintf(buf, sizeof buf, "%s: %.1f Hz, %llu dropped, latency p50 %.3f ms p99 %.3f ms (%s)",
                        node_.c_str(), rate, static_cast<unsigned long long>(drops_),
                        static_cast<double>(latency_.Percentile(50)) * 1e-6,
                        static_cast<double>(latency_.Percentile(99)) * 1e-6, latency_label_.c_str());
  } else {
    len = std::snprintf(buf, sizeof buf, "%s: %.1f Hz, %llu dropped, latency - (%s)", node_.c_str(), rate,
                        static_cast<unsigned long long>(drops_), latency_label_.c_str());
  }
  std::string line(buf, static_cast<size_t>(std::clamp(len, 0, static_cast<int>(sizeof buf) - 1)));
  if (!extra.empty()) {
    line += " | ";
    line += extra;
  }
  return line;
}

bool StatusReporter::MaybePrint(int64_t now_ns, std::string_view extra) {
  if (window_start_ns_ < 0) {
    window_start_ns_ = now_ns;
    return false;
  }
  if (period_ns_ <= 0 || now_ns - window_start_ns_ < period_ns_) return false;
  const std::string line = Format(now_ns, extra);
  std::printf("%s\n", line.c_str());
  std::fflush(stdout);
  total_events_ += events_;
  total_drops_ += drops_;
  events_ = 0;
  drops_ = 0;
  latency_.Reset();
  window_start_ns_ = now_ns;
  return true;
}

}  // namespace mimic::nodes
