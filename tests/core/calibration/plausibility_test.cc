// Plausibility of a performer model (segments, hips, shoulders, chain fits against the noise), the
// anthropometric predictions behind it, and the check for markers whose label cannot be right.
#include "core/calibration/plausibility.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/calibration/anthropometry.h"
#include "core/calibration/calibrate.h"
#include "core/calibration/marker_check.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kMm = 1e-3;

bool AnyContains(const std::vector<std::string>& lines, const std::string& a, const std::string& b = "") {
  for (const std::string& l : lines) {
    if (l.find(a) != std::string::npos && l.find(b) != std::string::npos) return true;
  }
  return false;
}

std::string Join(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

PerformerModel Performer() { return MakeSyntheticPerformer(KinematicModel::Db()); }

void MoveAxis(PerformerModel& m, const std::string& joint, const Eigen::Vector3d& delta) {
  const int j = m.kinematics.JointIndex(joint);
  ASSERT_GE(j, 0) << joint;
  m.kinematics.SetAxisPoint(j, m.kinematics.joint(j).q_B + delta);
}

TEST(Plausibility, TheSyntheticPerformerIsAHumanBody) {
  const ModelAssessment a = AssessModel(Performer(), 0.2 * kMm);
  EXPECT_TRUE(a.plausible()) << Join(a.problems);
  ASSERT_TRUE(a.stature.has_value());
  EXPECT_GT(*a.stature, 1.6);
  EXPECT_LT(*a.stature, 2.0);
}

TEST(Plausibility, ALongForearmOnOneSideIsNamedWithTheRangeAndItsSource) {
  PerformerModel m = Performer();
  for (const char* joint : {"l_wrist_flex", "l_wrist_dev"}) MoveAxis(m, joint, {0.0, 0.0, -0.2});
  const ModelAssessment a = AssessModel(m, 0.2 * kMm);
  EXPECT_FALSE(a.plausible());
  EXPECT_TRUE(AnyContains(a.problems, "the left forearm is", "apart (more than 10 %)")) << Join(a.problems);
  EXPECT_TRUE(AnyContains(a.problems, "the left forearm is", "Winter 2009")) << Join(a.problems);
  EXPECT_FALSE(AnyContains(a.problems, "the right forearm is")) << Join(a.problems);
}

TEST(Plausibility, AHipWidthFarFromThePelvisMarkersIsNamed) {
  PerformerModel m = Performer();
  MoveAxis(m, "l_hip_abd", {0.0, 0.08, 0.0});
  MoveAxis(m, "r_hip_abd", {0.0, -0.08, 0.0});
  const ModelAssessment a = AssessModel(m, 0.2 * kMm);
  EXPECT_TRUE(AnyContains(a.problems, "the hip width is", "Harrington 2007")) << Join(a.problems);
  // one hip moved: the two sides differ from the pelvis's midline
  PerformerModel one = Performer();
  MoveAxis(one, "l_hip_abd", {0.0, 0.03, 0.0});
  EXPECT_TRUE(AnyContains(AssessModel(one, 0.2 * kMm).problems, "the left hip centre is"));
}

TEST(Plausibility, ShoulderCentresAgainstTheShoulderMarkers) {
  PerformerModel m = Performer();
  for (const char* joint : {"l_shoulder_abd", "l_shoulder_rot"}) MoveAxis(m, joint, {0.0, -0.1, 0.0});
  const ModelAssessment a = AssessModel(m, 0.2 * kMm);
  EXPECT_TRUE(AnyContains(a.problems, "the shoulder width is", "between the shoulder markers")) << Join(a.problems);
  EXPECT_TRUE(AnyContains(a.problems, "the left shoulder centre is")) << Join(a.problems);
}

// HDM05's T-pose take calibrates with its waist_yaw axis 424 mm right of the midline (the trial
// hardly turns the trunk): the spine's axes must lie near the mid-sagittal plane.
TEST(Plausibility, SpineAxesOffTheMidlineAreNamedWithTheDistance) {
  PerformerModel m = Performer();
  MoveAxis(m, "waist_yaw", {0.0, -0.424, 0.0});
  const double y = m.kinematics.joint(m.kinematics.JointIndex("waist_yaw")).q_B.y();
  const ModelAssessment a = AssessModel(m, 0.2 * kMm);
  EXPECT_FALSE(a.plausible());
  char expected[80];
  std::snprintf(expected, sizeof(expected), "the waist_yaw axis passes %.0f mm right of the body's midline", -y / kMm);
  EXPECT_TRUE(AnyContains(a.problems, expected, "within 45 mm of it (half a lumbar vertebral body, Panjabi 1992"))
      << Join(a.problems);
  EXPECT_TRUE(AnyContains(a.problems, "the waist_yaw axis", "from the pelvis's mid-plane")) << Join(a.problems);
  EXPECT_FALSE(AnyContains(a.problems, "waist_roll")) << Join(a.problems);
  EXPECT_FALSE(AnyContains(a.problems, "neck_")) << Join(a.problems);
  // the neck against B's x-z plane
  PerformerModel neck = Performer();
  MoveAxis(neck, "neck_roll", {0.0, 0.06, 0.0});
  const ModelAssessment b = AssessModel(neck, 0.2 * kMm);
  EXPECT_TRUE(AnyContains(b.problems, "the neck_roll axis passes", "mm left of the body's midline")) << Join(b.problems);
  EXPECT_FALSE(AnyContains(b.problems, "neck_yaw")) << Join(b.problems);
  // within the tolerance
  PerformerModel near = Performer();
  MoveAxis(near, "waist_roll", {0.0, 0.03, 0.0});
  MoveAxis(near, "neck_yaw", {0.0, -0.03, 0.0});
  EXPECT_TRUE(AssessModel(near, 0.2 * kMm).plausible()) << Join(AssessModel(near, 0.2 * kMm).problems);
  EXPECT_THROW(AssessModel(near, kMm, PlausibilityOptions{.spine_midline_tolerance = 0.0}), std::invalid_argument);
}

// A pelvis 6 cm to the left of the shoulder markers' midpoint (the trunk shifted sideways): waist
// axes at the pelvis's midline are on the body's midline, those 6 cm off it are not.
TEST(Plausibility, TheWaistMayFollowThePelvissMidPlane) {
  PerformerShape shape;
  shape.pelvis_offset = {0.0, 0.06, 0.0};
  PerformerModel m = MakeSyntheticPerformer(KinematicModel::Db(), shape);
  for (const char* joint : {"waist_roll", "waist_yaw"}) MoveAxis(m, joint, {0.0, 0.06, 0.0});
  const ModelAssessment a = AssessModel(m, 0.2 * kMm);
  EXPECT_FALSE(AnyContains(a.problems, "waist_")) << Join(a.problems);
  PerformerModel centred = Performer();
  for (const char* joint : {"waist_roll", "waist_yaw"}) MoveAxis(centred, joint, {0.0, 0.06, 0.0});
  const ModelAssessment b = AssessModel(centred, 0.2 * kMm);
  EXPECT_TRUE(AnyContains(b.problems, "the waist_roll axis passes", "mm left of the body's midline")) << Join(b.problems);
  EXPECT_TRUE(AnyContains(b.problems, "the waist_yaw axis passes", "mm left of the body's midline")) << Join(b.problems);
}

TEST(Plausibility, ChainVerdictsAgainstTheNoise) {
  PerformerModel m = Performer();
  m.chains["left_arm"] = {.frames_used = 100, .frames_skipped = 0, .rms_residual = 0.3 * kMm, .iterations = 9,
                          .termination = "CONVERGENCE"};
  m.chains["right_arm"] = {.frames_used = 100, .frames_skipped = 0, .rms_residual = 8.0 * kMm, .iterations = 40,
                           .termination = "CONVERGENCE"};
  m.chains["left_leg"] = {.frames_used = 100, .frames_skipped = 0, .rms_residual = 0.3 * kMm, .iterations = 101,
                          .termination = "NO_CONVERGENCE"};
  m.chains["right_leg"] = {.frames_used = 100, .frames_skipped = 0, .rms_residual = 0.3 * kMm, .iterations = 9,
                           .termination = "CONVERGENCE"};
  const ModelAssessment a = AssessModel(m, 0.1 * kMm);
  EXPECT_NEAR(a.noise, 0.2 * kMm, 1e-12);  // the noise floor
  ASSERT_EQ(a.chains.size(), 4u);
  for (const ChainVerdict& v : a.chains) {
    EXPECT_EQ(v.ok, v.chain == "left_arm" || v.chain == "right_leg") << v.chain << ": " << v.text;
  }
  EXPECT_TRUE(AnyContains(a.problems, "chain right_arm: RMS 8.0 mm, 40 x the marker noise")) << Join(a.problems);
  EXPECT_TRUE(AnyContains(a.problems, "chain left_leg: did not converge (NO_CONVERGENCE after 101")) << Join(a.problems);
  // with a noise of 1 mm the right arm's 8 mm is within 12 x
  const ModelAssessment b = AssessModel(m, 1.0 * kMm);
  EXPECT_FALSE(AnyContains(b.problems, "chain right_arm")) << Join(b.problems);
  // soft tissue: when every chain sits at 20 mm, one at 40 mm is within 2.5 x their median
  for (auto& [name, c] : m.chains) c = {.frames_used = 100, .rms_residual = 20 * kMm, .termination = "CONVERGENCE"};
  m.chains["right_arm"].rms_residual = 40 * kMm;
  EXPECT_TRUE(AssessModel(m, 1.0 * kMm).plausible()) << Join(AssessModel(m, 1.0 * kMm).problems);
  m.chains["right_arm"].rms_residual = 60 * kMm;
  EXPECT_TRUE(AnyContains(AssessModel(m, 1.0 * kMm).problems, "chain right_arm: RMS 60.0 mm"));
  EXPECT_THROW(AssessModel(m, kMm, PlausibilityOptions{.far_above_noise = 1.0}), std::invalid_argument);
  EXPECT_THROW(AssessModel(m, kMm, PlausibilityOptions{.far_above_chains = 0.5}), std::invalid_argument);
}

TEST(DominantMarker, OneMarkerFarWorseThanTheRest) {
  std::vector<MarkerResidualStats> stats;
  for (int i = 0; i < 10; ++i) stats.push_back({"M" + std::to_string(i), 100, 100, 1.0, (10.0 + i) * kMm, 30 * kMm});
  EXPECT_FALSE(DominantMarker(stats).has_value());
  stats[4].rms = 538 * kMm;
  const auto d = DominantMarker(stats);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->name, "M4");
  // the worst marker at less than 3 times the next does not dominate
  stats[4].rms = 50 * kMm;
  EXPECT_FALSE(DominantMarker(stats).has_value());
}

