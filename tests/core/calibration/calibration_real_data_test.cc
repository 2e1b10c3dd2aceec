// Calibration on a real recording: HDM05 (Vicon, CMU-like markers), a T-pose for the first ~10 s
// then arm and whole-body movements. Skipped when the shared recordings are absent.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/capture/capture_file.h"
#include "core/markerset/marker_set.h"

namespace mimic {
namespace {

std::string DataDir() {
  const char* env = std::getenv("MIMIC_DATA_DIR");
  return env ? env : MIMIC_SHARED_DATA_DIR;
}

TEST(CalibrationRealData, Hdm05TPoseGivesAnAdultsSegments) {
  const std::string path = DataDir() + "/mocap/hdm05/HDM_bd_05-01_01_120.c3d";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real recording absent: " << path << " (set MIMIC_DATA_DIR)";
  const MarkerTrial trial = ReadCaptureFile(path);
  const MarkerSet set = LoadMarkerSet("cmu");
  const MarkerMapping mapping = MatchLabels(set, trial.labels);
  ASSERT_TRUE(mapping.has_shoulders(set));
  const LabelledMarkers lm = LabelsFromMarkerSet(set, mapping);

  // as a user calibrates real data: T-pose reference found automatically, the whole trial as ROM,
  // symmetric axes and a robust loss against soft-tissue outliers; every 3rd frame
  CalibrationOptions o;
  o.reference_pose = "tpose";
  o.markerset = "cmu";
  o.axes.symmetric = true;
  o.axes.robust_loss = 0.015;
  o.axes.frame_step = 3;
  const PerformerModel model = Calibrate(KinematicModel::Db(), trial, lm, trial, lm, o);

  // the reference window lies in the T-pose of the first ~10 s
  EXPECT_LT(model.source.zero_last, 10 * 120);
  const SegmentLengths s = MeasureSegments(model.kinematics);
  for (int side = 0; side < 2; ++side) {
    EXPECT_GE(s.upper_arm[side], 0.25);
    EXPECT_LE(s.upper_arm[side], 0.40);
    EXPECT_GE(s.forearm[side], 0.20);
    EXPECT_LE(s.forearm[side], 0.32);
    EXPECT_GE(s.thigh[side], 0.35);
    EXPECT_LE(s.thigh[side], 0.55);
    EXPECT_GE(s.shank[side], 0.33);
    EXPECT_LE(s.shank[side], 0.50);
  }
  EXPECT_GE(s.shoulder_width, 0.28);
  EXPECT_LE(s.shoulder_width, 0.45);
  std::printf("HDM05 segments (m): upper arm %.3f %.3f, forearm %.3f %.3f, thigh %.3f %.3f, shank %.3f %.3f, "
              "shoulder width %.3f\n", s.upper_arm[0], s.upper_arm[1], s.forearm[0], s.forearm[1], s.thigh[0],
              s.thigh[1], s.shank[0], s.shank[1], s.shoulder_width);
  for (const auto& [name, c] : model.chains) {
    std::printf("HDM05 chain %-10s %5d frames, RMS marker residual %.1f mm, %d iterations\n", name.c_str(),
                c.frames_used, c.rms_residual * 1000.0, c.iterations);
    EXPECT_LT(c.rms_residual, 0.03) << name;  // soft tissue: centimetres, not decimetres
  }
}

}  // namespace
}  // namespace mimic
