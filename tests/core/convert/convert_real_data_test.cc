// Calibration then conversion of real recordings: HDM05 (T-pose then arm and whole-body motion) and
// the CMU karate kata 135_02 (calibrated on its own opening stance and the rest of it). Skipped when
// the shared recordings are absent.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/capture/capture_file.h"
#include "core/convert/convert.h"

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
  std::printf("%s: %d frames, %d re-initialised, %d held, %d failed; per-frame median marker residual: median "
              "%.1f mm, p95 %.1f mm; iterations median %.0f mean %.2f; %d joints outside limits\n",
              std::filesystem::path(path).filename().c_str(), s.frames, s.reinitialised, s.held, s.failed,
              s.residual_median * 1e3, s.residual_p95 * 1e3, s.iterations_median, s.iterations_mean,
              s.joints_outside_limits);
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