TEST(Anthropometry, HarringtonHipCentresOfASymmetricPelvis) {
  PelvisLandmarks p;
  p.left_asis = {0.1, 0.125, 0.0};
  p.right_asis = {0.1, -0.125, 0.0};
  p.mid_psis = {-0.06, 0.0, 0.0};
  EXPECT_NEAR(p.width(), 0.25, 1e-12);
  EXPECT_NEAR(p.depth(), 0.16, 1e-12);
  const auto c = HarringtonHipCentres(p);
  const Eigen::Vector3d left(0.1 - (0.24 * 0.16 + 0.0099), 0.33 * 0.25 + 0.0073, -(0.30 * 0.25 + 0.0109));
  EXPECT_TRUE(c[0].isApprox(left, 1e-12)) << c[0].transpose();
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3d(left.x(), -left.y(), left.z()), 1e-12)) << c[1].transpose();
  EXPECT_NEAR((c[0] - c[1]).norm(), HarringtonHipWidth(0.25), 1e-12);
  EXPECT_NEAR(HarringtonHipWidth(0.25), 0.66 * 0.25 + 0.0146, 1e-12);
}

// A two-part trial for the noise and the marker check: a rigid "pelvis" of 3 markers and a "thigh"
// of 3 markers swinging about the hip, with noise.
struct TwoParts {
  MarkerTrial trial;
  LabelledMarkers markers;
  ZeroConfiguration zero;
};

