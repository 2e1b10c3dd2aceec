// The status line: percentiles over a window, rate over a period, printing once per period.
#include "nodes/status.h"

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

TEST(LatencyWindow, NearestRankPercentiles) {
  LatencyWindow w(1000);
  EXPECT_EQ(w.Percentile(99), 0);
  for (int i = 100; i >= 1; --i) w.Add(i * 1000);  // 1..100 us, in reverse
  EXPECT_EQ(w.Percentile(50), 50'000);
  EXPECT_EQ(w.Percentile(99), 99'000);
  EXPECT_EQ(w.Percentile(100), 100'000);
  EXPECT_EQ(w.Percentile(0), 1'000);
  w.Reset();
  EXPECT_EQ(w.count(), 0u);
  w.Add(5);
  EXPECT_EQ(w.Percentile(99), 5);
}

TEST(LatencyWindow, KeepsTheNewestWhenFull) {
  LatencyWindow w(4);
  for (int i = 1; i <= 8; ++i) w.Add(i);
  EXPECT_EQ(w.count(), 8u);
  EXPECT_EQ(w.Percentile(0), 5);  // 1..4 were overwritten
  EXPECT_EQ(w.Percentile(100), 8);
}

TEST(StatusReporter, OneLinePerPeriodWithRateDropsAndLatency) {
  StatusReporter s("mimic-test", 2.0, "capture->limited");
  const int64_t t0 = 1'000'000'000;
  EXPECT_FALSE(s.MaybePrint(t0));  // starts the first period
  for (int i = 0; i < 240; ++i) {
    s.CountEvent();
    s.AddLatency(400'000 + i);
  }
  s.CountDrop(3);
  EXPECT_FALSE(s.MaybePrint(t0 + 1'999'999'999));
  EXPECT_EQ(s.Format(t0 + 2'000'000'000, "holding"),
            "mimic-test: 120.0 Hz, 3 dropped, latency p50 0.400 ms p99 0.400 ms (capture->limited) | holding");
  testing::internal::CaptureStdout();
  EXPECT_TRUE(s.MaybePrint(t0 + 2'000'000'000, "holding"));
  EXPECT_EQ(testing::internal::GetCapturedStdout(),
            "mimic-test: 120.0 Hz, 3 dropped, latency p50 0.400 ms p99 0.400 ms (capture->limited) | holding\n");
  EXPECT_EQ(s.total_events(), 240u);
  EXPECT_EQ(s.total_drops(), 3u);
  // a new period without samples
  EXPECT_EQ(s.Format(t0 + 4'000'000'000, ""), "mimic-test: 0.0 Hz, 0 dropped, latency - (capture->limited)");
}

}  // namespace
}  // namespace mimic::nodes
