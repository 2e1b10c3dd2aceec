// mimic-limiter's planned transitions (issue 8, item 2) over real DDS: the first pose, arms raised, is
// reached from the zero posture along a collision-free path (commands COMMAND_TRANSITION), then
// tracking resumes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "nodes/handover_queue.h"
#include "nodes/limiter_node.h"
#include "sim/planning/collision_checker.h"
#include "sim/planning/transition_planner.h"

namespace mimic::nodes {
namespace {

constexpr int64_t kPeriodNs = 8'333'333;  // 120 Hz
constexpr int64_t kTimeoutNs = 10 * kNsPerSecond;

struct Received {
  msg::JointCommand command;
  int64_t receive_ns = 0;
};

msg::BodyPose Pose(const KinematicModel& db, uint64_t seq, const std::vector<double>& q) {
  msg::BodyPose p;
  p.seq(seq);
  p.source_seq(seq + 1000);
  const int64_t now = MonotonicNs();
  p.stamps().capture_ns(now - 900'000);
  p.stamps().ik_done_ns(now - 100'000);
  p.num_joints(static_cast<uint32_t>(db.num_joints()));
  std::copy(q.begin(), q.end(), p.joint_angles().begin());
  p.status(msg::POSE_OK);
  return p;
}

TEST(LimiterTransitionTest, FirstPoseWithArmsRaisedIsReachedAlongACollisionFreePath) {
  constexpr int kDomain = 63;
  const KinematicModel db = KinematicModel::Db();
  LimiterNodeConfig config;
  config.node.dds = {"shm", kDomain, "", "limiter-under-test"};
  config.node.status_period = 0;
  config.node.duration = 30.0;
  config.start_from_plant = false;  // from DB's zero
  config.transitions = true;
  LimiterNode node(db, config);
  Participant test({"shm", kDomain, "", "test"});
  auto queue = std::make_unique<HandoverQueue<Received, 4096>>();
  auto& commands = *queue;
  Reader<JointCommandTopic> reader(test, [&](const msg::JointCommand& c, int64_t rx) { commands.Push({c, rx}); });
  Writer<BodyPoseTopic> poses(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // both arms raised: shoulders flexed 150 deg (DB's limit), elbows bent; of a few such postures the
  // first whose straight line from zero is in contact somewhere (the planner must go around), else
  // the first free one
  CollisionChecker checker(db);
  auto line_contacts = [&](const std::vector<double>& goal) {
    int n = 0;
    for (int k = 0; k <= 200; ++k) {
      std::vector<double> q(goal);
      for (double& v : q) v *= k / 200.0;
      if (!checker.IsFree(q.data(), 0.0)) ++n;
    }
    return n;
  };
  std::vector<double> target;
  int contacts_on_line = 0;
  for (double abd : {0.0, 0.6, 1.2}) {
    for (double rot : {0.0, -1.0, 1.3, -0.5, 0.7}) {
      for (double elbow : {1.57, 2.3, 2.0}) {
        std::vector<double> g(db.num_joints(), 0.0);
        for (const std::string s : {"l_", "r_"}) {
          g[db.JointIndex(s + "shoulder_flex")] = 150.0 * M_PI / 180.0;
          g[db.JointIndex(s + "shoulder_abd")] = abd;
          g[db.JointIndex(s + "shoulder_rot")] = rot;
          g[db.JointIndex(s + "elbow")] = elbow;
        }
        for (int j = 0; j < db.num_joints(); ++j) g[j] = std::clamp(g[j], db.joint(j).lower, db.joint(j).upper);
        if (!checker.IsFree(g.data(), 0.02)) continue;
        const int n = line_contacts(g);
        if (target.empty() || (contacts_on_line == 0 && n > 0)) {
          target = g;
          contacts_on_line = n;
        }
      }
    }
  }
  ASSERT_FALSE(target.empty());
  const int line_contact_states = contacts_on_line;
  std::printf("target: shoulder flex %.3f abd %.3f rot %.3f, elbow %.3f rad\n",
              target[db.JointIndex("l_shoulder_flex")], target[db.JointIndex("l_shoulder_abd")],
              target[db.JointIndex("l_shoulder_rot")], target[db.JointIndex("l_elbow")]);

  // 3 s of poses at 120 Hz: the arms raised, then (after 2 s) the left elbow slowly straightening
  const int l_elbow = db.JointIndex("l_elbow");
  std::vector<double> q = target;
  for (uint64_t seq = 0; seq < 360; ++seq) {
    if (seq >= 240) q[l_elbow] = target[l_elbow] - 0.004 * static_cast<double>(seq - 239);
    poses.Write(Pose(db, seq, q));
    SleepUntilNs(MonotonicNs() + kPeriodNs);
  }
  SleepUntilNs(MonotonicNs() + 100'000'000);
  RequestStop();
  run.join();
  ClearStopRequest();

  std::vector<msg::JointCommand> all;
  while (const Received* r = commands.Front()) {
    all.push_back(r->command);
    commands.Pop();
  }
  ASSERT_GT(all.size(), 100u);
  EXPECT_EQ(all.front().status(), msg::COMMAND_TRANSITION);
  int transition = 0, tracking = 0, other = 0, contacts = 0;
  bool tracking_before_transition_end = false;
  double max_step_ratio = 0.0;
  const msg::JointCommand* prev = nullptr;
  for (const msg::JointCommand& c : all) {
    for (int j = 0; j < db.num_joints(); ++j) {
      const Joint& jt = db.joint(j);
      ASSERT_GE(c.position()[j], jt.lower) << jt.name << " command " << c.seq();
      ASSERT_LE(c.position()[j], jt.upper) << jt.name << " command " << c.seq();
      ASSERT_LE(std::abs(c.velocity()[j]), jt.velocity + 1e-9) << jt.name << " command " << c.seq();
    }
    if (!checker.IsFree(c.position().data(), 0.0)) ++contacts;
    if (c.status() == msg::COMMAND_TRANSITION) {
      ++transition;
      if (tracking > 0) tracking_before_transition_end = true;
      EXPECT_EQ(c.stamps().capture_ns(), 0);
      if (prev) {  // successive samples within DB's velocity limits over the command period
        const double dt = c.period_ns() * 1e-9;
        for (int j = 0; j < db.num_joints(); ++j) {
          max_step_ratio =
              std::max(max_step_ratio, std::abs(c.position()[j] - prev->position()[j]) / (db.joint(j).velocity * dt));
        }
      }
    } else if (c.status() == msg::COMMAND_TRACKING) {
      ++tracking;
    } else {
      ++other;  // held: only after the poses stopped (the end of the test)
      EXPECT_EQ(c.status(), msg::COMMAND_HOLDING);
      if (prev) {
        EXPECT_NE(prev->status(), msg::COMMAND_TRANSITION);
      }
    }
    prev = &c;
  }
  // the last transition sample is the target
  const auto last_transition = std::find_if(all.rbegin(), all.rend(), [](const msg::JointCommand& c) {
    return c.status() == msg::COMMAND_TRANSITION;
  });
  ASSERT_NE(last_transition, all.rend());
  for (int j = 0; j < db.num_joints(); ++j) {
    EXPECT_NEAR(last_transition->position()[j], target[j], 1e-9) << db.joint(j).name;
    EXPECT_EQ(last_transition->velocity()[j], 0.0);
  }
  std::printf("transition: %d commands (%.3f s), %d tracking, %d other; straight line from zero: %d of 201 states "
              "in contact; transition commands in contact: %d; largest step %.3f of the velocity limit\n",
              transition, transition * kPeriodNs * 1e-9, tracking, other, line_contact_states, contacts, max_step_ratio);
  EXPECT_EQ(contacts, 0);
  EXPECT_GT(transition, 20);  // a real motion: more than 0.17 s
  EXPECT_FALSE(tracking_before_transition_end);
  EXPECT_GT(tracking, 100);  // tracking resumed
  EXPECT_LE(other, 10);  // the hold after the last pose
  EXPECT_LE(max_step_ratio, 1.0 + 1e-6);
  EXPECT_EQ(node.transitions(), 1u);
  EXPECT_EQ(node.transition_failures(), 0u);
  EXPECT_NEAR(all.back().position()[l_elbow], q[l_elbow], 1e-9);  // tracks the moving elbow
}


// A jump in the stream whose straight line collides: the limiter goes around it, then tracks again.
TEST(LimiterTransitionTest, AJumpWhoseStraightLineCollidesIsReachedAlongACollisionFreePath) {
  constexpr int kDomain = 64;
  const KinematicModel db = KinematicModel::Db();
  // two random valid postures (seeded) whose straight line is in contact at margin 0
  TransitionPlanner planner(db);
  CollisionChecker checker(db);
  std::mt19937 rng(7);
  auto random_posture = [&] {
    Eigen::VectorXd q(db.num_joints());
    for (int j = 0; j < db.num_joints(); ++j) {
      q[j] = std::uniform_real_distribution<double>(db.joint(j).lower, db.joint(j).upper)(rng);
    }
    return q;
  };
  auto contacts_on_line = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
    int n = 0;
    for (int k = 0; k <= 400; ++k) {
      const Eigen::VectorXd q = a + (b - a) * (k / 400.0);
      if (!checker.IsFree(q.data(), 0.0)) ++n;
    }
    return n;
  };
  Eigen::VectorXd a, b;
  int line_contacts = 0;
  for (int attempt = 0; attempt < 2000 && line_contacts == 0; ++attempt) {
    a = random_posture();
    b = random_posture();
    if (!checker.IsFree(a.data(), 0.02) || !checker.IsFree(b.data(), 0.02)) continue;
    if (!planner.IsMotionValid(Eigen::VectorXd::Zero(db.num_joints()), a)) continue;  // zero -> a: a line
    line_contacts = contacts_on_line(a, b);
  }
  ASSERT_GT(line_contacts, 0) << "no colliding pair found";

  LimiterNodeConfig config;
  config.node.dds = {"shm", kDomain, "", "limiter-under-test"};
  config.node.status_period = 0;
  config.node.duration = 30.0;
  config.start_from_plant = false;
  config.transitions = true;
  config.limiter.wrists = NonMocapRule::kFromPose;  // every joint from the pose: the random postures as they are
  config.limiter.eyes = NonMocapRule::kFromPose;
  LimiterNode node(db, config);
  Participant test({"shm", kDomain, "", "test"});
  auto queue = std::make_unique<HandoverQueue<Received, 4096>>();
  auto& commands = *queue;
  Reader<JointCommandTopic> reader(test, [&](const msg::JointCommand& c, int64_t rx) { commands.Push({c, rx}); });
  Writer<BodyPoseTopic> poses(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  // 2 s at a, then 3 s at b
  std::vector<double> qa(a.data(), a.data() + a.size()), qb(b.data(), b.data() + b.size());
  for (uint64_t seq = 0; seq < 600; ++seq) {
    poses.Write(Pose(db, seq, seq < 240 ? qa : qb));
    SleepUntilNs(MonotonicNs() + kPeriodNs);
  }
  SleepUntilNs(MonotonicNs() + 50'000'000);
  RequestStop();
  run.join();
  ClearStopRequest();

  std::vector<msg::JointCommand> all;
  while (const Received* r = commands.Front()) {
    all.push_back(r->command);
    commands.Pop();
  }
  int transition = 0, contacts = 0, tracking_after = 0;
  bool in_second = false;
  uint8_t prev_status = msg::COMMAND_TRACKING;
  int transition_runs = 0;
  for (const msg::JointCommand& c : all) {
    for (int j = 0; j < db.num_joints(); ++j) {
      ASSERT_GE(c.position()[j], db.joint(j).lower);
      ASSERT_LE(c.position()[j], db.joint(j).upper);
    }
    if (!checker.IsFree(c.position().data(), 0.0)) ++contacts;
    if (c.status() == msg::COMMAND_TRANSITION) {
      ++transition;
      if (prev_status != msg::COMMAND_TRANSITION) ++transition_runs;
      in_second = transition_runs == 2;
    } else if (in_second && c.status() == msg::COMMAND_TRACKING) {
      ++tracking_after;
    }
    prev_status = c.status();
  }
  std::printf("jump: straight line a -> b: %d of 401 states in contact; %d transitions (%d commands), %d commands "
              "in contact; %d tracking after the second\n",
              line_contacts, transition_runs, transition, contacts, tracking_after);
  EXPECT_EQ(contacts, 0);
  EXPECT_EQ(node.transitions(), 2u);
  EXPECT_EQ(transition_runs, 2);
  EXPECT_EQ(node.transition_failures(), 0u);
  EXPECT_GT(tracking_after, 50);
  for (int j = 0; j < db.num_joints(); ++j) EXPECT_NEAR(all.back().position()[j], b[j], 1e-9) << db.joint(j).name;
}

}  // namespace
}  // namespace mimic::nodes
