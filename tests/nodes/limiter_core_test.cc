// LimiterCore, the limiter node's logic without DDS, on a made-up clock (no sleeps): limits, hold
// and ramp, rejected and out-of-order poses, seq gaps, start from the plant, preview, the jump rule,
// planned transitions, and the self-collision guard.
#include "nodes/limiter_core.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "nodes/clock.h"

namespace mimic::nodes {
namespace {

namespace msg = mimic_msgs::msg;

constexpr int64_t kPeriodNs = 8'333'333;  // 120 Hz
constexpr double kPeriod = kPeriodNs * 1e-9;
constexpr int64_t kStartNs = 5 * kNsPerSecond;  // the made-up clock's origin

class LimiterCoreTest : public testing::Test {
 protected:
  LimiterCoreTest() : db_(KinematicModel::Db()) {}

  LimiterCoreConfig Config() const {
    LimiterCoreConfig c;
    c.limiter.nominal_period = kPeriod;
    return c;
  }
  msg::BodyPose Pose(uint64_t seq, const std::vector<double>& q, int64_t capture_ns) const {
    msg::BodyPose p;
    p.seq(seq);
    p.source_seq(seq + 1000);
    p.stamps().capture_ns(capture_ns);
    p.stamps().publish_ns(capture_ns + 100'000);
    p.stamps().ik_start_ns(capture_ns + 200'000);
    p.stamps().ik_done_ns(capture_ns + 800'000);
    p.num_joints(static_cast<uint32_t>(db_.num_joints()));
    std::copy(q.begin(), q.end(), p.joint_angles().begin());
    p.status(msg::POSE_OK);
    return p;
  }
  std::vector<double> Zero() const { return std::vector<double>(db_.num_joints(), 0.0); }
  // every command within DB's position and velocity limits, and, against the previous command of
  // the same kind of motion, within the acceleration limit
  ::testing::AssertionResult InsideLimits(const msg::JointCommand& c, const msg::JointCommand* prev) const {
    for (int j = 0; j < db_.num_joints(); ++j) {
      const Joint& jt = db_.joint(j);
      if (c.position()[j] < jt.lower || c.position()[j] > jt.upper || std::abs(c.velocity()[j]) > jt.velocity + 1e-9) {
        return ::testing::AssertionFailure() << jt.name << " command " << c.position()[j] << " at " << c.velocity()[j];
      }
      if (prev && c.status() == msg::COMMAND_TRACKING && prev->status() != msg::COMMAND_TRANSITION) {
        const double dt = c.period_ns() * 1e-9;
        const double a = std::abs(c.velocity()[j] - prev->velocity()[j]) / dt;
        if (a > jt.acceleration * (1 + 1e-9) + 1e-9) {
          return ::testing::AssertionFailure() << jt.name << " acceleration " << a << " at command " << c.seq();
        }
      }
    }
    return ::testing::AssertionSuccess();
  }
  // Runs the core over `poses` (one per period from kStartNs, nullptr: none that period), with idle
  // steps every 10 ms in between as the node makes them; returns every command.
  std::vector<msg::JointCommand> Run(LimiterCore& core, const std::vector<const msg::BodyPose*>& poses,
                                     int64_t extra_ns = 0) const {
    std::vector<msg::JointCommand> out;
    msg::JointCommand c;
    const int64_t end = kStartNs + static_cast<int64_t>(poses.size()) * kPeriodNs + extra_ns;
    int64_t now = kStartNs, next_idle = kStartNs;
    size_t k = 0;
    while (now < end) {
      const int64_t next_pose = k < poses.size() ? kStartNs + static_cast<int64_t>(k) * kPeriodNs : INT64_MAX;
      now = std::min({next_pose, next_idle, core.transitioning() ? core.next_step_ns(now) : INT64_MAX});
      if (now >= end) break;
      const msg::BodyPose* pose = nullptr;
      if (now == next_pose) pose = poses[k++];
      if (now == next_idle) next_idle += 10'000'000;
      if (core.Step(now, pose, c)) out.push_back(c);
      if (pose && core.transitioning() && core.next_step_ns(now) <= now && core.Step(now, nullptr, c)) out.push_back(c);
    }
    return out;
  }

  const KinematicModel db_;
};

TEST_F(LimiterCoreTest, LimitsHoldsAndRampsBack) {
  LimiterCoreConfig config = Config();
  config.start_from_plant = false;
  LimiterCore core(db_, config);
  const int elbow = db_.JointIndex("l_elbow");
  const int waist = db_.JointIndex("waist_pitch");
  std::vector<msg::BodyPose> store;
  store.reserve(400);
  std::vector<const msg::BodyPose*> poses;
  std::vector<double> q = Zero();
  uint64_t seq = 0;
  // 1. one second of poses, the elbow asked beyond DB's limit; 2. half a second of silence;
  // 3. poses again, far away: the elbow at 0.3 rad, the waist pitched forward
  for (int k = 0; k < 120; ++k) {
    q[elbow] = 3.0 * std::min(1.0, k / 60.0);  // ends 0.64 rad past the upper limit
    store.push_back(Pose(seq++, q, kStartNs + k * kPeriodNs));
    poses.push_back(&store.back());
  }
  for (int k = 0; k < 60; ++k) poses.push_back(nullptr);
  q[elbow] = 0.3;
  q[waist] = 0.6;
  for (int k = 180; k < 300; ++k) {
    store.push_back(Pose(seq++, q, kStartNs + k * kPeriodNs));
    poses.push_back(&store.back());
  }
  const std::vector<msg::JointCommand> all = Run(core, poses, 50'000'000);

  int tracking = 0, holding = 0;
  bool saw_hold_after_tracking = false, saw_return = false;
  const msg::JointCommand* prev = nullptr;
  ASSERT_GT(all.size(), 200u);
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c, prev)) << "command " << c.seq();
    if (c.status() == msg::COMMAND_TRACKING) {
      ++tracking;
      EXPECT_EQ(c.source_seq(), c.pose_seq() + 1000);
      EXPECT_GT(c.stamps().capture_ns(), 0);
      EXPECT_EQ(c.stamps().ik_done_ns(), c.stamps().capture_ns() + 800'000);  // the pose's stamps
    } else {
      ASSERT_EQ(c.status(), msg::COMMAND_HOLDING);
      ++holding;
      EXPECT_EQ(c.stamps().capture_ns(), 0);  // a held command has no capture behind it
      if (prev && prev->status() == msg::COMMAND_TRACKING) {
        saw_hold_after_tracking = true;
        for (int j = 0; j < db_.num_joints(); ++j) {  // the last command, at rest
          EXPECT_EQ(c.position()[j], prev->position()[j]) << db_.joint(j).name;
          EXPECT_EQ(c.velocity()[j], 0.0);
        }
      }
    }
    if (prev && prev->status() == msg::COMMAND_HOLDING && c.status() == msg::COMMAND_TRACKING) {
      // the return: a small step from rest, no jump to the far-away pose
      saw_return = true;
      const double dt = c.period_ns() * 1e-9;
      const double a = db_.joint(waist).acceleration;
      EXPECT_LE(std::abs(c.position()[waist] - prev->position()[waist]), a * dt * dt * 1.000001);
      EXPECT_LE(std::abs(c.velocity()[waist]), a * dt * 1.000001);
    }
    prev = &c;
  }
  EXPECT_TRUE(saw_hold_after_tracking);
  EXPECT_TRUE(saw_return);
  EXPECT_EQ(tracking, 240);
  // holding from 0.1 s after the last pose every 20 ms until the poses return (0.4 s): 20 commands
  EXPECT_GE(holding, 19);
  EXPECT_LE(holding, 21);
  EXPECT_NEAR(all.back().position()[waist], 0.6, 1e-9);  // caught up by the end
  EXPECT_NEAR(all.back().position()[elbow], 0.3, 1e-9);
  EXPECT_GT(core.limiter().saturations()[elbow].position, 0u);
  EXPECT_EQ(core.held_commands(), static_cast<uint64_t>(holding));
  EXPECT_EQ(core.dropped(), 0u);
}

TEST_F(LimiterCoreTest, SkipsFailedMalformedAndOutOfOrderPosesAndCountsGaps) {
  LimiterCore core(db_, Config());
  const int knee = db_.JointIndex("r_knee");
  msg::JointCommand c;
  // the plant stands with its knees bent: the first command starts there, not at zero
  msg::PlantState state;
  state.num_joints(static_cast<uint32_t>(db_.num_joints()));
  state.reference()[knee] = 1.0;
  EXPECT_TRUE(core.wants_plant_state());
  EXPECT_TRUE(core.OnPlantState(state));
  std::vector<double> q = Zero();
  q[knee] = 1.0;
  int64_t t = kStartNs;
  msg::BodyPose failed = Pose(0, q, t);
  failed.status(msg::POSE_FAILED);
  msg::BodyPose short_pose = Pose(1, q, t);
  short_pose.num_joints(22);
  msg::BodyPose nan_pose = Pose(2, q, t);
  nan_pose.joint_angles()[knee] = NAN;
  msg::BodyPose inf_pose = Pose(3, q, t);
  inf_pose.joint_angles()[knee] = INFINITY;
  for (const msg::BodyPose& p : {failed, short_pose, nan_pose, inf_pose}) {
    EXPECT_FALSE(core.Step(t, &p, c));
    t += kPeriodNs;
  }
  EXPECT_EQ(core.rejected(), 4u);
  EXPECT_EQ(core.commands(), 0u);

  const msg::BodyPose good = Pose(4, q, t);
  ASSERT_TRUE(core.Step(t, &good, c));
  EXPECT_EQ(c.pose_seq(), 4u);
  EXPECT_EQ(c.status(), msg::COMMAND_TRACKING);
  EXPECT_NEAR(c.position()[knee], 1.0, 1e-12);  // from the plant's posture, not from zero
  EXPECT_FALSE(core.wants_plant_state());
  EXPECT_FALSE(core.OnPlantState(state));  // too late

  // a pose captured before the last one (reordered on the way), and a repeated stamp
  const msg::BodyPose older = Pose(5, q, t - kPeriodNs);
  EXPECT_FALSE(core.Step(t + 1, &older, c));
  const msg::BodyPose same = Pose(6, q, t);
  EXPECT_FALSE(core.Step(t + 2, &same, c));
  EXPECT_EQ(core.out_of_order(), 2u);
  // seq 7..9 lost: counted as dropped, and the pose is tracked
  t += kPeriodNs;
  const msg::BodyPose after_gap = Pose(10, q, t);
  ASSERT_TRUE(core.Step(t, &after_gap, c));
  EXPECT_EQ(core.dropped(), 3u);
  // seq 9 after 10 (reordered on the way, its stamp later): stale by its number, not tracked, and
  // no longer counted lost
  const msg::BodyPose late = Pose(9, q, t + 1);
  EXPECT_FALSE(core.Step(t + 1, &late, c));
  EXPECT_EQ(core.out_of_order(), 3u);
  EXPECT_EQ(core.dropped(), 2u);
  // the upstream restarts (seq 0 again): no drop, a restart
  t += kPeriodNs;
  const msg::BodyPose restarted = Pose(0, q, t);
  ASSERT_TRUE(core.Step(t, &restarted, c));
  EXPECT_EQ(core.restarts(), 1u);
  EXPECT_EQ(core.dropped(), 2u);
  EXPECT_EQ(core.rejected(), 4u);
}

TEST_F(LimiterCoreTest, PreviewCommandsThePoseThatLiesThePreviewBehindWithItsStamps) {
  LimiterCoreConfig config = Config();
  config.start_from_plant = false;
  config.limiter.preview = 0.1;  // 12 periods at 120 Hz
  LimiterCore core(db_, config);
  const int elbow = db_.JointIndex("r_elbow");
  msg::JointCommand c;
  std::vector<double> q = Zero();
  int first = -1;
  for (int k = 0; k < 100; ++k) {
    q[elbow] = 0.5 + 0.3 * std::sin(2.0 * k * kPeriod);  // slow: inside DB's limits
    const msg::BodyPose p = Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs);
    const bool made = core.Step(p.stamps().capture_ns(), &p, c);
    if (!made) {
      EXPECT_LT(k, 12) << "a preview run makes no command only while it fills";
      continue;
    }
    if (first < 0) first = k;
    EXPECT_EQ(c.pose_seq(), static_cast<uint64_t>(k - 12));
    EXPECT_EQ(c.stamps().capture_ns(), kStartNs + (k - 12) * kPeriodNs);
  }
  EXPECT_EQ(first, 12);
  // at the end the command is the target of 12 poses before, exactly (a motion within the limits)
  EXPECT_NEAR(c.position()[elbow], 0.5 + 0.3 * std::sin(2.0 * 87 * kPeriod), 1e-9);
}

// A fast stroke (a joint accelerating over frames to 0.3 rad per frame, 36 rad/s) is motion: tracked
// through the rate limits, no transition. A jump of the same size out of rest is planned around.
TEST_F(LimiterCoreTest, FastMotionIsTrackedAJumpIsPlanned) {
  LimiterCoreConfig config = Config();
  config.transitions = true;
  config.start_from_plant = false;
  const int elbow = db_.JointIndex("r_elbow");
  const int flex = db_.JointIndex("r_shoulder_flex");
  {
    LimiterCore core(db_, config);
    std::vector<msg::BodyPose> store;
    std::vector<const msg::BodyPose*> poses;
    std::vector<double> q = Zero();
    q[flex] = 0.5;
    double v = 0.0;  // rad per frame
    for (int k = 0; k < 240; ++k) {
      if (k >= 60 && k < 66) v += 0.05;  // up to 0.3 rad per frame
      if (k >= 66 && k < 72) v -= 0.05;
      q[elbow] = std::clamp(q[elbow] + v, 0.0, 2.3);
      store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
    }
    for (const msg::BodyPose& p : store) poses.push_back(&p);
    const std::vector<msg::JointCommand> all = Run(core, poses);
    EXPECT_EQ(core.transitions(), 1u) << "only the first pose's";
    const msg::JointCommand* prev = nullptr;
    for (const msg::JointCommand& c : all) {
      ASSERT_TRUE(InsideLimits(c, prev));
      prev = &c;
    }
    EXPECT_NEAR(all.back().position()[elbow], q[elbow], 1e-6);
  }
  {
    LimiterCore core(db_, config);
    std::vector<msg::BodyPose> store;
    std::vector<const msg::BodyPose*> poses;
    std::vector<double> q = Zero();
    q[flex] = 0.5;
    for (int k = 0; k < 240; ++k) {
      if (k == 120) q[elbow] = 1.8;  // a jump
      store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
    }
    for (const msg::BodyPose& p : store) poses.push_back(&p);
    const std::vector<msg::JointCommand> all = Run(core, poses);
    EXPECT_EQ(core.transitions(), 2u) << "the first pose's and the jump's";
    EXPECT_NEAR(all.back().position()[elbow], 1.8, 1e-9);
  }
}

// A fast swing out of DB's range: the performer's shoulder flex goes beyond DB's lower limit and
// comes back at 0.3 rad per frame, its speed built over frames. DB's clamped target stands still at
// the limit and then leaves it in one step of 0.3 rad: fast motion all the same, tracked (HDM05
// HDM_bd_05-01_01_120 made two transitions of this out of one take).
TEST_F(LimiterCoreTest, AFastSwingOutOfDbsRangeIsTrackedNotPlanned) {
  LimiterCoreConfig config = Config();
  config.transitions = true;
  config.start_from_plant = false;
  const int flex = db_.JointIndex("r_shoulder_flex");
  const double lower = db_.joint(flex).lower;
  LimiterCore core(db_, config);
  // the performer's angle: down at up to 0.3 rad per frame and back up at 0.3, then to rest; placed
  // so that a sample of the way up lies 0.02 rad below DB's limit and the next 0.28 above it
  std::vector<double> path;
  double x = 0.0, v = 0.0;  // rad, rad per frame
  for (int k = 0; k < 240; ++k) {
    if (k >= 60 && k < 66) v -= 0.05;
    if (k >= 68 && k < 80) v += 0.05;
    if (k >= 84 && k < 90) v -= 0.05;
    x += v;
    path.push_back(x);
  }
  const double offset = lower - 0.02 - path[81];
  std::vector<msg::BodyPose> store;
  std::vector<double> q = Zero();
  bool clamped_step = false;  // the premise: the clamped target leaves the limit in one large step
  for (int k = 0; k < 240; ++k) {
    q[flex] = path[k] + offset;
    const double step = k > 0 ? std::max(q[flex], lower) - std::max(path[k - 1] + offset, lower) : 0.0;
    if (k > 0 && path[k - 1] + offset <= lower && step > config.jump_tolerance) clamped_step = true;
    store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
  }
  ASSERT_TRUE(clamped_step);
  std::vector<const msg::BodyPose*> poses;
  for (const msg::BodyPose& p : store) poses.push_back(&p);
  const std::vector<msg::JointCommand> all = Run(core, poses);
  EXPECT_EQ(core.transitions(), 1u) << "only the first pose's";
  const msg::JointCommand* prev = nullptr;
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c, prev));
    prev = &c;
  }
  EXPECT_NEAR(all.back().position()[flex], std::max(q[flex], lower), 1e-6);
}

