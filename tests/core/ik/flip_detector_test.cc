#include "core/ik/flip_detector.h"

#include <limits>

#include <gtest/gtest.h>

#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

class FlipDetectorTest : public ::testing::Test {
 protected:
  FlipDetectorTest()
      : model_(KinematicModel::Db()),
        markers_(ik_test::MakeMarkers(model_)),
        flex_(model_.JointIndex("l_shoulder_flex")),
        rot_(model_.JointIndex("l_shoulder_rot")),
        theta_(Eigen::VectorXd::Zero(model_.num_joints())),
        y_(Eigen::Matrix3Xd::Random(3, static_cast<int>(markers_.size()))) {}

  // Markers the joint moves, and all others.
  bool MovedBy(int joint, int marker) const {
    for (const ChainStep& s : model_.PathToLink(markers_[marker].link)) {
      if (s.joint == joint) return true;
    }
    return false;
  }

  KinematicModel model_;
  std::vector<BodyPoint> markers_;
  int flex_, rot_;
  Eigen::VectorXd theta_;
  Eigen::Matrix3Xd y_;
};

TEST_F(FlipDetectorTest, AJumpTheMarkersDoNotShowIsAFlip) {
  FlipDetector d(model_, markers_);
  EXPECT_EQ(d.Update(theta_, y_).jumped, 0u);  // first frame: nothing to compare with
  // the shoulder's flexion and rotation swap 0.5 rad while every marker stays within 1 cm
  theta_[flex_] += 0.5;
  theta_[rot_] -= 0.5;
  y_.array() += 0.01 / std::sqrt(3.0);
  const FlipVerdict v = d.Update(theta_, y_);
  EXPECT_EQ(v.jumped, (JointMask{1} << flex_) | (JointMask{1} << rot_));
  EXPECT_EQ(v.flipped, v.jumped);
  EXPECT_EQ(FlippedJointNames(model_, v.flipped), "l_shoulder_flex l_shoulder_rot");
  // the same step once more, the arm's markers now travelling 5 cm: a fast motion, no flip
  theta_[flex_] += 0.5;
  for (int i = 0; i < y_.cols(); ++i) {
    if (MovedBy(flex_, i)) y_(0, i) += 0.05;
  }
  const FlipVerdict fast = d.Update(theta_, y_);
  EXPECT_EQ(fast.jumped, JointMask{1} << flex_);
  EXPECT_EQ(fast.flipped, 0u);
}

TEST_F(FlipDetectorTest, OneMovingMarkerOfThePartsMakesItMotion) {
  FlipDetector d(model_, markers_);
  d.Update(theta_, y_);
  theta_[flex_] += 0.3;
  // one hand marker moved 3 cm (the hand is beyond the shoulder)
  const int hand = model_.PartLink(BodyPart::kLeftHand);
  for (int i = 0; i < y_.cols(); ++i) {
    if (markers_[i].link == hand) {
      y_(2, i) += 0.03;
      break;
    }
  }
  EXPECT_EQ(d.Update(theta_, y_).flipped, 0u);
  // a torso marker moving does not count: the shoulder does not move it
  theta_[flex_] += 0.3;
  const int torso = model_.PartLink(BodyPart::kTorso);
  for (int i = 0; i < y_.cols(); ++i) {
    if (markers_[i].link == torso) y_(2, i) += 0.1;
  }
  EXPECT_EQ(d.Update(theta_, y_).flipped, JointMask{1} << flex_);
}

TEST_F(FlipDetectorTest, AJointWhoseMarkersAreUnseenIsNotJudged) {
  FlipDetector d(model_, markers_);
  d.Update(theta_, y_);
  theta_[flex_] += 0.5;
  Eigen::Matrix3Xd hidden = y_;
  for (int i = 0; i < y_.cols(); ++i) {
    if (MovedBy(flex_, i)) hidden(1, i) = kNaN;
  }
  const FlipVerdict v = d.Update(theta_, hidden);
  EXPECT_EQ(v.jumped, JointMask{1} << flex_);
  EXPECT_EQ(v.flipped, 0u);
  // seen again but not in the previous frame: still not judged
  theta_[flex_] += 0.5;
  EXPECT_EQ(d.Update(theta_, y_).flipped, 0u);
  // seen in both
  theta_[flex_] += 0.5;
  EXPECT_EQ(d.Update(theta_, y_).flipped, JointMask{1} << flex_);
}

TEST_F(FlipDetectorTest, StepsAtTheThresholdsFollowTheOptions) {
  FlipOptions o;
  o.angle_jump = 0.1;
  o.marker_travel = 0.005;
  FlipDetector d(model_, markers_, o);
  d.Update(theta_, y_);
  theta_[flex_] += 0.09;  // below the jump
  EXPECT_EQ(d.Update(theta_, y_).jumped, 0u);
  theta_[flex_] += 0.11;
  y_.array() += 0.004 / std::sqrt(3.0);  // 4 mm: within the travel
  EXPECT_EQ(d.Update(theta_, y_).flipped, JointMask{1} << flex_);
  d.Reset();
  theta_[flex_] += 1.0;
  EXPECT_EQ(d.Update(theta_, y_).jumped, 0u);  // after Reset, a first frame again
}

TEST_F(FlipDetectorTest, BadSizesAndOptionsAreErrors) {
  FlipDetector d(model_, markers_);
  EXPECT_THROW(d.Update(theta_.head(10), y_), std::invalid_argument);
  EXPECT_THROW(d.Update(theta_, y_.leftCols(3)), std::invalid_argument);
  FlipOptions bad;
  bad.angle_jump = 0.0;
  EXPECT_THROW(FlipDetector(model_, markers_, bad), IkConfigError);
  bad = {};
  bad.marker_travel = std::numeric_limits<double>::infinity();
  EXPECT_THROW(FlipDetector(model_, markers_, bad), IkConfigError);
  std::vector<BodyPoint> wrong = markers_;
  wrong[0].link = 999;
  EXPECT_THROW(FlipDetector(model_, wrong), IkConfigError);
}

}  // namespace
}  // namespace mimic
