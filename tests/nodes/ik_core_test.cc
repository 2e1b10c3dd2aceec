// The ik node's work without DDS: replayer frames in, body poses out, against the synthetic truth.
#include "nodes/ik_core.h"

#include <gtest/gtest.h>

#include "core/capture/c3d_writer.h"
#include "core/synthetic/synthetic_performer.h"
#include "nodes/replayer.h"

namespace mimic::nodes {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(IkNode, PosesFromReplayedFramesFollowTheTruth) {
  const PerformerModel truth = MakeSyntheticPerformer(KinematicModel::Db());
  SyntheticTrialOptions o;
  o.motion = SyntheticMotion::kDance;
  o.seconds = 4.0;
  const SyntheticTrial trial = MakeSyntheticTrial(truth, o);
  ReplayerConfig rc;
  rc.trial = ::testing::TempDir() + "/ik_node_trial.c3d";
  rc.model = ::testing::TempDir() + "/ik_node_model.yaml";
  WriteC3d(trial.markers, rc.trial);
  SavePerformerModel(truth, rc.model);
  // 50 frames a second; each marker is sampled at its own strobe instant (up to 10 ms apart)
  rc.rate = 50.0;
  ReplayerCore replayer(rc);

  IkNodeCore ik(LoadPerformerModel(rc.model), IkOptions{});
  auto stream_model = std::make_unique<mimic_msgs::msg::PerformerModel>();
  replayer.FillModel(0, 0, *stream_model);
  EXPECT_EQ(ik.SetStreamOrder(*stream_model), 46);

  auto frame = std::make_unique<mimic_msgs::msg::MarkerFrame>();
  auto pose = std::make_unique<mimic_msgs::msg::BodyPose>();
  int64_t fake_now = 1000;
  double worst = 0.0;
  for (int64_t k = 0; replayer.Fill(k, 0, *frame); ++k) {
    // one marker said visible but with NDI's missing value: dropped and counted
    frame->markers()[3].p_world()[0] = -3.697314e28;
    ik.Solve(*frame, 500, static_cast<uint64_t>(k), 0, [&] { return fake_now; }, *pose);
    EXPECT_EQ(pose->seq(), static_cast<uint64_t>(k));
    EXPECT_EQ(pose->source_seq(), frame->seq());
    EXPECT_EQ(pose->stamps().ik_start_ns(), 500);
    EXPECT_EQ(pose->stamps().ik_done_ns(), fake_now);
    EXPECT_EQ(pose->stamps().capture_ns(), frame->stamps().capture_ns());
    ASSERT_NE(pose->status(), 3) << "frame " << k;
    // the truth at the frame's instant (the trial's own frame nearest to it)
    const int f = static_cast<int>(std::lround(k / 50.0 * 120.0));
    if (f >= trial.markers.num_frames()) break;
    for (int j = 0; j < 30; ++j) {
      if (!truth.kinematics.joint(j).mocap) continue;
      worst = std::max(worst, std::abs(pose->joint_angles()[j] - trial.theta[f][j]));
    }
  }
  EXPECT_GT(ik.bad_coordinates(), 100u);
  // strobes and resampling spread a frame over ~10 ms of motion: a few degrees at most
  EXPECT_LT(worst, 5 * kDeg);
  // the dance stays away from the shoulder's gimbal lock: no flips
  EXPECT_EQ(pose->flips(), 0u);
  EXPECT_EQ(ik.stats().flips, 0);
}

TEST(IkNode, FlipsReachTheBodyPose) {
  // thresholds that make every step of the dance a "flip" (any change of 0.01 rad while the
  // markers move less than 1 m): the counts of the estimator reach the message, pose by pose
  const PerformerModel truth = MakeSyntheticPerformer(KinematicModel::Db());
  SyntheticTrialOptions o;
  o.motion = SyntheticMotion::kDance;
  o.seconds = 1.0;
  const SyntheticTrial trial = MakeSyntheticTrial(truth, o);
  ReplayerConfig rc;
  rc.trial = ::testing::TempDir() + "/ik_node_flip_trial.c3d";
  rc.model = ::testing::TempDir() + "/ik_node_flip_model.yaml";
  WriteC3d(trial.markers, rc.trial);
  SavePerformerModel(truth, rc.model);
  rc.rate = 50.0;
  ReplayerCore replayer(rc);
  IkOptions options;
  options.flips.angle_jump = 0.01;
  options.flips.marker_travel = 1.0;
  IkNodeCore ik(LoadPerformerModel(rc.model), options);
  auto stream_model = std::make_unique<mimic_msgs::msg::PerformerModel>();
  replayer.FillModel(0, 0, *stream_model);
  ik.SetStreamOrder(*stream_model);
  auto frame = std::make_unique<mimic_msgs::msg::MarkerFrame>();
  auto pose = std::make_unique<mimic_msgs::msg::BodyPose>();
  uint64_t counted = 0;
  for (int64_t k = 0; replayer.Fill(k, 0, *frame); ++k) {
    ik.Solve(*frame, 0, static_cast<uint64_t>(k), 0, [] { return int64_t{0}; }, *pose);
    EXPECT_EQ(pose->flipped(), ik.last().flipped);
    counted += pose->flipped() != 0;
    EXPECT_EQ(pose->flips(), counted);
  }
  EXPECT_GT(counted, 10u);
  EXPECT_EQ(static_cast<int64_t>(counted), ik.stats().flips);
}

}  // namespace
}  // namespace mimic::nodes
