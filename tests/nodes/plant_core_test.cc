// The plant node's core without DDS, on a fake clock: every tracking command applied at the first
// tick after its arrival with one latency record, seq gaps counted (and their motion time kept),
// bad commands rejected, held commands unrecorded, the transition flag, missed ticks.
#include "nodes/plant_core.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "tests/sim/fake_tick_clock.h"

namespace mimic::nodes {
namespace {

constexpr int64_t kStartNs = 1'000'000'000;
constexpr int64_t kFrameNs = 10'438'413;  // 95.8 Hz

// The core under a TickScheduler on a fake clock, fed commands at given receive instants.
class Harness {
 public:
  Harness() : db_(KinematicModel::Db()), clock_(kStartNs), core_(db_, PlantConfig{}, clock_), scheduler_(clock_, 420) {
    scheduler_.Start(kStartNs);
  }

  int num_joints() const { return db_.num_joints(); }
  const KinematicModel& db() const { return db_; }
  PlantNodeCore& core() { return core_; }

  msg::JointCommand Command(uint64_t seq, uint8_t status, double q, int64_t capture_ns,
                            int64_t period_ns = kFrameNs) const {
    msg::JointCommand c;
    c.num_joints(static_cast<uint32_t>(db_.num_joints()));
    c.seq(seq);
    c.source_seq(seq + 100);
    c.pose_seq(seq + 50);
    c.period_ns(period_ns);
    c.status(status);
    c.position()[db_.JointIndex("r_elbow")] = q;
    msg::StageStamps s;
    if (status == msg::COMMAND_TRACKING) {
      s.capture_ns(capture_ns);
      s.publish_ns(capture_ns + 10'000);
      s.ik_start_ns(capture_ns + 20'000);
      s.ik_done_ns(capture_ns + 200'000);
    }
    s.limiter_done_ns(capture_ns + 250'000);
    c.stamps(s);
    return c;
  }
  void Arrive(const msg::JointCommand& c, int64_t receive_ns) { arrivals_.push_back({c, receive_ns}); }

  // Runs ticks until `until_ns`; every tick takes the commands received by its wake-up.
  void Run(int64_t until_ns) {
    while (true) {
      const Tick tick = scheduler_.Next();
      if (tick.deadline_ns >= until_ns) return;
      RunTick(tick);
    }
  }
  void RunTick(const Tick& tick) {
    batch_.clear();
    while (next_ < arrivals_.size() && arrivals_[next_].receive_ns <= tick.wake_ns) batch_.push_back(arrivals_[next_++]);
    const PlantTickOutput out = core_.Step(tick, batch_);
    for (const msg::LatencyRecord& r : out.records) records_.push_back({r, tick});
    states_.push_back(*out.state);
  }

  struct Record {
    msg::LatencyRecord record;
    Tick tick;
  };
  std::vector<Record> records_;
  std::vector<msg::PlantState> states_;
  std::vector<PlantCommand> arrivals_;

 private:
  KinematicModel db_;
  FakeTickClock clock_;
  PlantNodeCore core_;
  TickScheduler scheduler_;
  std::vector<PlantCommand> batch_;
  size_t next_ = 0;
};

TEST(PlantNodeCore, AppliesEveryTrackingCommandAtTheFirstTickAfterItsArrival) {
  Harness h;
  // 2 s of an elbow swing at 95.8 Hz, each command received 0.4-1.3 ms after its capture
  const int n_commands = 190;
  for (int k = 0; k < n_commands; ++k) {
    const int64_t capture = kStartNs + 5'000'000 + k * kFrameNs;
    const double t = static_cast<double>(k * kFrameNs) * 1e-9;
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.5 * (1 - std::cos(3.0 * t)), capture),
             capture + 400'000 + (k * 37 % 10) * 100'000);
  }
  h.Run(kStartNs + 5'000'000 + (n_commands + 10) * kFrameNs);
  ASSERT_EQ(h.records_.size(), static_cast<size_t>(n_commands));
  for (size_t i = 0; i < h.records_.size(); ++i) {
    const msg::LatencyRecord& r = h.records_[i].record;
    const Tick& tick = h.records_[i].tick;
    const msg::StageStamps& s = r.stamps();
    EXPECT_EQ(r.seq(), i);
    EXPECT_EQ(r.command_seq(), i);
    EXPECT_EQ(r.source_seq(), i + 100);
    EXPECT_EQ(r.pose_seq(), i + 50);
    EXPECT_FALSE(r.superseded());
    EXPECT_EQ(r.pd_tick(), static_cast<uint64_t>(tick.index));
    EXPECT_EQ(s.plant_receive_ns(), h.arrivals_[i].receive_ns);
    // the first tick whose wake-up is at or after the arrival applied it, stamped after its PD tick
    EXPECT_GE(tick.wake_ns, s.plant_receive_ns());
    EXPECT_LT(tick.wake_ns - 2'380'953, s.plant_receive_ns());
    EXPECT_EQ(s.plant_apply_ns(), tick.wake_ns);  // the fake clock does not move during the tick
    EXPECT_LE(s.capture_ns(), s.plant_apply_ns());
  }
  const PlantCounters& c = h.core().counters();
  EXPECT_EQ(c.received, static_cast<uint64_t>(n_commands));
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.records, static_cast<uint64_t>(n_commands));
  // the state: the newest applied command's stamps, the reference inside DB's limits, followed
  const msg::PlantState& last = h.states_.back();
  EXPECT_EQ(last.source_seq(), static_cast<uint64_t>(n_commands - 1 + 100));
  EXPECT_EQ(last.command_seq(), static_cast<uint64_t>(n_commands - 1));
  EXPECT_EQ(last.commands_received(), static_cast<uint64_t>(n_commands));
  EXPECT_FALSE(last.transition());
  for (const msg::PlantState& s : h.states_) {
    for (int j = 0; j < h.num_joints(); ++j) {
      ASSERT_GE(s.reference()[j], h.db().joint(j).lower);
      ASSERT_LE(s.reference()[j], h.db().joint(j).upper);
      ASSERT_LE(std::abs(s.torque()[j]), h.db().joint(j).effort);
    }
  }
}

TEST(PlantNodeCore, CommandsArrivingTogetherAreAppliedTogetherTheOlderSuperseded) {
  Harness h;
  for (int k = 0; k < 3; ++k) {
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.01 * k, kStartNs + k * kFrameNs), kStartNs + 3 * kFrameNs);
  }
  h.Run(kStartNs + 5 * kFrameNs);
  ASSERT_EQ(h.records_.size(), 3u);
  EXPECT_EQ(h.records_[0].tick.index, h.records_[2].tick.index);
  EXPECT_TRUE(h.records_[0].record.superseded());
  EXPECT_TRUE(h.records_[1].record.superseded());
  EXPECT_FALSE(h.records_[2].record.superseded());
}

TEST(PlantNodeCore, SeqGapsCountAsLostAndKeepTheMotionsTiming) {
  Harness h;
  // a ramp of the elbow at 0.5 rad/s; commands 40 and 41 are lost on the way
  const double v = 0.5;
  for (int k = 0; k < 120; ++k) {
    if (k == 40 || k == 41) continue;
    const int64_t capture = kStartNs + k * kFrameNs;
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.2 + v * static_cast<double>(k * kFrameNs) * 1e-9, capture),
             capture + 500'000);
  }
  h.Run(kStartNs + 118 * kFrameNs);
  EXPECT_EQ(h.core().counters().lost, 2u);
  EXPECT_EQ(h.core().counters().records, 116u);  // commands 0-117 arrived, two of them lost
  // the command after the gap carries the motion of three periods: the reference, which braked for
  // want of commands, catches up with the ramp and goes on at its speed; without the lost motion
  // time the command would seem to move three times as fast
  const int elbow = h.db().JointIndex("r_elbow");
  const double gap_end = static_cast<double>(42 * kFrameNs) * 1e-9;
  double max_speed = 0.0, worst_after = 0.0;
  for (size_t t = 1; t < h.states_.size(); ++t) {
    const msg::PlantState& s = h.states_[t];
    const double time = static_cast<double>(s.tick_ns() - kStartNs) * 1e-9;
    if (time < 0.2) continue;
    const double speed = (s.reference()[elbow] - h.states_[t - 1].reference()[elbow]) * 420.0;
    max_speed = std::max(max_speed, std::abs(speed));
    if (time > gap_end + 0.2) worst_after = std::max(worst_after, std::abs(speed - v));
  }
  EXPECT_LT(max_speed, 2.0 * v);
  EXPECT_LT(worst_after, 0.02 * v);
}