// Near the shoulder's lock (83 deg abduction) flex and rot turn the arm about nearly the same line:
// a sudden opposite step of 0.3 rad in both moves the arm little, while the elbow swings the forearm
// steadily by more than jump_distance per frame. The angles step out of nowhere, DB's links keep
// their speed: tracked, counted as a fast step, not planned.
TEST_F(LimiterCoreTest, SuddenAngleStepsNearTheShoulderLockWithSteadyLinksAreTracked) {
  LimiterCoreConfig config = Config();
  config.transitions = true;
  config.start_from_plant = false;
  const int flex = db_.JointIndex("l_shoulder_flex"), abd = db_.JointIndex("l_shoulder_abd");
  const int rot = db_.JointIndex("l_shoulder_rot"), elbow = db_.JointIndex("l_elbow");
  LimiterCore core(db_, config);
  std::vector<msg::BodyPose> store;
  std::vector<double> q = Zero();
  q[abd] = 1.45;
  q[flex] = 0.6;
  q[rot] = -0.3;
  q[elbow] = 0.2;
  double v = 0.0;
  for (int k = 0; k < 200; ++k) {
    if (k >= 40 && k < 48) v += 0.02;  // the elbow up to 0.16 rad per frame (20 rad/s: a strike)
    if (k >= 48 + 6 && k < 48 + 14) v -= 0.02;
    q[elbow] += v;
    if (k == 50) {  // the singular step, in the middle of the swing
      q[flex] += 0.3;
      q[rot] -= 0.3;
    }
    store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
  }
  std::vector<const msg::BodyPose*> poses;
  for (const msg::BodyPose& p : store) poses.push_back(&p);
  const std::vector<msg::JointCommand> all = Run(core, poses);
  EXPECT_EQ(core.transitions(), 1u) << "only the first pose's";
  EXPECT_EQ(core.fast_steps(), 1u) << "the singular step, among a swing that moved DB's forearm far";
  const msg::JointCommand* prev = nullptr;
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c, prev));
    prev = &c;
  }
  EXPECT_NEAR(all.back().position()[flex], q[flex], 1e-6);
  EXPECT_NEAR(all.back().position()[rot], q[rot], 1e-6);
}

