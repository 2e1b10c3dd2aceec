// The PD loop's timing with a fake clock: 420 Hz on absolute deadlines, no drift over 10^6 ticks,
// missed deadlines counted, no catch-up burst.
#include "sim/plant/tick_scheduler.h"

#include <random>

#include <gtest/gtest.h>

#include "tests/sim/fake_tick_clock.h"

namespace mimic {
namespace {

constexpr int64_t kRate = 420;
constexpr int64_t kStart = 5'000'000'000;

using FakeClock = FakeTickClock;

TEST(TickScheduler, DeadlinesAreExactMultiplesOfTheRationalPeriod) {
  FakeClock clock(kStart);
  TickScheduler s(clock, kRate);
  s.Start(kStart);
  EXPECT_EQ(s.DeadlineNs(0), kStart);
  EXPECT_EQ(s.DeadlineNs(1), kStart + 2'380'952);        // 2380952.38 rounded
  EXPECT_EQ(s.DeadlineNs(2), kStart + 4'761'905);        // 4761904.76 rounded
  EXPECT_EQ(s.DeadlineNs(420), kStart + 1'000'000'000);  // one second, exactly
  EXPECT_EQ(s.DeadlineNs(1'000'000), kStart + 2'380'952'380'952);
}

TEST(TickScheduler, TicksAt420HzWithoutDriftOverAMillionTicks) {
  FakeClock clock(kStart);
  clock.wake_latency_ns_ = 0;
  TickScheduler s(clock, kRate);
  s.Start(kStart);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int64_t> work(20'000, 400'000);    // 20-400 us of PD work per tick
  std::uniform_int_distribution<int64_t> latency(0, 80'000);       // 0-80 us late wake-ups
  constexpr int64_t kTicks = 1'000'000;
  Tick tick;
  for (int64_t k = 0; k < kTicks; ++k) {
    clock.wake_latency_ns_ = latency(rng);
    tick = s.Next();
    ASSERT_EQ(tick.index, k);
    ASSERT_EQ(tick.skipped, 0);
    ASSERT_EQ(tick.deadline_ns, s.DeadlineNs(k));
    ASSERT_GE(tick.wake_ns, tick.deadline_ns);
    clock.Work(work(rng));
  }
  EXPECT_EQ(s.missed(), 0);
  EXPECT_EQ(s.ticks(), kTicks);
  // the last tick is due exactly (kTicks - 1) / 420 s after the start: late wake-ups never shift
  // the schedule, where adding a rounded period would have drifted by 0.38 ms
  EXPECT_EQ(tick.deadline_ns - kStart, 2'380'950'000'000);
  const int64_t naive = (kTicks - 1) * (1'000'000'000 / kRate);
  EXPECT_GT(tick.deadline_ns - kStart - naive, 380'000);
  // and the rate over the run is 420 Hz to the nanosecond
  EXPECT_EQ(s.DeadlineNs(kTicks) - s.DeadlineNs(0), 2'380'952'380'952);
}

TEST(TickScheduler, MissedDeadlinesAreCountedAndSkippedWithoutABurst) {
  FakeClock clock(kStart);
  TickScheduler s(clock, kRate);
  s.Start(kStart);
  for (int k = 0; k < 100; ++k) s.Next();
  // tick 99 overruns to 1 ms into tick 103's slot: ticks 100, 101, 102 lose their whole slots
  clock.now_ = s.DeadlineNs(103) + 1'000'000;
  const int64_t sleeps_before = clock.sleeps_;
  Tick t = s.Next();
  EXPECT_EQ(t.index, 103);  // the tick whose slot contains now, at once
  EXPECT_EQ(t.skipped, 3);
  EXPECT_EQ(t.wake_ns, s.DeadlineNs(103) + 1'000'000);
  EXPECT_EQ(clock.sleeps_, sleeps_before);  // no sleep: it is late already
  EXPECT_EQ(s.missed(), 3);
  // then back on the unchanged schedule
  t = s.Next();
  EXPECT_EQ(t.index, 104);
  EXPECT_EQ(t.skipped, 0);
  EXPECT_EQ(t.wake_ns, s.DeadlineNs(104));
  EXPECT_EQ(s.ticks(), 102);
}

TEST(TickScheduler, LateWithinItsOwnSlotIsNotAMiss) {
  FakeClock clock(kStart);
  TickScheduler s(clock, kRate);
  s.Start(kStart);
  s.Next();
  clock.now_ = s.DeadlineNs(1) + 2'000'000;  // 2 ms late, still inside tick 1's 2.38 ms slot
  const Tick t = s.Next();
  EXPECT_EQ(t.index, 1);
  EXPECT_EQ(t.skipped, 0);
  EXPECT_EQ(s.missed(), 0);
  clock.now_ = s.DeadlineNs(3);  // exactly at tick 3's deadline: tick 2's slot has just passed
  EXPECT_EQ(s.Next().index, 3);
  EXPECT_EQ(s.missed(), 1);
}

TEST(TickScheduler, RealClockSleepsToAbsoluteDeadlines) {
  MonotonicTickClock clock;
  TickScheduler s(clock, kRate);
  s.Start(clock.NowNs() + 1'000'000);
  for (int k = 0; k < 5; ++k) {
    const Tick t = s.Next();
    EXPECT_GE(t.wake_ns, t.deadline_ns);  // never early (how late depends on the machine)
  }
}

TEST(MonotonicTickClock, NeverReturnsBeforeTheDeadlineWhateverTheSpinMargin) {
  // sleeping only, the default margin, a margin longer than the wait (spins only), and a negative
  // margin (taken as 0)
  for (const int64_t spin_ns : {int64_t{0}, MonotonicTickClock::kDefaultSpinNs, int64_t{5'000'000}, int64_t{-1}}) {
    SCOPED_TRACE(spin_ns);
    MonotonicTickClock clock(spin_ns);
    EXPECT_GE(clock.spin_ns(), 0);
    for (const int64_t wait_ns : {int64_t{-1'000'000}, int64_t{0}, int64_t{50'000}, int64_t{1'000'000}}) {
      const int64_t deadline_ns = clock.NowNs() + wait_ns;
      clock.SleepUntilNs(deadline_ns);
      EXPECT_GE(clock.NowNs(), deadline_ns);
    }
  }
}

TEST(MonotonicTickClock, TheDefaultMarginIsBelowAPdPeriod) {
  // the margin spins a part of each 2.38 ms period, never all of it
  MonotonicTickClock clock;
  EXPECT_EQ(clock.spin_ns(), MonotonicTickClock::kDefaultSpinNs);
  TickScheduler s(clock, kRate);
  EXPECT_LT(clock.spin_ns(), s.DeadlineNs(1) - s.DeadlineNs(0));
}

}  // namespace
}  // namespace mimic
