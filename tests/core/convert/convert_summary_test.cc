// convert's summary figures: per-frame RMS percentiles, per-marker residuals, a run whose every
// frame failed.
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
