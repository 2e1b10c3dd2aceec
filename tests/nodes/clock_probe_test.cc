// nodes/clock_probe.h: the clock offset of a responder from round trips, with a fake offset injected
// into the responder's clock (no DDS, no sleeps).
#include "nodes/clock_probe.h"

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

constexpr int64_t kOffsetNs = 20'000'000;  // the responder's clock runs 20 ms ahead
constexpr int64_t kMs = 1'000'000;

// one round trip on the requester's timeline: ping sent at `t1`, `out` ns on the way there,
// `busy` ns in the responder, `back` ns on the way back; the responder reads its own clock
msg::ClockProbe RoundTrip(int64_t t1, int64_t out, int64_t busy, int64_t back, int64_t& t4) {
  msg::ClockProbe ping;
  ping.requester(7);
  ping.seq(1);
  ping.t1_ns(t1);
  const int64_t arrive = t1 + out;  // requester's timeline
  int64_t responder_now = arrive + busy + kOffsetNs;
  auto responder_clock = [&] { return responder_now; };
  msg::ClockProbe pong;
  EXPECT_TRUE(AnswerPing(ping, arrive + kOffsetNs, "mimic-plant", responder_clock, pong));
  t4 = arrive + busy + back;
  return pong;
}

TEST(ClockProbe, APongCarriesThePingAndTheResponderStamps) {
  int64_t t4 = 0;
  const msg::ClockProbe pong = RoundTrip(100 * kMs, kMs, kMs / 2, kMs, t4);
  EXPECT_EQ(pong.requester(), 7u);
  EXPECT_EQ(pong.seq(), 1u);
  EXPECT_EQ(pong.t1_ns(), 100 * kMs);
  EXPECT_EQ(pong.t2_ns(), 101 * kMs + kOffsetNs);
  EXPECT_EQ(pong.t3_ns(), 101 * kMs + kMs / 2 + kOffsetNs);
  EXPECT_EQ(pong.responder().to_string(), "mimic-plant");
  // a pong is no ping: not answered again
  msg::ClockProbe again;
  EXPECT_FALSE(AnswerPing(pong, 0, "x", [] { return int64_t{0}; }, again));
}

TEST(ClockProbe, EqualLegsGiveTheOffsetExactly) {
  int64_t t4 = 0;
  const msg::ClockProbe pong = RoundTrip(5'000 * kMs, 300'000, 50'000, 300'000, t4);
  const ClockSample s = ClockSampleOf(pong, t4);
  EXPECT_EQ(s.offset_ns, kOffsetNs);
  EXPECT_EQ(s.round_trip_ns, 600'000);  // the responder's own 50 us left out
}

TEST(ClockProbe, UnequalLegsAreOffByHalfTheirDifferenceAndTheFilterTakesTheShortestRoundTrip) {
  ClockOffsetFilter f;
  EXPECT_FALSE(f.Estimate());
  int64_t t4 = 0;
  // queueing on the way back (3 ms): the offset is off by 1.5 ms
  msg::ClockProbe pong = RoundTrip(1'000 * kMs, 200'000, 0, 3 * kMs + 200'000, t4);
  const ClockSample slow = ClockSampleOf(pong, t4);
  EXPECT_EQ(slow.offset_ns, kOffsetNs - 3 * kMs / 2);
  f.Add(slow);
  pong = RoundTrip(2'000 * kMs, 200'000, 0, 260'000, t4);  // nearly symmetric
  f.Add(ClockSampleOf(pong, t4));
  pong = RoundTrip(3'000 * kMs, 2 * kMs, 0, 200'000, t4);  // queued on the way out
  f.Add(ClockSampleOf(pong, t4));
  const auto e = f.Estimate();
  ASSERT_TRUE(e);
  EXPECT_EQ(e->round_trip_ns, 460'000);
  EXPECT_NEAR(static_cast<double>(e->offset_ns), static_cast<double>(kOffsetNs), 30'000.0);
  // only the newest kSamples count: the short one ages out
  for (int i = 0; i < ClockOffsetFilter::kSamples; ++i) f.Add(slow);
  EXPECT_EQ(f.Estimate()->offset_ns, slow.offset_ns);
}

}  // namespace
}  // namespace mimic::nodes
