#include "core/ik/pose_initializer.h"

#include <vector>

#include <gtest/gtest.h>

#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

using ik_test::kDeg;

constexpr double kExact = 1e-8;           // rad or m, noise-free data
constexpr double kNoisyAngle = 1.0 * kDeg; // 0.2 mm noise on markers 5-10 cm from the joints

class PoseInitializerTest : public ::testing::Test {
 protected:
  PoseInitializerTest()
      : markers_(ik_test::MakeMarkers(model_)), residual_(model_, markers_, {}, IkBounds::kHuman) {}

  // Truth of frame k of a noise-free, fully visible trial, and the unknowns the initialiser writes.
  struct Frame {
    Eigen::Matrix3Xd y;
    std::vector<double> x_true;
  };
  Frame MakeFrame(int k, double noise = 0.0) const {
    ik_test::TrialOptions o;
    o.num_frames = k + 1;
    o.noise = noise;
    o.occlusion = 0.0;
    const ik_test::Trial trial = ik_test::MakeTrial(model_, o);
    Frame f{trial.frames[k], std::vector<double>(residual_.num_unknowns())};
    for (int c = 0; c < 3; ++c) {
      f.x_true[c] = trial.r[k][c];
      f.x_true[3 + c] = trial.d[k][c];
    }
    for (int e = 0; e < residual_.num_estimated(); ++e) {
      f.x_true[6 + e] = trial.theta[k][residual_.EstimatedJoint(e)];
    }
    return f;
  }

  std::vector<int> AllBut(const std::vector<int>& hidden) const {
    std::vector<int> used;
    for (int i = 0; i < residual_.num_markers(); ++i) {
      if (std::find(hidden.begin(), hidden.end(), i) == hidden.end()) used.push_back(i);
    }
    return used;
  }

  std::vector<int> MarkersOn(BodyPart part) const {
    std::vector<int> out;
    for (int i = 0; i < residual_.num_markers(); ++i) {
      if (markers_[i].link == model_.PartLink(part)) out.push_back(i);
    }
    return out;
  }

  int Unknown(const char* joint) const { return 6 + residual_.EstimatedIndex(model_.JointIndex(joint)); }

  const KinematicModel model_ = KinematicModel::Db();
  const std::vector<BodyPoint> markers_;
  const MarkerResidual residual_;
};

TEST_F(PoseInitializerTest, LowerArmAndHandAreOneRigidSegment) {
  // 15 parts; the wrists are held at 0, so each hand moves with its lower arm
  const PoseInitializer init(residual_);
  EXPECT_EQ(init.num_segments(), 13);
}

TEST_F(PoseInitializerTest, NoiseFreeFullyVisibleFramesAreRecoveredExactly) {
  PoseInitializer init(residual_);
  const std::vector<double> zeros(residual_.num_unknowns(), 0.0);
  std::vector<double> x(residual_.num_unknowns());
  for (int k : {0, 97, 311, 640}) {
    const Frame f = MakeFrame(k);
    const PoseInitializer::Summary s = init.Initialize(AllBut({}), f.y, zeros.data(), false, x.data());
    EXPECT_EQ(s.segments_fitted, 13);
    EXPECT_EQ(s.joints_solved, 22);
    EXPECT_TRUE(s.root_from_fit);
    for (int u = 0; u < residual_.num_unknowns(); ++u) {
      EXPECT_NEAR(x[u], f.x_true[u], kExact) << "frame " << k << " unknown " << u;
    }
  }
}

TEST_F(PoseInitializerTest, NoisyMarkersGiveCloseAngles) {
  PoseInitializer init(residual_);
  const std::vector<double> zeros(residual_.num_unknowns(), 0.0);
  std::vector<double> x(residual_.num_unknowns());
  const Frame f = MakeFrame(200, 0.2e-3);
  init.Initialize(AllBut({}), f.y, zeros.data(), false, x.data());
  for (int e = 0; e < residual_.num_estimated(); ++e) EXPECT_NEAR(x[6 + e], f.x_true[6 + e], kNoisyAngle) << e;
}

TEST_F(PoseInitializerTest, AHiddenShankIsFittedFromTheKneeAndAnkleAxes) {
  // every left-shank marker hidden: its pose follows from the knee axis (fixed in the thigh) and
  // the ankle axis (fixed in the foot), both fitted from their own markers
  PoseInitializer init(residual_);
  const std::vector<double> zeros(residual_.num_unknowns(), 0.0);
  std::vector<double> x(residual_.num_unknowns());
  const Frame f = MakeFrame(150);
  const PoseInitializer::Summary s =
      init.Initialize(AllBut(MarkersOn(BodyPart::kLeftLowerLeg)), f.y, zeros.data(), false, x.data());
  EXPECT_EQ(s.segments_fitted, 13);
  EXPECT_NEAR(x[Unknown("l_knee")], f.x_true[Unknown("l_knee")], kExact);
  EXPECT_NEAR(x[Unknown("l_ankle")], f.x_true[Unknown("l_ankle")], kExact);
}

