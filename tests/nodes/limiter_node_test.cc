// mimic-limiter's node class over real DDS, thin: poses in, commands out carrying the poses' stamps
// and limiter_done_ns, inside DB's limits, and the held command once the poses stop. The logic is
// tested on a made-up clock in limiter_core_test.cc.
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

TEST(LimiterNodeTest, PosesInCommandsOutThenAHeldCommandOverDds) {
  constexpr int kDomain = 50;
  const KinematicModel db = KinematicModel::Db();
  LimiterNodeConfig config;
  config.node.dds = {"shm", kDomain, "", "limiter-under-test"};
  config.node.status_period = 0;
  config.node.duration = 30.0;  // a bound; the test stops it earlier
  config.start_from_plant = false;
  LimiterNode node(db, config);
  Participant test({"shm", kDomain, "", "test"});
  auto queue = std::make_unique<HandoverQueue<msg::JointCommand, 1024>>();
  auto& commands = *queue;
  Reader<JointCommandTopic> reader(test, [&](const msg::JointCommand& c, int64_t) { commands.Push(c); });
  Writer<BodyPoseTopic> poses(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // 60 poses at 120 Hz, the elbow moving slowly
  const int elbow = db.JointIndex("l_elbow");
  std::vector<double> q(db.num_joints(), 0.0);
  const int64_t start = MonotonicNs();
  for (int k = 0; k < 60; ++k) {
    SleepUntilNs(start + k * kPeriodNs);  // the producer's pace
    q[elbow] = 0.3 + 0.002 * k;
    msg::BodyPose p;
    p.seq(static_cast<uint64_t>(k));
    p.source_seq(static_cast<uint64_t>(k) + 1000);
    const int64_t now = MonotonicNs();
    p.stamps().capture_ns(now - 900'000);
    p.stamps().ik_done_ns(now - 100'000);
    p.num_joints(static_cast<uint32_t>(db.num_joints()));
    std::copy(q.begin(), q.end(), p.joint_angles().begin());
    p.status(msg::POSE_OK);
    poses.Write(p);
  }
  // then silence: wait for the held command (an event, with a deadline)
  std::vector<msg::JointCommand> all;
  const int64_t deadline = MonotonicNs() + kTimeoutNs;
  bool held = false;
  while (!held && MonotonicNs() < deadline) {
    while (const msg::JointCommand* c = commands.Front()) {
      all.push_back(*c);
      held = held || c->status() == msg::COMMAND_HOLDING;
      commands.Pop();
    }
    if (!held) SleepUntilNs(MonotonicNs() + 2'000'000);
  }
  RequestStop();
  run.join();
  ClearStopRequest();

  ASSERT_TRUE(held) << "no held command after the poses stopped";
  int tracking = 0;
  uint64_t last_pose = 0;
  for (const msg::JointCommand& c : all) {
    for (int j = 0; j < db.num_joints(); ++j) {
      const Joint& jt = db.joint(j);
      ASSERT_GE(c.position()[j], jt.lower);
      ASSERT_LE(c.position()[j], jt.upper);
      ASSERT_LE(std::abs(c.velocity()[j]), jt.velocity + 1e-9);
    }
    EXPECT_GT(c.stamps().limiter_done_ns(), 0);
    if (c.status() != msg::COMMAND_TRACKING) continue;
    ++tracking;
    EXPECT_EQ(c.source_seq(), c.pose_seq() + 1000);
    EXPECT_GE(c.stamps().limiter_done_ns(), c.stamps().ik_done_ns());
    if (tracking > 1) {
      EXPECT_GT(c.pose_seq(), last_pose);
    }
    last_pose = c.pose_seq();
  }
  EXPECT_GT(tracking, 0);
  EXPECT_EQ(all.back().status(), msg::COMMAND_HOLDING);
  EXPECT_LE(all.size(), node.commands());
  // no pose made two commands, and the last pose was tracked
  EXPECT_LE(node.commands() - node.held_commands() + node.dropped(), 60u);
  EXPECT_EQ(last_pose, 59u);
}

}  // namespace
}  // namespace mimic::nodes