TEST(PlantNodeCore, RejectsBadCommandsCountsClampedOnesAndRecordsNoHeldOnes) {
  Harness h;
  msg::JointCommand wrong = h.Command(0, msg::COMMAND_TRACKING, 0.1, kStartNs);
  wrong.num_joints(7);
  h.Arrive(wrong, kStartNs + 1);
  msg::JointCommand outside = h.Command(1, msg::COMMAND_TRACKING, 0.1, kStartNs + kFrameNs);
  outside.position()[h.db().JointIndex("l_knee")] = -1.0;  // the knee does not bend backwards
  h.Arrive(outside, kStartNs + kFrameNs + 1);
  for (int k = 2; k < 10; ++k) h.Arrive(h.Command(k, msg::COMMAND_HOLDING, 0.1, kStartNs + k * 20'000'000, 20'000'000),
                                        kStartNs + k * 20'000'000 + 1);
  h.Run(kStartNs + 300'000'000);
  const PlantCounters& c = h.core().counters();
  EXPECT_EQ(c.received, 10u);
  EXPECT_EQ(c.rejected, 1u);
  EXPECT_EQ(c.clamped, 1u);
  EXPECT_EQ(c.records, 1u);  // the tracking command only
  EXPECT_EQ(h.records_.at(0).record.command_seq(), 1u);
  // held commands do not end the holding (no fresh command for the 0.1 s timeout)
  EXPECT_TRUE(h.states_.back().holding());
  EXPECT_NEAR(h.states_.back().reference()[h.db().JointIndex("l_knee")], h.db().joint(h.db().JointIndex("l_knee")).lower, 1e-9);
}

