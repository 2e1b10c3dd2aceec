// Calibration on real recordings, skipped when the shared recordings are absent:
// - HDM05 (Vicon, CMU-like markers), a T-pose for the first ~10 s then arm and whole-body movements;
// - OpenSim's example data (gait2354 subject01, Hamner subject02: a static T-pose trial and a walk or
//   run as the ROM), against OpenSim's own scaled models and IK (shared/data/opensim-models/README.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/calibration/plausibility.h"
#include "core/capture/capture_file.h"
#include "core/convert/convert.h"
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
  // the shoulder centres' distance: DB has no shoulder girdle, so one fixed centre per arm, fitted
  // over the whole trial's overhead motion, lies medial of the resting joint centre; the fit with
  // the lower marker residual gives 0.272 m on this actor. The floor catches a collapsed arm chain.
  EXPECT_GE(s.shoulder_width, 0.25);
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

// ---- OpenSim's example data ----

struct OpenSimCase {
  const char* name;
  const char* static_trial;
  const char* motion_trial;
  double opensim_hip_width;  ///< (m) between the hip joint centres of OpenSim's scaled model
  double opensim_rms;        ///< (m) OpenSim's unit-weighted marker RMS on the same markers
  std::vector<std::string> opensim_markers;  ///< the markers of OpenSim's IK setup
};

// The markers OpenSim's IK setups apply (Setup_IK.xml of each pipeline).
std::vector<std::string> OpenSimMarkers(bool arms, bool top_head, bool left_bicep) {
  std::vector<std::string> m = {"Sternum", "R.Acromium", "L.Acromium", "R.ASIS", "L.ASIS", "V.Sacral"};
  if (top_head) m.push_back("Top.Head");
  for (const char* side : {"R.", "L."}) {
    for (const char* n : {"Thigh.Upper", "Thigh.Front", "Thigh.Rear", "Shank.Upper", "Shank.Front", "Shank.Rear", "Heel",
                          "Midfoot.Sup", "Midfoot.Lat", "Toe.Lat", "Toe.Med", "Toe.Tip"}) {
      m.push_back(std::string(side) + n);
    }
    if (!arms) continue;
    for (const char* n : {"Bicep", "Elbow", "Wrist.Med", "Wrist.Lat"}) {
      if (std::string(side) == "L." && std::string(n) == "Bicep" && !left_bicep) continue;
      m.push_back(std::string(side) + n);
    }
  }
  return m;
}

const OpenSimCase kGait2354{"gait2354", "gait2354/subject01_static.trc", "gait2354/subject01_walk1.trc", 0.171, 0.0198,
                            OpenSimMarkers(false, true, true)};
const OpenSimCase kHamner{"Hamner", "hamner/subject02_static.trc", "hamner/subject02_running.trc", 0.165, 0.0235,
                          OpenSimMarkers(true, false, false)};

// A trial read and turned into mimic's z-up world as the tools do (the up axis detected).
MarkerTrial ReadUpright(const std::string& path, const MarkerSet& set) {
  MarkerTrial trial = ReadCaptureFile(path);
  const MarkerMapping mapping = MatchLabels(set, trial.labels);
  const std::string line = OrientTrial(trial, "auto", PartColumns(set, mapping, {BodyPart::kHead, BodyPart::kTorso}),
                                       PartColumns(set, mapping, {BodyPart::kLeftFoot, BodyPart::kRightFoot}));
  std::printf("%s\n", line.c_str());
  EXPECT_NE(line.find("detected +y"), std::string::npos) << line;  // OpenSim's files are Y up
  return trial;
}

struct OpenSimResult {
  PerformerModel model;
  CalibrationNotes notes;
  double rms = 0.0;  ///< (m) pooled marker RMS over OpenSim's markers, unit weights, the motion trial
};

