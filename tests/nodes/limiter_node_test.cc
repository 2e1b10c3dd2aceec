// mimic-limiter's node class over real DDS: poses in, commands inside DB's limits out, the last
// command held when poses stop, a ramp without a jump when they return.
#include "nodes/limiter_node.h"

#include <cmath>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "nodes/handover_queue.h"

namespace mimic::nodes {
namespace {

constexpr int64_t kPeriodNs = 8'333'333;  // 120 Hz
constexpr int64_t kTimeoutNs = 10 * kNsPerSecond;

struct Received {
  msg::JointCommand command;
  int64_t receive_ns = 0;
};

class LimiterNodeTest : public testing::Test {
 protected:
  LimiterNodeTest() : db_(KinematicModel::Db()) {}

  LimiterNodeConfig Config(int domain) const {
    LimiterNodeConfig c;
    c.node.dds = {"shm", domain, "", "limiter-under-test"};
    c.node.status_period = 0;
    c.node.duration = 30.0;  // a bound; the test stops it earlier
    return c;
  }
  msg::BodyPose Pose(uint64_t seq, const std::vector<double>& q) const {
    msg::BodyPose p;
    p.seq(seq);
    p.source_seq(seq + 1000);
    const int64_t now = MonotonicNs();
    p.stamps().capture_ns(now - 900'000);
    p.stamps().publish_ns(now - 800'000);
    p.stamps().ik_start_ns(now - 700'000);
    p.stamps().ik_done_ns(now - 100'000);
    p.num_joints(static_cast<uint32_t>(db_.num_joints()));
    std::copy(q.begin(), q.end(), p.joint_angles().begin());
    p.status(msg::POSE_OK);
    return p;
  }
  // every command within DB's limits
  ::testing::AssertionResult InsideLimits(const msg::JointCommand& c) const {
    for (int j = 0; j < db_.num_joints(); ++j) {
      const Joint& jt = db_.joint(j);
      if (c.position()[j] < jt.lower || c.position()[j] > jt.upper || std::abs(c.velocity()[j]) > jt.velocity + 1e-9) {
        return ::testing::AssertionFailure() << jt.name << " command " << c.position()[j] << " at " << c.velocity()[j];
      }
    }
    return ::testing::AssertionSuccess();
  }

  const KinematicModel db_;
};

TEST_F(LimiterNodeTest, LimitsHoldsAndRampsBackOverDds) {
  constexpr int kDomain = 50;
  LimiterNode node(db_, Config(kDomain));
  Participant test({"shm", kDomain, "", "test"});
  auto queue = std::make_unique<HandoverQueue<Received, 4096>>();  // 2.6 MB: not on the stack
  auto& commands = *queue;
  Reader<JointCommandTopic> reader(test, [&](const msg::JointCommand& c, int64_t rx) { commands.Push({c, rx}); });
  Writer<BodyPoseTopic> poses(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // 1. one second of poses, the elbow asked beyond DB's limit
  const int elbow = db_.JointIndex("l_elbow");
  std::vector<double> q(db_.num_joints(), 0.0);
  uint64_t seq = 0;
  for (int k = 0; k < 120; ++k, ++seq) {
    q[elbow] = 3.0 * std::min(1.0, k / 60.0);  // ends 0.64 rad past the upper limit
    poses.Write(Pose(seq, q));
    SleepUntilNs(MonotonicNs() + kPeriodNs);
  }
  // 2. silence for half a second: the limiter holds
  SleepUntilNs(MonotonicNs() + 500'000'000);
  // 3. poses again, far away: the elbow at 0.3 rad, the waist pitched forward
  const int waist = db_.JointIndex("waist_pitch");
  q[elbow] = 0.3;
  q[waist] = 0.6;
  for (int k = 0; k < 120; ++k, ++seq) {
    poses.Write(Pose(seq, q));
    SleepUntilNs(MonotonicNs() + kPeriodNs);
  }
  SleepUntilNs(MonotonicNs() + 50'000'000);
  RequestStop();
  run.join();
  ClearStopRequest();

  int tracking = 0, holding = 0;
  bool saw_hold_after_tracking = false;
  const msg::JointCommand* prev = nullptr;
  std::vector<msg::JointCommand> all;
  while (const Received* r = commands.Front()) {
    all.push_back(r->command);
    commands.Pop();
  }
  ASSERT_GT(all.size(), 100u);
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c)) << "command " << c.seq();
    if (c.status() == msg::COMMAND_TRACKING) {
      ++tracking;
      EXPECT_EQ(c.source_seq(), c.pose_seq() + 1000);
      EXPECT_GE(c.stamps().limiter_done_ns(), c.stamps().ik_done_ns());
      EXPECT_GT(c.stamps().capture_ns(), 0);
    } else {
      ++holding;
      EXPECT_EQ(c.stamps().capture_ns(), 0);  // a held command has no capture behind it
      if (prev && prev->status() == msg::COMMAND_TRACKING) {
        saw_hold_after_tracking = true;
        // the last command, at rest
        for (int j = 0; j < db_.num_joints(); ++j) {
          EXPECT_EQ(c.position()[j], prev->position()[j]) << db_.joint(j).name;
          EXPECT_EQ(c.velocity()[j], 0.0);
        }
      }
    }
    if (prev && prev->status() == msg::COMMAND_HOLDING && c.status() == msg::COMMAND_TRACKING) {
      // the return: a small step from rest, no jump to the far-away pose
      const double dt = c.period_ns() * 1e-9;
      const double a = db_.joint(waist).acceleration;
      EXPECT_LE(std::abs(c.position()[waist] - prev->position()[waist]), a * dt * dt * 1.000001);
      EXPECT_LE(std::abs(c.velocity()[waist]), a * dt * 1.000001);
    }
    prev = &c;
  }
  EXPECT_TRUE(saw_hold_after_tracking);
  EXPECT_GT(tracking, 200);
  EXPECT_GT(holding, 10);
  EXPECT_NEAR(all.back().position()[waist], 0.6, 1e-9);  // caught up by the end
  EXPECT_GT(node.limiter().saturations()[elbow].position, 0u);
  EXPECT_EQ(node.held_commands(), static_cast<uint64_t>(holding));
}

TEST_F(LimiterNodeTest, SkipsFailedAndMalformedPosesAndStartsFromThePlant) {
  constexpr int kDomain = 51;
  LimiterNode node(db_, Config(kDomain));
  Participant test({"shm", kDomain, "", "test"});
  HandoverQueue<Received, 1024> commands;
  Reader<JointCommandTopic> reader(test, [&](const msg::JointCommand& c, int64_t rx) { commands.Push({c, rx}); });
  Writer<BodyPoseTopic> poses(test);
  Writer<PlantStateTopic> plant(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(plant.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // the plant stands with its knees bent
  const int knee = db_.JointIndex("r_knee");
  msg::PlantState state;
  state.num_joints(static_cast<uint32_t>(db_.num_joints()));
  state.reference()[knee] = 1.0;
  for (int k = 0; k < 20; ++k) {
    plant.Write(state);
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  std::vector<double> q(db_.num_joints(), 0.0);
  q[knee] = 1.0;
  msg::BodyPose failed = Pose(0, q);
  failed.status(msg::POSE_FAILED);
  msg::BodyPose short_pose = Pose(1, q);
  short_pose.num_joints(22);
  msg::BodyPose nan_pose = Pose(2, q);
  nan_pose.joint_angles()[knee] = NAN;
  for (const msg::BodyPose& p : {failed, short_pose, nan_pose}) {
    poses.Write(p);
    SleepUntilNs(MonotonicNs() + 50'000'000);
  }
  poses.Write(Pose(3, q));
  const int64_t deadline = MonotonicNs() + kTimeoutNs;
  while (!commands.Front() && MonotonicNs() < deadline) SleepUntilNs(MonotonicNs() + 5'000'000);
  RequestStop();
  run.join();
  ClearStopRequest();

  ASSERT_NE(commands.Front(), nullptr);
  const msg::JointCommand& first = commands.Front()->command;
  EXPECT_EQ(first.pose_seq(), 3u);  // the three bad poses made no command
  EXPECT_NEAR(first.position()[knee], 1.0, 1e-9);  // started from the plant's posture, not from zero
  // each bad pose was rejected, or (on a loaded machine) overwritten before the loop took it
  EXPECT_EQ(node.rejected() + node.dropped(), 3u);
  EXPECT_GE(node.rejected(), 1u);
}

}  // namespace
}  // namespace mimic::nodes