TwoParts MakeTwoParts(double noise, int frames = 200) {
  TwoParts t;
  const std::vector<Eigen::Vector3d> pelvis = {{0.1, 0.12, 0.0}, {0.1, -0.12, 0.0}, {-0.1, 0.0, 0.02}};
  const std::vector<Eigen::Vector3d> thigh = {{0.0, 0.15, -0.2}, {0.06, 0.1, -0.25}, {0.0, 0.14, -0.4}};
  const Eigen::Vector3d hip(0.0, 0.09, -0.08);
  for (size_t i = 0; i < pelvis.size(); ++i) {
    t.markers.names.push_back("P" + std::to_string(i));
    t.markers.parts.push_back(BodyPart::kPelvis);
  }
  for (size_t i = 0; i < thigh.size(); ++i) {
    t.markers.names.push_back("T" + std::to_string(i));
    t.markers.parts.push_back(BodyPart::kLeftUpperLeg);
  }
  for (int i = 0; i < t.markers.size(); ++i) t.markers.columns.push_back(i);
  t.trial.source = "two_parts";
  t.trial.rate_hz = 100.0;
  t.trial.labels = t.markers.names;
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, noise);
  for (int f = 0; f < frames; ++f) {
    const double s = f / 100.0;
    const Eigen::Isometry3d X_world_pelvis = Eigen::Translation3d(0.3 * s, 0.0, 1.0) *
                                             Eigen::AngleAxisd(0.2 * std::sin(s), Eigen::Vector3d::UnitZ());
    const Eigen::Matrix3d swing = Eigen::AngleAxisd(0.6 * std::sin(3 * s), Eigen::Vector3d::UnitY()).toRotationMatrix();
    Eigen::Matrix3Xd frame(3, t.markers.size());
    for (size_t i = 0; i < pelvis.size(); ++i) frame.col(i) = X_world_pelvis * pelvis[i];
    for (size_t i = 0; i < thigh.size(); ++i) frame.col(3 + i) = X_world_pelvis * (hip + swing * (thigh[i] - hip));
    for (int c = 0; c < frame.cols(); ++c) frame.col(c) += Eigen::Vector3d(n(rng), n(rng), n(rng));
    t.trial.frames.push_back(frame);
  }
  for (size_t i = 0; i < pelvis.size(); ++i) t.zero.p_ref_B.push_back(pelvis[i]);
  for (size_t i = 0; i < thigh.size(); ++i) t.zero.p_ref_B.push_back(thigh[i]);
  t.zero.seen.assign(t.markers.size(), true);
  return t;
}

