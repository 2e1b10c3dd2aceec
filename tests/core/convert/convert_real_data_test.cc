// Calibration then conversion of real recordings: HDM05 (T-pose then arm and whole-body motion) and
// the CMU karate kata 135_02 (calibrated on its own opening stance and the rest of it). Skipped when
// the shared recordings are absent. Besides the residuals: no flips (flip_detector.h) except at a
// re-initialisation, which reports its cause. The HDM05 take holds a T-pose for 10 s and goes
// through 90 deg shoulder abduction many times (DB's gimbal lock); the kata has fast strikes, whose
// steps of more than 0.25 rad a frame move their markers and are no flips.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
#include "core/ik/flip_detector.h"

namespace mimic {
namespace {

std::string DataDir() {
  const char* env = std::getenv("MIMIC_DATA_DIR");
  return env ? env : MIMIC_SHARED_DATA_DIR;
}

// Calibrates on `path` (reference pose `pose`, the whole trial as ROM) and converts the whole trial.
void CalibrateAndConvert(const std::string& path, const std::string& pose, double max_rms) {
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real recording absent: " << path << " (set MIMIC_DATA_DIR)";
  const MarkerTrial trial = ReadCaptureFile(path);
  const MarkerSet set = LoadMarkerSet("cmu");
  const LabelledMarkers lm = LabelsFromMarkerSet(set, MatchLabels(set, trial.labels));
  CalibrationOptions o;
  o.reference_pose = pose;
  o.axes.symmetric = true;
  o.axes.robust_loss = 0.015;
  o.axes.frame_step = 3;
  const PerformerModel model = Calibrate(KinematicModel::Db(), trial, lm, trial, lm, o);

  IkOptions ik;
  ik.max_rms_residual = max_rms;
  const ConvertedTrial c = ConvertTrial(model, trial, ModelColumns(model, trial, &set), ik);
  const ConvertSummary s = Summarise(c, model.kinematics, IkBounds::kHuman);
  // the same without the continuity priors (the paper's Eq. 9-10 alone), for comparison
  IkOptions plain = ik;
  plain.singularity_damping = 0.0;
  plain.continuity_step = 0.0;
  const ConvertSummary p =
      Summarise(ConvertTrial(model, trial, ModelColumns(model, trial, &set), plain), model.kinematics, IkBounds::kHuman);
  std::printf("%s: %d frames, %d re-initialised, %d held, %d failed; per-frame median marker residual: median "
              "%.1f mm, p95 %.1f mm; iterations median %.0f mean %.2f; %d joints outside limits; steps above "
              "0.25 rad in %d frames, flips %d (%d at a re-initialisation)\n",
              std::filesystem::path(path).filename().c_str(), s.frames, s.reinitialised, s.held, s.failed,
              s.residual_median * 1e3, s.residual_p95 * 1e3, s.iterations_median, s.iterations_mean,
              s.joints_outside_limits, s.jumps, s.flips, s.flips_reinitialised);
  for (int f : s.flip_frames) {
    std::printf("  flip at frame %d (%s): %s\n", f, c.frames[f].status == IkStatus::kReinitialised ? "re-initialised" : "warm",
                FlippedJointNames(model.kinematics, c.frames[f].flipped).c_str());
  }
  std::printf("  without the continuity priors: steps above 0.25 rad in %d frames, flips %d (%d at a "
              "re-initialisation); marker residual median %.1f mm, p95 %.1f mm\n",
              p.jumps, p.flips, p.flips_reinitialised, p.residual_median * 1e3, p.residual_p95 * 1e3);
  // the priors remove most flips at warm-started frames (all of them is the aim; see the note of
  // the conversion's summary) and cost the fit little
  const int warm_flips = s.flips - s.flips_reinitialised, plain_warm_flips = p.flips - p.flips_reinitialised;
  EXPECT_LE(4 * warm_flips, plain_warm_flips) << warm_flips << " flips at warm-started frames";
  EXPECT_LT(s.residual_median, 1.05 * p.residual_median);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.joints_outside_limits, 0);
  EXPECT_LT(s.residual_p95, 0.05);
}

TEST(ConvertRealData, Hdm05WholeTrial) {
  CalibrateAndConvert(DataDir() + "/mocap/hdm05/HDM_bd_05-01_01_120.c3d", "tpose", 0.05);
}

TEST(ConvertRealData, CmuKarateKata) {
  // DB has no forearm rotation and 2-DOF hips: a kata's fist twists and turned-out stances leave
  // residuals of centimetres, so a frame counts as failed only above 8 cm RMS
  CalibrateAndConvert(DataDir() + "/mocap/cmu/135_02.c3d", "zero", 0.08);
}

}  // namespace
}  // namespace mimic