// The first pose, arms raised, is reached from DB's zero along a collision-free path (commands
// COMMAND_TRANSITION at the nominal period), then tracking resumes.
TEST_F(LimiterCoreTest, FirstPoseWithArmsRaisedIsReachedAlongACollisionFreePath) {
  LimiterCoreConfig config = Config();
  config.start_from_plant = false;  // from DB's zero
  config.transitions = true;
  LimiterCore core(db_, config);
  // both arms raised: shoulders flexed 150 deg (DB's limit), elbows bent; of a few such postures the
  // first whose straight line from zero is in contact somewhere (the planner must go around)
  CollisionChecker checker(db_);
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
        std::vector<double> g = Zero();
        for (const std::string s : {"l_", "r_"}) {
          g[db_.JointIndex(s + "shoulder_flex")] = 150.0 * M_PI / 180.0;
          g[db_.JointIndex(s + "shoulder_abd")] = abd;
          g[db_.JointIndex(s + "shoulder_rot")] = rot;
          g[db_.JointIndex(s + "elbow")] = elbow;
        }
        for (int j = 0; j < db_.num_joints(); ++j) g[j] = std::clamp(g[j], db_.joint(j).lower, db_.joint(j).upper);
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
  // 3 s of poses: the arms raised, then (after 2 s) the left elbow slowly straightening
  const int l_elbow = db_.JointIndex("l_elbow");
  std::vector<double> q = target;
  std::vector<msg::BodyPose> store;
  for (int k = 0; k < 360; ++k) {
    if (k >= 240) q[l_elbow] = target[l_elbow] - 0.004 * (k - 239);
    store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
  }
  std::vector<const msg::BodyPose*> poses;
  for (const msg::BodyPose& p : store) poses.push_back(&p);
  const std::vector<msg::JointCommand> all = Run(core, poses);

  ASSERT_GT(all.size(), 100u);
  EXPECT_EQ(all.front().status(), msg::COMMAND_TRANSITION);
  int transition = 0, tracking = 0, other = 0, contacts = 0;
  bool tracking_before_transition_end = false;
  double max_step_ratio = 0.0;
  const msg::JointCommand* prev = nullptr;
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c, prev)) << "command " << c.seq();
    if (!checker.IsFree(c.position().data(), 0.0)) ++contacts;
    if (c.status() == msg::COMMAND_TRANSITION) {
      ++transition;
      if (tracking > 0) tracking_before_transition_end = true;
      EXPECT_EQ(c.stamps().capture_ns(), 0);
      if (prev) {  // successive samples within DB's velocity limits over the command period
        const double dt = c.period_ns() * 1e-9;
        for (int j = 0; j < db_.num_joints(); ++j) {
          max_step_ratio =
              std::max(max_step_ratio, std::abs(c.position()[j] - prev->position()[j]) / (db_.joint(j).velocity * dt));
        }
      }
    } else if (c.status() == msg::COMMAND_TRACKING) {
      ++tracking;
    } else {
      ++other;
    }
    prev = &c;
  }
  const auto last_transition = std::find_if(all.rbegin(), all.rend(), [](const msg::JointCommand& c) {
    return c.status() == msg::COMMAND_TRANSITION;
  });
  ASSERT_NE(last_transition, all.rend());
  for (int j = 0; j < db_.num_joints(); ++j) {
    EXPECT_NEAR(last_transition->position()[j], target[j], 1e-9) << db_.joint(j).name;
    EXPECT_EQ(last_transition->velocity()[j], 0.0);
  }
  RecordProperty("transition_commands", transition);
  RecordProperty("line_contact_states", contacts_on_line);
  EXPECT_EQ(contacts, 0);
  EXPECT_GT(transition, 20);  // a real motion: more than 0.17 s
  EXPECT_FALSE(tracking_before_transition_end);
  EXPECT_GT(tracking, 100);  // tracking resumed
  EXPECT_EQ(other, 0);
  EXPECT_LE(max_step_ratio, 1.0 + 1e-6);
  EXPECT_EQ(core.transitions(), 1u);
  EXPECT_EQ(core.transition_failures(), 0u);
  EXPECT_GT(core.poses_during_transitions(), 0u);
  EXPECT_NEAR(all.back().position()[l_elbow], q[l_elbow], 1e-9);  // tracks the moving elbow
}