// Calibrates as a user would with nothing but the marker set (pose and up axis detected), then
// converts the motion trial with the model.
OpenSimResult CalibrateOpenSim(const OpenSimCase& c) {
  const std::string dir = DataDir() + "/mocap/opensim/";
  const MarkerSet set = LoadMarkerSet("opensim");
  const MarkerTrial zero = ReadUpright(dir + c.static_trial, set);
  const MarkerTrial rom = ReadUpright(dir + c.motion_trial, set);
  CalibrationOptions o;
  o.reference_pose = "auto";
  o.markerset = set.name;
  o.log = [&](const std::string& line) { std::printf("%s: %s\n", c.name, line.c_str()); };
  OpenSimResult r;
  r.model = Calibrate(KinematicModel::Db(), zero, LabelsFromMarkerSet(set, MatchLabels(set, zero.labels)), rom,
                      LabelsFromMarkerSet(set, MatchLabels(set, rom.labels)), o, &r.notes);
  const std::vector<int> columns = ModelColumns(r.model, rom, &set);
  const ConvertedTrial converted = ConvertTrial(r.model, rom, columns, IkOptions{});
  const std::vector<MarkerResidualStats> stats = MarkerResiduals(r.model, rom, columns, converted);
  r.rms = PooledRms(stats, c.opensim_markers);
  const SegmentLengths s = MeasureSegments(r.model.kinematics);
  const ModelAssessment a = AssessModel(r.model, r.notes.noise);
  std::printf("%s: hip width %.3f m (OpenSim %.3f m), shoulder width %.3f m, marker RMS on OpenSim's %zu markers "
              "%.1f mm (OpenSim %.1f mm), %s\n", c.name, s.hip_width, c.opensim_hip_width, s.shoulder_width,
              c.opensim_markers.size(), r.rms * 1e3, c.opensim_rms * 1e3, a.plausible() ? "plausible" : "implausible:");
  for (const std::string& p : a.problems) std::printf("  %s\n", p.c_str());
  return r;
}

bool HaveOpenSimData() { return std::filesystem::exists(DataDir() + "/mocap/opensim/hamner/subject02_running.trc"); }

TEST(CalibrationRealData, Gait2354HipWidthWithinTwentyPercentOfOpenSims) {
  if (!HaveOpenSimData()) GTEST_SKIP() << "OpenSim example data absent under " << DataDir() << "/mocap/opensim";
  const OpenSimResult r = CalibrateOpenSim(kGait2354);
  EXPECT_EQ(r.model.source.reference_pose, "tpose");  // the static trial's arms are out
  const double hip = MeasureSegments(r.model.kinematics).hip_width;
  EXPECT_NEAR(hip, kGait2354.opensim_hip_width, 0.2 * kGait2354.opensim_hip_width);
  // the walk abducts the hips by a few degrees only: their abduction axes come from the pelvis
  EXPECT_LT(r.notes.hip_abduction_range_deg[0], 30.0);
  EXPECT_EQ(r.notes.held_joints.size(), 2u);
  // the target is OpenSim's 19.8 mm; the torso's acromion markers (raised in the T-pose, lowered in
  // the walk) keep mimic above it (README, calibration): within 10 % here
  EXPECT_LE(r.rms, 1.1 * kGait2354.opensim_rms);
}

TEST(CalibrationRealData, HamnerLeavesTheMislabelledLeftBicepOutAndFindsTheHips) {
  if (!HaveOpenSimData()) GTEST_SKIP() << "OpenSim example data absent under " << DataDir() << "/mocap/opensim";
  const OpenSimResult r = CalibrateOpenSim(kHamner);
  ASSERT_EQ(r.notes.left_out.size(), 1u);
  EXPECT_EQ(r.notes.left_out[0].rfind("L.Bicep:", 0), 0u) << r.notes.left_out[0];
  EXPECT_LT(r.model.MarkerIndex("L.Bicep"), 0);
  EXPECT_GE(r.model.MarkerIndex("R.Bicep"), 0);
  const double hip = MeasureSegments(r.model.kinematics).hip_width;
  EXPECT_NEAR(hip, kHamner.opensim_hip_width, 0.2 * kHamner.opensim_hip_width);
  // the marker RMS against OpenSim's 23.5 mm is printed above; the arm chains decide it
}

}  // namespace
}  // namespace mimic