TEST(PlantNodeCore, TheTransitionFlagFollowsTheReferencesCurrentCommand) {
  Harness h;
  int k = 0;
  for (; k < 20; ++k) h.Arrive(h.Command(k, msg::COMMAND_TRANSITION, 0.005 * k, 0), kStartNs + k * kFrameNs);
  for (; k < 40; ++k) {
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.1, kStartNs + k * kFrameNs), kStartNs + k * kFrameNs + 1);
  }
  h.Run(kStartNs + 45 * kFrameNs);
  bool seen = false;
  for (const msg::PlantState& s : h.states_) {
    const bool during = s.tick_ns() > kStartNs && s.tick_ns() < kStartNs + 19 * kFrameNs;
    const bool after = s.tick_ns() > kStartNs + 20 * kFrameNs + 2'400'000;
    if (during) {
      EXPECT_TRUE(s.transition()) << s.seq();
    }
    if (after) {
      EXPECT_FALSE(s.transition()) << s.seq();
    }
    seen = seen || s.transition();
  }
  EXPECT_TRUE(seen);
  EXPECT_EQ(h.states_.back().transitions(), 1u);
  EXPECT_EQ(h.core().counters().records, 20u);  // the tracking commands
}

TEST(PlantNodeCore, MissedTicksAreCountedAndCoasted) {
  Harness h;
  Tick tick{.index = 0, .deadline_ns = kStartNs, .wake_ns = kStartNs, .skipped = 0};
  h.RunTick(tick);
  tick = {.index = 4, .deadline_ns = kStartNs + 4 * 2'380'952, .wake_ns = kStartNs + 4 * 2'380'952, .skipped = 3};
  h.RunTick(tick);
  EXPECT_EQ(h.core().counters().missed_deadlines, 3);
  EXPECT_EQ(h.states_.back().missed_deadlines(), 3u);
  EXPECT_EQ(h.core().controller().tick_count(), 5);
  EXPECT_EQ(h.states_.back().seq(), 4u);
}

// ---- commands from outside: a foreign writer on the domain, bad values, absurd numbers

constexpr double kOvershoot = 0.01;  // rad: the playout's overshoot of a 0.2 rad step target (5 %)

WriterId Writer(uint8_t id) {
  WriterId w{};
  w[0] = 0x01;
  w[1] = 0x0f;
  w[15] = id;
  return w;
}

