// Zero configuration (Eq. 4-7), the automatic reference window, and calibration's error paths.
#include "core/calibration/zero_configuration.h"

#include <random>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kRate = 120.0;
constexpr double kDeg = M_PI / 180.0;

class ZeroConfigurationTest : public ::testing::Test {
 protected:
  const KinematicModel db_ = KinematicModel::Db();
  const PerformerModel truth_ = MakeSyntheticPerformer(db_);

  SyntheticTrial Stand(double seconds, const std::string& pose = "zero") const {
    SyntheticTrialOptions o;
    o.motion = SyntheticMotion::kZero;
    o.seconds = seconds;
    o.rate_hz = kRate;
    o.reference_pose = ReferencePose(db_, pose);
    return MakeSyntheticTrial(truth_, o);
  }
  // A trial of `seconds` holding the crouch angles perfectly still (stiller than the stand's sway).
  SyntheticTrial Crouch(double seconds) const {
    SyntheticTrialOptions o;
    o.motion = SyntheticMotion::kZero;
    o.seconds = seconds;
    o.rate_hz = kRate;
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(db_.num_joints());
    for (const char* j : {"l_hip_flex", "r_hip_flex"}) theta[db_.JointIndex(j)] = 100 * kDeg;
    for (const char* j : {"l_knee", "r_knee"}) theta[db_.JointIndex(j)] = 115 * kDeg;
    for (const char* j : {"l_ankle", "r_ankle"}) theta[db_.JointIndex(j)] = 15 * kDeg;
    o.reference_pose = theta;
    SyntheticTrial t = MakeSyntheticTrial(truth_, o);
    // no sway at all: every frame is the first
    for (auto& f : t.markers.frames) f = t.markers.frames[0];
    return t;
  }
  LabelledMarkers Labels(const MarkerTrial& t) const { return LabelsFromModel(truth_, t, "LSHO", "RSHO"); }
};

MarkerTrial Concat(const MarkerTrial& a, const MarkerTrial& b) {
  MarkerTrial out = a;
  out.frames.insert(out.frames.end(), b.frames.begin(), b.frames.end());
  return out;
}

TEST_F(ZeroConfigurationTest, BodyFrameFromShouldersAndVertical) {
  const SyntheticTrial t = Stand(2.0);
  const LabelledMarkers lm = Labels(t.markers);
  FrameWindow w;
  w.first = 0;
  w.last = t.markers.num_frames() - 1;
  const ZeroConfiguration zero = MeasureZeroConfiguration(t.markers, lm, w);
  // B's origin is midway between the shoulder markers; B's z is vertical; its yaw is the stand's 25 deg
  EXPECT_LT(zero.p_ref_B[lm.left_shoulder].x(), 1e-3);
  EXPECT_NEAR(zero.p_ref_B[lm.left_shoulder].y(), -zero.p_ref_B[lm.right_shoulder].y(), 1e-4);
  EXPECT_NEAR(zero.X_world_B.linear()(2, 2), 1.0, 1e-9);
  EXPECT_NEAR(std::atan2(zero.X_world_B.linear()(1, 0), zero.X_world_B.linear()(0, 0)), 25 * kDeg, 0.01);
  // every marker's position in B matches the truth's zero position within the sway's blur
  const std::vector<BodyPoint> truth_points = truth_.BodyPoints();
  for (int i = 0; i < lm.size(); ++i) {
    EXPECT_LT((zero.p_ref_B[i] - truth_points[truth_.MarkerIndex(lm.names[i])].p0_B).norm(), 0.5e-3) << lm.names[i];
  }
}

TEST_F(ZeroConfigurationTest, MeanPostureNotOneFramesSway) {
  // the stand sways about the ankles by up to 0.3 deg, periodic over the trial; the middle frame
  // alone is tilted by up to that, which moves the feet's markers in B by millimetres
  const SyntheticTrial t = Stand(3.0);
  const LabelledMarkers lm = Labels(t.markers);
  FrameWindow w;
  w.first = 0;
  w.last = t.markers.num_frames() - 1;
  const ZeroConfiguration zero = MeasureZeroConfiguration(t.markers, lm, w);
  const std::vector<BodyPoint> truth_points = truth_.BodyPoints();
  double worst = 0.0;
  for (int i = 0; i < lm.size(); ++i) {
    const double e = (zero.p_ref_B[i] - truth_points[truth_.MarkerIndex(lm.names[i])].p0_B).norm();
    EXPECT_LT(e, 0.1e-3) << lm.names[i];
    worst = std::max(worst, e);
  }
  // the sway is there: some frames' postures differ from the mean by millimetres at the feet
  const int heel = truth_.MarkerIndex("LHEE");
  const Eigen::Vector3d up_zero = zero.X_world_B.linear() * (-zero.p_ref_B[heel]);
  double sway = 0.0;
  for (const Eigen::Matrix3Xd& f : t.markers.frames) {
    const Eigen::Vector3d up = (f.col(lm.columns[lm.left_shoulder]) + f.col(lm.columns[lm.right_shoulder])) / 2 -
                               f.col(lm.columns[heel]);
    sway = std::max(sway, (up - up_zero).norm());
  }
  EXPECT_GT(sway, 3e-3) << "the stand hardly sways";
  RecordProperty("worst_marker_mm", std::to_string(worst * 1e3));
}

