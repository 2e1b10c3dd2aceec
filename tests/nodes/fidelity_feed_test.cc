// The live fidelity of the topics (nodes/fidelity_feed.h): which body poses and plant states go into
// the figures, and that they come out as the performer and the robot were made.
#include "nodes/fidelity_feed.h"

#include <cmath>

#include <gtest/gtest.h>

#include "core/fidelity/fidelity.h"
#include "core/kinematics/kinematic_model.h"
#include "tests/allocation_counter.h"

namespace mimic::nodes {
namespace {

namespace msg = mimic_msgs::msg;

constexpr int64_t kPoseNs = 10'000'000;   // 100 Hz
constexpr int64_t kTickNs = 2'380'952;    // 420 Hz
constexpr int64_t kStartNs = 1'000'000'000;
constexpr double kLagTolerance = 1.5e-3;  // s
constexpr double kRmsTolerance = 1e-3;    // rad

// The performer's angle of joint j at t (s): a slow swing, distinct per joint.
double Performer(int j, double t) { return 0.3 * std::sin((1.0 + 0.1 * j) * t); }

class FidelityFeedTest : public ::testing::Test {
 protected:
  FidelityFeedTest() : db_(KinematicModel::Db()), joints_(MocapJoints(db_)), n_(db_.num_joints()) {
    pose_.num_joints(static_cast<uint32_t>(n_));
    state_.num_joints(static_cast<uint32_t>(n_));
  }
  void Pose(int64_t t_ns, uint8_t status = msg::POSE_OK) {
    pose_.status(status);
    pose_.stamps().capture_ns(t_ns);
    for (int j = 0; j < n_; ++j) pose_.joint_angles()[j] = Performer(j, (t_ns - kStartNs) * 1e-9);
  }
  // the robot `lag` s behind the performer, `offset` rad off on every joint
  void State(int64_t t_ns, double lag, double offset, bool tracking, bool transition = false) {
    state_.tick_ns(t_ns);
    state_.transition(transition);
    state_.stamps().capture_ns(tracking ? t_ns : 0);
    for (int j = 0; j < n_; ++j) state_.position()[j] = Performer(j, (t_ns - kStartNs) * 1e-9 - lag) + offset;
  }
  // `seconds` of poses and plant states interleaved as they arrive
  void Run(FidelityFeed& feed, double seconds, double lag, double offset, int64_t tracking_from_ns) {
    int64_t next_pose = kStartNs;
    for (int64_t t = kStartNs; t < kStartNs + static_cast<int64_t>(seconds * 1e9); t += kTickNs) {
      while (next_pose <= t) {
        Pose(next_pose);
        feed.AddPose(pose_);
        next_pose += kPoseNs;
      }
      State(t, lag, offset, t >= tracking_from_ns);
      feed.AddPlantState(state_);
    }
  }