// A jump in the stream whose straight line collides: the limiter goes around it, then tracks again.
TEST_F(LimiterCoreTest, AJumpWhoseStraightLineCollidesIsReachedAlongACollisionFreePath) {
  // two random valid postures (seeded) whose straight line is in contact at margin 0
  TransitionPlanner planner(db_);
  CollisionChecker checker(db_);
  std::mt19937 rng(7);
  auto random_posture = [&] {
    Eigen::VectorXd q(db_.num_joints());
    for (int j = 0; j < db_.num_joints(); ++j) {
      q[j] = std::uniform_real_distribution<double>(db_.joint(j).lower, db_.joint(j).upper)(rng);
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
    if (!planner.IsMotionValid(Eigen::VectorXd::Zero(db_.num_joints()), a)) continue;  // zero -> a: a line
    line_contacts = contacts_on_line(a, b);
  }
  ASSERT_GT(line_contacts, 0) << "no colliding pair found";

  LimiterCoreConfig config = Config();
  config.start_from_plant = false;
  config.transitions = true;
  config.limiter.wrists = NonMocapRule::kFromPose;  // every joint from the pose: the postures as they are
  config.limiter.eyes = NonMocapRule::kFromPose;
  LimiterCore core(db_, config);
  std::vector<double> qa(a.data(), a.data() + a.size()), qb(b.data(), b.data() + b.size());
  std::vector<msg::BodyPose> store;
  for (int k = 0; k < 600; ++k) store.push_back(Pose(static_cast<uint64_t>(k), k < 240 ? qa : qb, kStartNs + k * kPeriodNs));
  std::vector<const msg::BodyPose*> poses;
  for (const msg::BodyPose& p : store) poses.push_back(&p);
  const std::vector<msg::JointCommand> all = Run(core, poses);

  int contacts = 0, tracking_after = 0, transition_runs = 0;
  uint8_t prev_status = msg::COMMAND_TRACKING;
  for (const msg::JointCommand& c : all) {
    ASSERT_TRUE(InsideLimits(c, nullptr));
    if (!checker.IsFree(c.position().data(), 0.0)) ++contacts;
    if (c.status() == msg::COMMAND_TRANSITION && prev_status != msg::COMMAND_TRANSITION) ++transition_runs;
    if (transition_runs == 2 && c.status() == msg::COMMAND_TRACKING) ++tracking_after;
    prev_status = c.status();
  }
  RecordProperty("line_contact_states", line_contacts);
  EXPECT_EQ(contacts, 0);
  EXPECT_EQ(core.transitions(), 2u);
  EXPECT_EQ(transition_runs, 2);
  EXPECT_EQ(core.transition_failures(), 0u);
  EXPECT_GT(tracking_after, 50);
  for (int j = 0; j < db_.num_joints(); ++j) EXPECT_NEAR(all.back().position()[j], b[j], 1e-9) << db_.joint(j).name;
}

// The performer's stream drives the left forearm into the left thigh (the bundled dance does, by
// 10 mm): with the guard, no command is in contact and DB's limits hold; without it, commands are.
TEST_F(LimiterCoreTest, CollisionGuardKeepsTheCommandsOutOfSelfContact) {
  CollisionChecker checker(db_);
  // the left arm swings forward-down and in, across the thigh that flexes up to meet it
  const int flex = db_.JointIndex("l_shoulder_flex"), abd = db_.JointIndex("l_shoulder_abd");
  const int elbow = db_.JointIndex("l_elbow"), hip = db_.JointIndex("l_hip_flex");
  auto posture = [&](double s) {
    std::vector<double> q = Zero();
    q[flex] = 0.25 * s;
    q[abd] = -0.30 * s;
    q[elbow] = 0.9 * s;
    q[hip] = 1.2 * s;
    return q;
  };
  // the stream: s from 0 to 1 and back over 3 s
  std::vector<msg::BodyPose> store;
  int stream_contacts = 0;
  for (int k = 0; k < 360; ++k) {
    const double s = 0.5 - 0.5 * std::cos(2 * M_PI * k / 360.0);
    const std::vector<double> q = posture(s);
    if (!checker.IsFree(q.data(), 0.0)) ++stream_contacts;
    store.push_back(Pose(static_cast<uint64_t>(k), q, kStartNs + k * kPeriodNs));
  }
  ASSERT_GT(stream_contacts, 10) << "the test stream must put the forearm into the thigh";
  std::vector<const msg::BodyPose*> poses;
  for (const msg::BodyPose& p : store) poses.push_back(&p);
  for (bool guard : {false, true}) {
    LimiterCoreConfig config = Config();
    config.start_from_plant = false;
    config.collision_guard = guard;
    config.collision_margin = 0.005;  // checked states keep 5 mm; the test counts contact at 0
    LimiterCore core(db_, config);
    const std::vector<msg::JointCommand> all = Run(core, poses);
    int contacts = 0;
    const msg::JointCommand* prev = nullptr;
    for (const msg::JointCommand& c : all) {
      ASSERT_TRUE(InsideLimits(c, prev)) << "command " << c.seq();
      if (!checker.IsFree(c.position().data(), 0.0)) ++contacts;
      prev = &c;
    }
    RecordProperty(guard ? "contacts_guarded" : "contacts_unguarded", contacts);
    if (guard) {
      EXPECT_EQ(contacts, 0);
      EXPECT_GT(core.guard_interventions(), 0u);
      EXPECT_EQ(core.guard_unresolved(), 0u);
      EXPECT_NEAR(all.back().position()[elbow], store.back().joint_angles()[elbow], 1e-3);  // follows again once clear
    } else {
      EXPECT_GT(contacts, 10);
    }
  }
}

}  // namespace
}  // namespace mimic::nodes