TEST_F(ZeroConfigurationTest, StillestWindowSkipsACrouch) {
  // a perfectly still crouch first, then a standing zero pose with a little sway
  const MarkerTrial trial = Concat(Crouch(2.0).markers, Stand(2.0).markers);
  const FrameWindow w = FindReferenceWindow(trial, Labels(trial), "zero");
  EXPECT_TRUE(w.automatic);
  EXPECT_GE(w.first, static_cast<int>(2.0 * kRate));  // inside the stand
  EXPECT_GE(w.last - w.first + 1, static_cast<int>(0.5 * kRate));
}

TEST_F(ZeroConfigurationTest, NoReferencePoseInTheTrialIsAnError) {
  const SyntheticTrial crouch = Crouch(2.0);
  try {
    FindReferenceWindow(crouch.markers, Labels(crouch.markers), "zero");
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("'zero' pose"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("legs not extended"), std::string::npos) << e.what();
  }
}

TEST_F(ZeroConfigurationTest, ArmsMustMatchTheNamedPose) {
  const SyntheticTrial t = Stand(1.0, "tpose");
  EXPECT_EQ(ReferencePoseProblem(t.markers, Labels(t.markers), 0, 50, "tpose"), "");
  EXPECT_NE(ReferencePoseProblem(t.markers, Labels(t.markers), 0, 50, "zero").find("arm"), std::string::npos);
}

TEST_F(ZeroConfigurationTest, MissingShoulderMarkerIsNamed) {
  SyntheticTrial t = Stand(1.0);
  const LabelledMarkers lm = Labels(t.markers);
  for (auto& f : t.markers.frames) f.col(lm.columns[lm.left_shoulder]).setConstant(kMissing);
  FrameWindow w;
  w.first = 0;
  w.last = 100;
  try {
    MeasureZeroConfiguration(t.markers, lm, w);
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("shoulder marker LSHO"), std::string::npos) << e.what();
  }
}

TEST_F(ZeroConfigurationTest, AChainThatNeverMovesIsUnobservable) {
  const SyntheticTrial zero = Stand(2.0);
  const LabelledMarkers lm = Labels(zero.markers);
  CalibrationOptions o;
  try {
    Calibrate(db_, zero.markers, lm, zero.markers, lm, o);  // the stand as its own ROM trial
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("never moves"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unobservable"), std::string::npos) << e.what();
  }
}

TEST_F(ZeroConfigurationTest, TooFewFramesIsNamed) {
  const SyntheticTrial zero = Stand(2.0);
  SyntheticTrialOptions ro;
  ro.motion = SyntheticMotion::kRom;
  ro.seconds = 0.1;
  ro.rate_hz = kRate;
  const SyntheticTrial rom = MakeSyntheticTrial(truth_, ro);
  const LabelledMarkers lm = Labels(zero.markers);
  try {
    Calibrate(db_, zero.markers, lm, rom.markers, lm, CalibrationOptions{});
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("usable in only"), std::string::npos) << e.what();
  }
}

TEST_F(ZeroConfigurationTest, GivenFramesNotInThePoseAreRefused) {
  const SyntheticTrial crouch = Crouch(1.0);
  const LabelledMarkers lm = Labels(crouch.markers);
  CalibrationOptions o;
  o.zero_first = 0;
  o.zero_last = 60;
  try {
    Calibrate(db_, crouch.markers, lm, crouch.markers, lm, o);
    FAIL();
  } catch (const CalibrationError& e) {
    EXPECT_NE(std::string(e.what()).find("are not the 'zero' pose"), std::string::npos) << e.what();
  }
}

TEST_F(ZeroConfigurationTest, ReuseKeepsAxesAndMeasuresNewMarkers) {
  // a second session: the markers were re-applied a little elsewhere (the shoulder pair on the
  // same spots, as Section 5 requires); only a new zero trial is recorded
  PerformerModel session2 = truth_;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (ModelMarker& m : session2.markers) {
    if (m.name != "LSHO" && m.name != "RSHO") m.y_part += Eigen::Vector3d(u(rng), u(rng), u(rng));
  }
  SyntheticTrialOptions o;
  o.motion = SyntheticMotion::kZero;
  o.seconds = 2.0;
  o.rate_hz = kRate;
  const SyntheticTrial zero2 = MakeSyntheticTrial(session2, o);
  const PerformerModel reused = ReuseModel(truth_, zero2.markers, Labels(zero2.markers), CalibrationOptions{});
  for (int j = 0; j < db_.num_joints(); ++j) {
    EXPECT_EQ(reused.kinematics.joint(j).q_B, truth_.kinematics.joint(j).q_B) << db_.joint(j).name;
  }
  // new marker positions at zero configuration, within 1 mm of the second session's truth
  const std::vector<BodyPoint> want = session2.BodyPoints(), got = reused.BodyPoints();
  ASSERT_EQ(reused.markers.size(), session2.markers.size());
  for (size_t i = 0; i < want.size(); ++i) {
    const int k = reused.MarkerIndex(session2.markers[i].name);
    EXPECT_LT((got[k].p0_B - want[i].p0_B).norm(), 1e-3) << session2.markers[i].name;
  }
}

}  // namespace
}  // namespace mimic