TEST_F(PoseInitializerTest, AnUnfittableSegmentLeavesItsJointsAtTheDefaults) {
  // the head has no child segment and only its neck centre in common with the torso: with one
  // marker left it cannot be fitted, and the neck takes the caller's defaults
  PoseInitializer init(residual_);
  std::vector<double> defaults(residual_.num_unknowns(), 0.0);
  defaults[Unknown("neck_yaw")] = 0.123;
  std::vector<double> x(residual_.num_unknowns());
  const Frame f = MakeFrame(150);
  const std::vector<int> head = MarkersOn(BodyPart::kHead);
  const PoseInitializer::Summary s =
      init.Initialize(AllBut({head[0], head[1]}), f.y, defaults.data(), false, x.data());
  EXPECT_EQ(s.segments_fitted, 12);
  EXPECT_EQ(x[Unknown("neck_yaw")], 0.123);
  EXPECT_EQ(x[Unknown("neck_pitch")], 0.0);
  // the rest is still exact
  EXPECT_NEAR(x[Unknown("l_elbow")], f.x_true[Unknown("l_elbow")], kExact);
  EXPECT_NEAR(x[Unknown("waist_yaw")], f.x_true[Unknown("waist_yaw")], kExact);
}

TEST_F(PoseInitializerTest, RootComesFromThePelvisWhenTheTorsoIsHidden) {
  // torso hidden, arms hidden too (so the shoulders cannot rescue it), head hidden: the root pose
  // follows from the pelvis fit with the waist at its defaults, which puts the pelvis markers
  // exactly where they were measured
  PoseInitializer init(residual_);
  const std::vector<double> zeros(residual_.num_unknowns(), 0.0);
  std::vector<double> x(residual_.num_unknowns());
  const Frame f = MakeFrame(90);
  std::vector<int> hidden;
  for (BodyPart p : {BodyPart::kTorso, BodyPart::kHead, BodyPart::kLeftUpperArm, BodyPart::kRightUpperArm,
                     BodyPart::kLeftLowerArm, BodyPart::kRightLowerArm, BodyPart::kLeftHand,
                     BodyPart::kRightHand}) {
    for (int i : MarkersOn(p)) hidden.push_back(i);
  }
  const PoseInitializer::Summary s = init.Initialize(AllBut(hidden), f.y, zeros.data(), false, x.data());
  EXPECT_TRUE(s.root_from_fit);
  for (const char* j : {"waist_pitch", "waist_roll", "waist_yaw"}) EXPECT_EQ(x[Unknown(j)], 0.0) << j;
  MarkerResidual res = residual_;
  Eigen::Matrix3Xd p(3, res.num_markers());
  res.AllMarkerPositions(x.data(), p);
  for (int i : MarkersOn(BodyPart::kPelvis)) EXPECT_LT((p.col(i) - f.y.col(i)).norm(), kExact) << i;
  EXPECT_NEAR(x[Unknown("l_knee")], f.x_true[Unknown("l_knee")], kExact);
}

TEST_F(PoseInitializerTest, WithNothingFittableTheRootGoesToTheCentroidOrTheDefault) {
  PoseInitializer init(residual_);
  std::vector<double> defaults(residual_.num_unknowns(), 0.0);
  std::vector<double> x(residual_.num_unknowns());
  const Frame f = MakeFrame(10);
  const std::vector<int> two = {0, 20};  // two markers on different segments: nothing can be fitted
  PoseInitializer::Summary s = init.Initialize(two, f.y, defaults.data(), false, x.data());
  EXPECT_EQ(s.segments_fitted, 0);
  EXPECT_FALSE(s.root_from_fit);
  // identity rotation; at the default angles the two markers' centroid lands on the measured one
  MarkerResidual res = residual_;
  Eigen::Matrix3Xd p(3, res.num_markers());
  res.AllMarkerPositions(x.data(), p);
  EXPECT_LT(((p.col(0) + p.col(20)) - (f.y.col(0) + f.y.col(20))).norm(), kExact);
  EXPECT_EQ(Eigen::Vector3d(x[0], x[1], x[2]).norm(), 0.0);

  // with a default root, that is kept
  for (int k = 0; k < 6; ++k) defaults[k] = 0.1 * (k + 1);
  s = init.Initialize(two, f.y, defaults.data(), true, x.data());
  for (int k = 0; k < 6; ++k) EXPECT_EQ(x[k], defaults[k]) << k;
}

}  // namespace
}  // namespace mimic