TEST(PlantNodeCore, FollowsTheFirstWriterAndRejectsAnotherWhileItIsHeard) {
  Harness h;
  // the limiter at 95.8 Hz for 1 s; a foreign writer between its commands, numbered from 10^9,
  // with targets of its own
  constexpr int kCommands = 96;
  const int elbow = h.db().JointIndex("r_elbow");
  for (int k = 0; k < kCommands; ++k) {
    const int64_t t = kStartNs + 5'000'000 + k * kFrameNs;
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.2, t), t + 300'000);
    h.arrivals_.back().writer = Writer(1);
    h.Arrive(h.Command(1'000'000'000ull + k, msg::COMMAND_TRACKING, 1.2, t), t + 4'000'000);
    h.arrivals_.back().writer = Writer(2);
  }
  h.Run(kStartNs + 5'000'000 + kCommands * kFrameNs);
  const PlantCounters& c = h.core().counters();
  EXPECT_EQ(c.received, 2u * kCommands);
  EXPECT_EQ(c.foreign, static_cast<uint64_t>(kCommands));
  EXPECT_EQ(c.rejected, static_cast<uint64_t>(kCommands));
  EXPECT_EQ(c.lost, 0u);  // not 10^9: the foreign numbers never reach the sequence
  EXPECT_EQ(c.seq_restarts, 0u);
  EXPECT_EQ(c.writers, 1u);
  EXPECT_EQ(c.records, static_cast<uint64_t>(kCommands));
  EXPECT_EQ(h.core().followed_writer(), Writer(1));
  EXPECT_EQ(h.states_.back().command_seq(), static_cast<uint64_t>(kCommands - 1));
  EXPECT_EQ(h.states_.back().commands_rejected(), static_cast<uint64_t>(kCommands));
  // the reference never went towards the foreign target (beyond the playout's overshoot of a step)
  for (const msg::PlantState& s : h.states_) ASSERT_LE(s.reference()[elbow], 0.2 + kOvershoot) << s.seq();
}

TEST(PlantNodeCore, FollowsTheNextWriterOnceTheFollowedOneFellSilent) {
  Harness h;
  const int elbow = h.db().JointIndex("r_elbow");
  // the first limiter for 0.5 s, then silence (it died) while a second writer starts (the restarted
  // limiter, numbered from 0 again)
  int64_t t = kStartNs + 5'000'000;
  for (int k = 0; k < 48; ++k, t += kFrameNs) {
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.1, t), t + 300'000);
    h.arrivals_.back().writer = Writer(1);
  }
  // within the hold timeout (0.1 s) of the last command the second writer is foreign; after it, followed
  const int64_t hold_ns = static_cast<int64_t>(PlantConfig{}.hold_timeout * 1e9);
  for (int k = 0; k < 60; ++k, t += kFrameNs) {
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.3, t), t + 300'000);
    h.arrivals_.back().writer = Writer(2);
  }
  h.Run(t + 100'000'000);
  const PlantCounters& c = h.core().counters();
  uint64_t expected_foreign = 0;
  for (int k = 0; k < 60; ++k) expected_foreign += (k + 1) * kFrameNs <= hold_ns;  // since the last one heard
  EXPECT_GT(expected_foreign, 0u);
  EXPECT_EQ(c.foreign, expected_foreign);
  EXPECT_EQ(c.writers, 2u);
  EXPECT_EQ(c.lost, 0u);          // a new writer's numbers start afresh: no gap, no restart
  EXPECT_EQ(c.seq_restarts, 0u);
  EXPECT_EQ(h.core().followed_writer(), Writer(2));
  EXPECT_NEAR(h.states_.back().reference()[elbow], 0.3, 1e-3);
}

TEST(PlantNodeCore, WithExclusiveOwnershipANewWriterIsFollowedAtOnce) {
  Harness h;
  h.core().set_exclusive_ownership(true);
  int64_t t = kStartNs + 5'000'000;
  for (int k = 0; k < 20; ++k, t += kFrameNs) {
    h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.1, t), t + 300'000);
    h.arrivals_.back().writer = Writer(k < 10 ? 1 : 2);  // DDS handed ownership to the stronger writer
  }
  h.Run(t);
  EXPECT_EQ(h.core().counters().foreign, 0u);
  EXPECT_EQ(h.core().counters().writers, 2u);
  EXPECT_EQ(h.core().followed_writer(), Writer(2));
}

