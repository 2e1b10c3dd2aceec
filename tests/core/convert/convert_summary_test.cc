// convert's summary figures: per-frame RMS percentiles, per-marker residuals, a run whose every
// frame failed, each flip's largest step and the root's turn.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/convert/convert.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kMm = 1e-3;

TEST(ConvertSummary, EveryFrameFailedGivesNoResidualFigures) {
  ConvertedTrial c;
  c.frames.resize(5);
  for (IkResult& r : c.frames) {
    r.status = IkStatus::kFailed;
    r.theta.setZero(KinematicModel::Db().num_joints());
  }
  const ConvertSummary s = Summarise(c, KinematicModel::Db(), IkBounds::kHuman);
  EXPECT_EQ(s.failed, 5);
  EXPECT_EQ(s.solved(), 0);
  EXPECT_TRUE(std::isnan(s.rms_median));
  EXPECT_TRUE(std::isnan(s.rms_p95));
  EXPECT_TRUE(std::isnan(s.rms_max));
  EXPECT_TRUE(std::isnan(s.rms_pooled));
}

TEST(ConvertSummary, AFlipGivesItsLargestStepAndTheRootsTurn) {
  // solved, held (not compared with), solved with a flip of the left shoulder while the root
  // turned 0.1 rad about z; the turn is measured on SO(3), across the wrap of the rotation vector
  const KinematicModel db = KinematicModel::Db();
  const int flex = db.JointIndex("l_shoulder_flex"), rot = db.JointIndex("l_shoulder_rot");
  ConvertedTrial c;
  c.frames.resize(3);
  for (IkResult& r : c.frames) {
    r.status = IkStatus::kOk;
    r.theta.setZero(db.num_joints());
    r.r_world_B = Eigen::Vector3d(0.0, 0.0, M_PI - 0.04);
  }
  c.frames[1].status = IkStatus::kHeld;
  c.frames[1].r_world_B.setZero();  // a held frame is not the flip's previous frame
  c.frames[2].r_world_B = Eigen::Vector3d(0.0, 0.0, -(M_PI - 0.06));  // the same axis, 0.1 rad on
  c.frames[2].theta[flex] = 0.3;
  c.frames[2].theta[rot] = -0.4;
  c.frames[2].flipped = c.frames[2].jumped = (JointMask{1} << flex) | (JointMask{1} << rot);
  const ConvertSummary s = Summarise(c, db, IkBounds::kHuman);
  ASSERT_EQ(s.flips, 1);
  ASSERT_EQ(s.flip_frames, std::vector<int>{2});
  ASSERT_EQ(s.flip_largest_steps.size(), 1u);
  ASSERT_EQ(s.flip_root_turns.size(), 1u);
  EXPECT_NEAR(s.flip_largest_steps[0], 0.4, 1e-12);
  EXPECT_NEAR(s.flip_root_turns[0], 0.1, 1e-9);
}

TEST(ConvertSummary, PerFrameRmsAndPerMarkerResiduals) {
  const PerformerModel truth = MakeSyntheticPerformer(KinematicModel::Db());
  SyntheticTrialOptions o;
  o.motion = SyntheticMotion::kRom;
  o.seconds = 2.0;
  o.rate_hz = 60.0;
  MarkerTrial trial = MakeSyntheticTrial(truth, o).markers;
  // one marker 20 mm off in every frame, another seen in half of the frames
  const int off = trial.MarkerIndex("LFIN"), half = trial.MarkerIndex("RTOE");
  ASSERT_GE(off, 0);
  ASSERT_GE(half, 0);
  for (int f = 0; f < trial.num_frames(); ++f) {
    trial.frames[f](0, off) += 20 * kMm;
    if (f % 2) trial.frames[f].col(half).setConstant(kMissing);
  }
  const std::vector<int> columns = ModelColumns(truth, trial);
  const ConvertedTrial c = ConvertTrial(truth, trial, columns, IkOptions{});
  const ConvertSummary s = Summarise(c, truth.kinematics, IkBounds::kHuman);
  ASSERT_EQ(s.solved(), trial.num_frames());
  EXPECT_LE(s.rms_median, s.rms_p95);
  EXPECT_LE(s.rms_p95, s.rms_max);
  EXPECT_GT(s.rms_median, 1 * kMm);   // the 20 mm marker, spread by the fit
  EXPECT_LT(s.rms_max, 10 * kMm);
  const std::vector<MarkerResidualStats> m = MarkerResiduals(truth, trial, columns, c);
  ASSERT_EQ(m.size(), truth.markers.size());
  const int i_off = truth.MarkerIndex("LFIN"), i_half = truth.MarkerIndex("RTOE"), i_clean = truth.MarkerIndex("C7");
  EXPECT_GT(m[i_off].rms, 10 * kMm);  // most of its 20 mm stays with it
  EXPECT_LT(m[i_off].rms, 21 * kMm);
  EXPECT_GE(m[i_off].max, m[i_off].rms);
  EXPECT_NEAR(m[i_half].visible, 0.5, 1.0 / trial.num_frames());
  EXPECT_EQ(m[i_half].frames_seen, m[i_half].frames_solved);
  EXPECT_LT(m[i_clean].rms, m[i_off].rms);
  // pooled over all markers, the per-frame RMS figures' pool
  EXPECT_NEAR(PooledRms(m), s.rms_pooled, 1e-9);
  EXPECT_NEAR(PooledRms(m, {"LFIN"}), m[i_off].rms, 1e-12);
  EXPECT_TRUE(std::isnan(PooledRms(m, {"NOSUCH"})));
}

}  // namespace
}  // namespace mimic
