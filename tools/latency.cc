// mimic-latency: listens to mimic/latency and mimic/plant_state for a while and prints the latency
// of every stage of the pipeline (p50 / p99 / p99.9 / max) and the 420 Hz PD loop's timing.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <vector>

#include "core/timing/percentile.h"
#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/flags.h"
#include "nodes/participant.h"
#include "nodes/stop_signal.h"
#include "nodes/topics.h"

namespace mn = mimic::nodes;
namespace msg = mimic_msgs::msg;

namespace {

double Percentile(std::vector<int64_t>& v, double p) {
  return static_cast<double>(mimic::PercentileInPlace(v.begin(), v.end(), p, int64_t{0}));
}

void Row(const char* name, std::vector<int64_t> v) {
  if (v.empty()) {
    std::printf("  %-34s %8s\n", name, "no data");
    return;
  }
  const double mx = static_cast<double>(*std::max_element(v.begin(), v.end()));
  const double p50 = Percentile(v, 50), p99 = Percentile(v, 99), p999 = Percentile(v, 99.9);
  std::printf("  %-34s %9.3f %9.3f %9.3f %9.3f %8zu\n", name, p50 / 1e6, p99 / 1e6, p999 / 1e6, mx / 1e6, v.size());
}

}  // namespace

int main(int argc, char** argv) {
  mn::ParticipantOptions dds;
  dds.name = "mimic-latency";
  double seconds = 60.0, skip = 2.0;
  mn::Flags flags("mimic-latency",
                  "Listens to mimic/latency and mimic/plant_state and prints each stage's latency (p50, p99, "
                  "p99.9, max, ms) and the PD loop's period jitter. All stamps are CLOCK_MONOTONIC of one host: "
                  "across hosts the figures need synchronised clocks (PTP/chrony).");
  flags.Double("seconds", &seconds, "how long to listen, s", 0.1, 1e6);
  flags.Double("skip", &skip, "ignore the first seconds after the first record (start-up), s", 0, 1e6);
  flags.String("transport", &dds.transport, "DDS transport", {"shm", "udp"});
  flags.Int("domain", &dds.domain, "DDS domain id", 0, 232);
  flags.String("qos", &dds.qos_file, "QoS profiles file (default nodes/qos/mimic_qos.xml)");
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-latency: " << e.what() << "\n";
    return 2;
  }
  mn::InstallStopHandler();
  try {
    std::mutex mutex;
    std::vector<msg::StageStamps> stamps;
    std::vector<int64_t> lateness, period;
    int64_t first_ns = 0, last_wake = 0;
    uint64_t last_tick = 0;
    uint64_t missed = 0;
    stamps.reserve(1 << 20);
    lateness.reserve(1 << 22);
    period.reserve(1 << 22);
    mn::Participant participant(dds);
    mn::Reader<mn::LatencyTopic> latency(participant, [&](const msg::LatencyRecord& r, int64_t now) {
      std::lock_guard<std::mutex> lock(mutex);
      if (first_ns == 0) first_ns = now;
      if (now - first_ns >= mn::SecondsToNs(skip) && !r.superseded()) stamps.push_back(r.stamps());
    });
    mn::Reader<mn::PlantStateTopic> states(participant, [&](const msg::PlantState& s, int64_t now) {
      std::lock_guard<std::mutex> lock(mutex);
      if (first_ns == 0 || now - first_ns < mn::SecondsToNs(skip)) return;
      lateness.push_back(s.wake_ns() - s.tick_ns());
      // the period between consecutive ticks only (a best-effort reader may miss states)
      if (last_wake && s.seq() == last_tick + 1) period.push_back(std::llabs(s.wake_ns() - last_wake - 1'000'000'000LL / 420));
      last_wake = s.wake_ns();
      last_tick = s.seq();
      missed = s.missed_deadlines();
    });
    const int64_t end = mn::MonotonicNs() + mn::SecondsToNs(seconds);
    while (!mn::StopRequested() && mn::MonotonicNs() < end) mn::SleepUntilNs(mn::MonotonicNs() + 100'000'000);

    std::lock_guard<std::mutex> lock(mutex);
    auto stage = [&](auto from, auto to) {
      std::vector<int64_t> v;
      v.reserve(stamps.size());
      for (const msg::StageStamps& s : stamps) {
        const int64_t a = from(s), b = to(s);
        if (a > 0 && b > 0) v.push_back(b - a);
      }
      return v;
    };
    std::printf("mimic-latency: %zu latency records, %zu PD ticks seen (after %.1f s of start-up)\n", stamps.size(),
                lateness.size(), skip);
    std::printf("  %-34s %9s %9s %9s %9s %8s\n", "stage (ms)", "p50", "p99", "p99.9", "max", "n");
    Row("capture -> published (replayer)", stage([](auto& s) { return s.capture_ns(); }, [](auto& s) { return s.publish_ns(); }));
    Row("published -> ik start (DDS)", stage([](auto& s) { return s.publish_ns(); }, [](auto& s) { return s.ik_start_ns(); }));
    Row("ik start -> ik done (solve)", stage([](auto& s) { return s.ik_start_ns(); }, [](auto& s) { return s.ik_done_ns(); }));
    Row("ik done -> limiter done", stage([](auto& s) { return s.ik_done_ns(); }, [](auto& s) { return s.limiter_done_ns(); }));
    Row("limiter done -> plant receive", stage([](auto& s) { return s.limiter_done_ns(); }, [](auto& s) { return s.plant_receive_ns(); }));
    Row("plant receive -> PD tick applied", stage([](auto& s) { return s.plant_receive_ns(); }, [](auto& s) { return s.plant_apply_ns(); }));
    Row("capture -> plant receive", stage([](auto& s) { return s.capture_ns(); }, [](auto& s) { return s.plant_receive_ns(); }));
    Row("capture -> PD tick applied (e2e)", stage([](auto& s) { return s.capture_ns(); }, [](auto& s) { return s.plant_apply_ns(); }));
    std::printf("  %-34s %9s %9s %9s %9s %8s\n", "PD loop (ms)", "p50", "p99", "p99.9", "max", "n");
    Row("tick lateness (wake - deadline)", lateness);
    Row("period jitter |period - 1/420 s|", period);
    std::printf("  PD deadlines missed (plant's count): %llu\n", static_cast<unsigned long long>(missed));
    return stamps.empty() ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-latency: " << e.what() << "\n";
    return 1;
  }
}