TEST(PlantNodeCore, RejectsNonFiniteAbsurdAndMalformedCommands) {
  Harness h;
  const int elbow = h.db().JointIndex("r_elbow");
  int64_t t = kStartNs + 5'000'000;
  uint64_t seq = 0;
  auto good = [&] {
    h.Arrive(h.Command(seq++, msg::COMMAND_TRACKING, 0.2, t), t + 300'000);
    t += kFrameNs;
  };
  auto bad = [&](auto spoil) {
    msg::JointCommand c = h.Command(seq++, msg::COMMAND_TRACKING, 0.2, t);
    spoil(c);
    h.Arrive(c, t + 300'000);
    t += kFrameNs;
  };
  for (int k = 0; k < 10; ++k) good();
  bad([&](msg::JointCommand& c) { c.position()[elbow] = std::nan(""); });
  good();
  bad([&](msg::JointCommand& c) { c.position()[3] = INFINITY; });
  good();
  bad([&](msg::JointCommand& c) { c.velocity()[5] = -INFINITY; });
  good();
  bad([&](msg::JointCommand& c) { c.position()[elbow] = 1e6; });  // a million radians
  good();
  bad([&](msg::JointCommand& c) { c.period_ns(0); });
  good();
  bad([&](msg::JointCommand& c) { c.period_ns(-5); });
  good();
  bad([&](msg::JointCommand& c) { c.period_ns(int64_t{1} << 62); });
  good();
  bad([&](msg::JointCommand& c) { c.status(7); });
  good();
  bad([&](msg::JointCommand& c) { c.num_joints(1000); });
  for (int k = 0; k < 10; ++k) good();
  h.Run(t + 50'000'000);
  const PlantCounters& c = h.core().counters();
  EXPECT_EQ(c.invalid, 9u);
  EXPECT_EQ(c.rejected, 9u);
  EXPECT_EQ(c.foreign, 0u);
  EXPECT_EQ(c.lost, 9u);  // each rejected one leaves a gap in the numbers applied
  EXPECT_EQ(c.records, seq - 9);
  for (const msg::PlantState& s : h.states_) {
    for (int j = 0; j < h.num_joints(); ++j) {
      ASSERT_TRUE(std::isfinite(s.reference()[j])) << s.seq() << " " << j;
      ASSERT_TRUE(std::isfinite(s.position()[j])) << s.seq() << " " << j;
    }
    ASSERT_LE(s.reference()[elbow], 0.2 + kOvershoot);
  }
}

TEST(PlantNodeCore, AnAbsurdJumpOfTheNumbersIsARestartNotLosses) {
  Harness h;
  int64_t t = kStartNs + 5'000'000;
  for (int k = 0; k < 10; ++k, t += kFrameNs) h.Arrive(h.Command(k, msg::COMMAND_TRACKING, 0.1, t), t + 300'000);
  // the followed writer's numbers jump to 10^9 (one frame later: at most kGapSlack + 5000 Hz x 10 ms)
  for (int k = 0; k < 10; ++k, t += kFrameNs) {
    h.Arrive(h.Command(1'000'000'000ull + k, msg::COMMAND_TRACKING, 0.1, t), t + 300'000);
  }
  // a real gap of 5 after it is counted
  t += 5 * kFrameNs;
  h.Arrive(h.Command(1'000'000'015ull, msg::COMMAND_TRACKING, 0.1, t), t + 300'000);
  // an older number and a duplicate: stale
  h.Arrive(h.Command(1'000'000'012ull, msg::COMMAND_TRACKING, 0.1, t), t + 400'000);
  h.Arrive(h.Command(1'000'000'015ull, msg::COMMAND_TRACKING, 0.1, t), t + 500'000);
  h.Run(t + 50'000'000);
  const PlantCounters& c = h.core().counters();
  EXPECT_EQ(c.seq_restarts, 1u);
  EXPECT_EQ(c.lost, 4u);  // 1'000'000'010-14, less 012 that came late
  EXPECT_EQ(c.stale, 2u);
  EXPECT_EQ(c.rejected, 2u);
  EXPECT_EQ(h.states_.back().command_seq(), 1'000'000'015ull);
}

}  // namespace
}  // namespace mimic::nodes