  const KinematicModel db_;
  const std::vector<int> joints_;
  const int n_;
  msg::BodyPose pose_;
  msg::PlantState state_;
};

TEST_F(FidelityFeedTest, FindsTheRobotsLagAndOffset) {
  LiveFidelityConfig c;
  c.window = 2.0;
  c.bucket = 0.5;
  FidelityFeed feed(joints_, n_, c);
  Run(feed, 4.0, 0.04, 0.0, kStartNs);
  const LiveFidelityView v = feed.View();
  ASSERT_TRUE(v.valid);
  EXPECT_NEAR(v.lag, 0.04, kLagTolerance);
  EXPECT_LT(v.rms_best, kRmsTolerance);
  EXPECT_GT(v.rms_zero, 10 * kRmsTolerance);  // 40 ms late on a moving performer
  EXPECT_EQ(v.num_joints, static_cast<int>(joints_.size()));
  // one plant state in kDefaultRobotEvery, the window's (2 s to 2.5 s of 420 Hz)
  EXPECT_GE(v.compared, static_cast<int64_t>(2.0 * 420 / FidelityFeed::kDefaultRobotEvery) - 2);
  EXPECT_LE(v.compared, static_cast<int64_t>(2.5 * 420 / FidelityFeed::kDefaultRobotEvery) + 2);

  // a constant offset at no lag: the RMS is the offset, at lag 0
  FidelityFeed offset(joints_, n_, c);
  Run(offset, 4.0, 0.0, 0.01, kStartNs);
  const LiveFidelityView o = offset.View();
  ASSERT_TRUE(o.valid);
  EXPECT_NEAR(o.rms_zero, 0.01, 1e-6);
  EXPECT_NEAR(o.lag, 0.0, kLagTolerance);
}

TEST_F(FidelityFeedTest, TheRobotsSeriesBeginsAtTheFirstTrackingTick) {
  LiveFidelityConfig c;
  c.window = 10.0;
  c.bucket = 1.0;
  FidelityFeed feed(joints_, n_, c);
  // a lead-in far from the performer (no capture stamp: a held or planned command), then tracking
  const int64_t tracking_ns = kStartNs + 1'000'000'000;
  int64_t next_pose = kStartNs;
  for (int64_t t = kStartNs; t < kStartNs + 3'000'000'000; t += kTickNs) {
    while (next_pose <= t) {
      Pose(next_pose);
      feed.AddPose(pose_);
      next_pose += kPoseNs;
    }
    const bool tracking = t >= tracking_ns;
    State(t, 0.0, tracking ? 0.0 : 1.0, tracking, /*transition=*/false);
    feed.AddPlantState(state_);
    EXPECT_EQ(feed.tracking_seen(), tracking);
  }
  const LiveFidelityView v = feed.View();
  ASSERT_TRUE(v.valid);
  EXPECT_LT(v.rms_zero, kRmsTolerance) << "the lead-in went into the figures";
  // a transition's tick carries the stamps of the pose that started it: not yet tracking
  FidelityFeed during(joints_, n_, c);
  State(kStartNs, 0.0, 0.0, true, /*transition=*/true);
  during.AddPlantState(state_);
  EXPECT_FALSE(during.tracking_seen());
}

TEST_F(FidelityFeedTest, SkipsFailedPosesAndWrongSizes) {
  LiveFidelityConfig c;
  c.window = 2.0;
  c.bucket = 0.5;
  FidelityFeed feed(joints_, n_, c);
  int64_t next_pose = kStartNs;
  for (int64_t t = kStartNs; t < kStartNs + 3'000'000'000; t += kTickNs) {
    while (next_pose <= t) {
      Pose(next_pose);
      feed.AddPose(pose_);
      // a failed pose, a pose of another model and one without a capture stamp, far off, between
      Pose(next_pose + 1, msg::POSE_FAILED);
      pose_.joint_angles()[joints_[0]] += 1.0;
      feed.AddPose(pose_);
      Pose(next_pose + 2);
      pose_.joint_angles()[joints_[0]] += 1.0;
      pose_.num_joints(static_cast<uint32_t>(n_ - 1));
      feed.AddPose(pose_);
      pose_.num_joints(static_cast<uint32_t>(n_));
      Pose(0);
      pose_.joint_angles()[joints_[0]] += 1.0;
      feed.AddPose(pose_);
      next_pose += kPoseNs;
    }
    State(t, 0.0, 0.0, true);
    feed.AddPlantState(state_);
  }
  const LiveFidelityView v = feed.View();
  ASSERT_TRUE(v.valid);
  EXPECT_LT(v.rms_zero, kRmsTolerance);
  EXPECT_EQ(v.performer_rejected, 0);  // skipped before the window saw them
  EXPECT_THROW(FidelityFeed(joints_, n_, c, 0), std::invalid_argument);
}

TEST_F(FidelityFeedTest, AllocatesNothingOnceBuilt) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  LiveFidelityConfig c;
  c.window = 2.0;
  c.bucket = 0.5;
  FidelityFeed feed(joints_, n_, c);
  Run(feed, 1.0, 0.02, 0.0, kStartNs);
  alloc_counter::StartCounting();
  int64_t next_pose = kStartNs + 1'000'000'000;
  for (int64_t t = next_pose; t < kStartNs + 3'000'000'000; t += kTickNs) {
    while (next_pose <= t) {
      Pose(next_pose);
      feed.AddPose(pose_);
      next_pose += kPoseNs;
    }
    State(t, 0.02, 0.0, true);
    feed.AddPlantState(state_);
  }
  const LiveFidelityView v = feed.View();
  const alloc_counter::Count count = alloc_counter::StopCounting();
  EXPECT_EQ(count.news, 0);
  EXPECT_EQ(count.mallocs, 0);
  EXPECT_TRUE(v.valid);
}

}  // namespace
}  // namespace mimic::nodes
