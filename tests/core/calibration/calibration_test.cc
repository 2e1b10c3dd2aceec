// Calibration (paper Sections 3-5) on the synthetic performer, whose truth is known.
#include "core/calibration/calibrate.h"

#include <cstdio>

#include <gtest/gtest.h>

#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kMm = 1e-3;
constexpr double kRate = 120.0;

struct Trials {
  PerformerModel truth;
  SyntheticTrial zero, rom;
};

Trials MakeTrials(const std::string& pose, double noise, double occlusion, double rom_seconds = 20.0) {
  const KinematicModel db = KinematicModel::Db();
  Trials t{.truth = MakeSyntheticPerformer(db), .zero = {}, .rom = {}};
  SyntheticTrialOptions zo;
  zo.motion = SyntheticMotion::kZero;
  zo.seconds = 3.0;
  zo.rate_hz = kRate;
  zo.reference_pose = ReferencePose(db, pose);
  t.zero = MakeSyntheticTrial(t.truth, zo);
  SyntheticTrialOptions ro;
  ro.motion = SyntheticMotion::kRom;
  ro.seconds = rom_seconds;
  ro.rate_hz = kRate;
  ro.seed = 3;
  t.rom = MakeSyntheticTrial(t.truth, ro);
  OcclusionConfig oc;
  oc.fraction = occlusion;
  oc.mean_burst = 12.0;
  AddMeasurementErrors(t.zero.markers, noise, oc, 11);
  AddMeasurementErrors(t.rom.markers, noise, oc, 12);
  return t;
}

// Worst distance (m) between estimated and true axis locations over the mocap joints (the two free
// coordinates), and worst marker local-coordinate error.
struct Errors {
  double axis = 0.0, marker = 0.0;
  std::string worst_joint;
};

Errors Compare(const PerformerModel& est, const PerformerModel& truth, const std::string& label) {
  Errors e;
  std::printf("%s: axis location error per joint (mm):", label.c_str());
  for (int j = 0; j < truth.kinematics.num_joints(); ++j) {
    const Joint& jt = truth.kinematics.joint(j);
    if (!jt.mocap) continue;
    const double d = (est.kinematics.joint(j).q_B - jt.q_B).norm();
    std::printf(" %s %.3f", jt.name.c_str(), d / kMm);
    if (d > e.axis) {
      e.axis = d;
      e.worst_joint = jt.name;
    }
  }
  for (const ModelMarker& m : truth.markers) {
    const int i = est.MarkerIndex(m.name);
    EXPECT_GE(i, 0) << m.name;
    if (i >= 0) e.marker = std::max(e.marker, (est.markers[i].y_part - m.y_part).norm());
  }
  std::printf("\n%s: worst axis %.3f mm (%s), worst marker coordinate %.3f mm\n", label.c_str(), e.axis / kMm,
              e.worst_joint.c_str(), e.marker / kMm);
  return e;
}

CalibrationOptions Options(const std::string& pose) {
  CalibrationOptions o;
  o.reference_pose = pose;
  o.markerset = "synthetic";
  return o;
}

TEST(Calibration, ZeroPoseQuarterMillimetreNoise) {
  const Trials t = MakeTrials("zero", 0.2 * kMm, 0.05);
  const LabelledMarkers lm = LabelsFromModel(t.truth, t.rom.markers, "LSHO", "RSHO");
  const PerformerModel est = Calibrate(KinematicModel::Db(), t.zero.markers, lm, t.rom.markers, lm, Options("zero"));
  const Errors e = Compare(est, t.truth, ::testing::UnitTest::GetInstance()->current_test_info()->name());
  RecordProperty("worst_axis_mm", std::to_string(e.axis / kMm));
  RecordProperty("worst_marker_mm", std::to_string(e.marker / kMm));
  EXPECT_LT(e.axis, 2.0 * kMm) << "worst joint " << e.worst_joint;
  EXPECT_LT(e.marker, 1.0 * kMm);
  for (const auto& [name, c] : est.chains) {
    EXPECT_GT(c.frames_used, 1000) << name;
    EXPECT_LT(c.rms_residual, 1.0 * kMm) << name;
  }
}

TEST(Calibration, TPoseReference) {
  const Trials t = MakeTrials("tpose", 0.2 * kMm, 0.05);
  const LabelledMarkers lm = LabelsFromModel(t.truth, t.rom.markers, "LSHO", "RSHO");
  const PerformerModel est = Calibrate(KinematicModel::Db(), t.zero.markers, lm, t.rom.markers, lm, Options("tpose"));
  const Errors e = Compare(est, t.truth, ::testing::UnitTest::GetInstance()->current_test_info()->name());
  EXPECT_LT(e.axis, 2.0 * kMm) << "worst joint " << e.worst_joint;
  EXPECT_LT(e.marker, 1.0 * kMm);
}

TEST(Calibration, OneMillimetreNoise) {
  const Trials t = MakeTrials("zero", 1.0 * kMm, 0.05);
  const LabelledMarkers lm = LabelsFromModel(t.truth, t.rom.markers, "LSHO", "RSHO");
  const PerformerModel est = Calibrate(KinematicModel::Db(), t.zero.markers, lm, t.rom.markers, lm, Options("zero"));
  const Errors e = Compare(est, t.truth, ::testing::UnitTest::GetInstance()->current_test_info()->name());
  EXPECT_LT(e.axis, 5.0 * kMm) << "worst joint " << e.worst_joint;
  EXPECT_LT(e.marker, 5.0 * kMm);
}

}  // namespace
}  // namespace mimic