TEST(RigidBodyNoise, IsTheRigidFitResidualOfThePartsWithThreeMarkers) {
  const TwoParts clean = MakeTwoParts(0.0);
  EXPECT_LT(RigidBodyNoise(clean.trial, 0, 199, clean.markers, clean.zero), 1e-9);
  const TwoParts noisy = MakeTwoParts(1.0 * kMm);
  // 3 coordinates of noise of 1 mm, less the 6 of 9 the fit absorbs: sqrt(3 * 3 / 9) = 1 mm
  const double noise = RigidBodyNoise(noisy.trial, 0, 199, noisy.markers, noisy.zero);
  EXPECT_GT(noise, 0.8 * kMm);
  EXPECT_LT(noise, 1.2 * kMm);
}

TEST(MarkerCheck, AMislabelledMarkerIsFoundWithItsFramesAndNeighbour) {
  TwoParts t = MakeTwoParts(1.0 * kMm);
  // T1 is another marker 1.4 m away in frames 50-149
  for (int f = 50; f < 150; ++f) t.trial.frames[f].col(4) += Eigen::Vector3d(0.0, 1.4, 0.3);
  const std::vector<MarkerOutlier> found = FindMarkerOutliers(t.trial, 0, 199, t.markers, t.zero);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].marker, 4);
  EXPECT_EQ(found[0].frames_bad, 100);
  EXPECT_EQ(found[0].frames_seen, 200);
  EXPECT_EQ(found[0].bad_frames.front(), 50);
  EXPECT_EQ(found[0].bad_frames.back(), 149);
  const std::string text = found[0].Describe(t.markers);
  EXPECT_NE(text.find("T1: 100 of 200 frames"), std::string::npos) << text;
  EXPECT_NE(text.find("from T0"), std::string::npos) << text;
  // a swing of the thigh is not a mislabelled marker
  EXPECT_TRUE(FindMarkerOutliers(MakeTwoParts(1.0 * kMm).trial, 0, 199, t.markers, t.zero).empty());
}

TEST(MarkerCheck, WithoutMarkersRenumbersTheShoulders) {
  LabelledMarkers m;
  m.names = {"A", "LSHO", "B", "RSHO"};
  m.parts.assign(4, BodyPart::kTorso);
  m.columns = {0, 1, 2, 3};
  m.weights = {1.0, 2.0, 3.0, 4.0};
  m.left_shoulder = 1;
  m.right_shoulder = 3;
  const LabelledMarkers out = WithoutMarkers(m, {0, 2});
  EXPECT_EQ(out.names, (std::vector<std::string>{"LSHO", "RSHO"}));
  EXPECT_EQ(out.left_shoulder, 0);
  EXPECT_EQ(out.right_shoulder, 1);
  EXPECT_EQ(out.weights, (std::vector<double>{2.0, 4.0}));
}

}  // namespace
}  // namespace mimic
