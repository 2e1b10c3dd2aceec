// The plant's tick path allocates nothing after warm-up: PdPlant::Tick (MuJoCo), PlantController::Tick
// with commands (playout and PD), and the node core's Step with every kind of command (tracking,
// held, transition, wrong size, a seq gap, targets outside the limits, several in one tick, missed
// ticks), counting every heap allocation of the process (tests/allocation_counter.h: operator new
// and malloc, which MuJoCo and Eigen use).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nodes/plant_core.h"
#include "tests/allocation_counter.h"
#include "tests/sim/fake_tick_clock.h"

namespace mimic::nodes {
namespace {

constexpr int kTicks = 2000;

TEST(PlantAllocation, PdPlantTickAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  PdPlant plant(db);
  const int n = db.num_joints();
  std::vector<double> q(n, 0.0), qd(n, 0.0);
  const int elbow = db.JointIndex("l_elbow");
  plant.Tick(q, qd);  // warm-up
  alloc_counter::StartCounting();
  for (int t = 0; t < kTicks; ++t) {
    q[elbow] = 0.5 * (1 - std::cos(t * 0.01));
    qd[elbow] = 0.5 * std::sin(t * 0.01) * 0.01 * 420;
    plant.Tick(q, qd);
    if (t % 100 == 99) plant.Coast(2);
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(plant.PositionNow(elbow), 0.0);  // it did move
}

TEST(PlantAllocation, PlantControllerTickAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  PlantController plant(db);
  const int n = db.num_joints();
  std::vector<double> q(n, 0.0);
  const int shoulder = db.JointIndex("r_shoulder_abd"), knee = db.JointIndex("l_knee");
  plant.AddTarget(q, 0.01);
  plant.Tick();  // warm-up
  int clamped = 0;
  alloc_counter::StartCounting();
  for (int t = 0; t < kTicks; ++t) {
    if (t % 4 == 0 && (t / 400) % 2 == 0) {  // commands, then silence (the hold), in turn
      q[shoulder] = 0.6 * (1 - std::cos(t * 0.005));
      q[knee] = t % 40 == 0 ? -1.0 : 0.3;  // now and then outside DB's limits
      plant.AddTarget(q, 1.0 / 105.0, &clamped, t % 8 != 0);
    }
    plant.Tick(t % 97 == 0 ? 3 : 1);
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(plant.position()[shoulder], 0.0);
}

TEST(PlantAllocation, TheNodeCoresStepAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  FakeTickClock clock(1'000'000'000);
  PlantNodeCore core(db, PlantConfig{}, clock);
  TickScheduler scheduler(clock, 420);
  scheduler.Start(clock.NowNs());
  const int n = db.num_joints();
  // the commands, made before counting: a run of tracking commands with every kind mixed in
  std::vector<PlantCommand> commands(kTicks / 4);
  const int elbow = db.JointIndex("r_elbow");
  for (size_t k = 0; k < commands.size(); ++k) {
    msg::JointCommand& c = commands[k].command;
    c.num_joints(k % 50 == 7 ? 3 : static_cast<uint32_t>(n));
    c.seq(k + (k > 200 ? 2 : 0));  // a gap of two after command 200
    c.period_ns(9'523'809);
    c.status(k % 30 == 5 ? msg::COMMAND_HOLDING : k > 300 && k < 320 ? msg::COMMAND_TRANSITION : msg::COMMAND_TRACKING);
    c.position()[elbow] = k % 60 == 11 ? 4.0 : 0.4 * (1 - std::cos(0.02 * static_cast<double>(k)));
    if (k % 70 == 13) c.position()[elbow] = std::nan("");  // rejected as invalid
    if (k % 90 == 17) commands[k].writer[15] = 1;          // from a foreign writer: rejected
    msg::StageStamps s;
    s.capture_ns(1);
    c.stamps(s);
  }
  std::vector<PlantCommand> batch;
  batch.reserve(8);
  auto run = [&](int ticks, size_t& next) {
    for (int t = 0; t < ticks; ++t) {
      Tick tick = scheduler.Next();
      if (t % 131 == 130) tick.skipped = 2;
      batch.clear();
      const size_t take = t % 16 == 3 ? 3 : t % 4 == 0 ? 1 : 0;  // now and then three at once
      for (size_t i = 0; i < take && next < commands.size(); ++i) {
        commands[next].receive_ns = clock.NowNs();
        batch.push_back(commands[next++]);
      }
      const PlantTickOutput out = core.Step(tick, batch);
      ASSERT_NE(out.state, nullptr);
    }
  };
  size_t next = 0;
  run(20, next);  // warm-up
  alloc_counter::StartCounting();
  run(kTicks - 20, next);
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  // every branch was taken
  const PlantCounters& counters = core.counters();
  EXPECT_GT(counters.rejected, 0u);
  EXPECT_GT(counters.foreign, 0u);
  EXPECT_GT(counters.invalid, 0u);
  EXPECT_GT(counters.clamped, 0u);
  EXPECT_EQ(counters.lost, 2u + counters.rejected);  // the gap, and the rejected commands (seq not taken)
  EXPECT_GT(counters.records, 100u);
  EXPECT_GT(counters.transitions, 0u);
  EXPECT_GT(counters.missed_deadlines, 0);
}

}  // namespace
}  // namespace mimic::nodes
