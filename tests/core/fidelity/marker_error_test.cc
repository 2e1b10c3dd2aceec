// PostureMarkerError: the performer model's markers at a posture against measured markers, as the
// median over the markers seen. Measured markers made by forward kinematics of the same posture give
// 0; known displacements give their median; markers not seen are left out.

#include <algorithm>
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "core/fidelity/joint_series.h"
#include "core/fidelity/marker_error.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

class MarkerErrorTest : public ::testing::Test {
 protected:
  MarkerErrorTest() : model_(MakeSyntheticPerformer(KinematicModel::Db())), error_(model_) {
    theta_ = Eigen::VectorXd::Zero(model_.kinematics.num_joints());
    theta_[model_.kinematics.JointIndex("l_elbow")] = 0.8;
    theta_[model_.kinematics.JointIndex("r_shoulder_flex")] = -0.6;
    theta_[model_.kinematics.JointIndex("waist_yaw")] = 0.3;
    theta_[model_.kinematics.JointIndex("l_knee")] = 0.5;
    r_ = Eigen::Vector3d(0.1, -0.05, 1.2);
    p_ = Eigen::Vector3d(0.3, 1.1, 1.35);
    y_ = Markers(theta_);
  }
  // the model's markers at (r_, p_, theta) by forward kinematics
  Eigen::Matrix3Xd Markers(const Eigen::VectorXd& theta) const {
    KinematicsWorkspace ws(model_.kinematics);
    UpdateKinematics(model_.kinematics, r_, p_, theta, ws);
    const std::vector<BodyPoint> points = model_.BodyPoints();
    Eigen::Matrix3Xd y(3, points.size());
    for (size_t i = 0; i < points.size(); ++i) y.col(static_cast<Eigen::Index>(i)) = PointInWorld(ws, points[i]);
    return y;
  }

  const PerformerModel model_;
  PostureMarkerError error_;
  Eigen::VectorXd theta_;
  Eigen::Vector3d r_, p_;
  Eigen::Matrix3Xd y_;
};

TEST_F(MarkerErrorTest, ThePostureThatMadeTheMarkersHasNoError) {
  ASSERT_EQ(error_.num_markers(), static_cast<int>(model_.markers.size()));
  EXPECT_LT(error_.Median(r_, p_, theta_, y_), 1e-12);
}

TEST_F(MarkerErrorTest, AShiftOfEveryMarkerIsTheMedian) {
  Eigen::Matrix3Xd y = y_;
  y.colwise() += Eigen::Vector3d(0.003, -0.004, 0.0);
  EXPECT_NEAR(error_.Median(r_, p_, theta_, y), 0.005, 1e-12);
}

TEST_F(MarkerErrorTest, MarkersNotSeenAreLeftOut) {
  // marker i moved by i mm; every third marker not seen
  Eigen::Matrix3Xd y = y_;
  std::vector<double> seen;
  for (int i = 0; i < y.cols(); ++i) {
    if (i % 3 == 0) {
      y.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    y(2, i) += 1e-3 * i;
    seen.push_back(1e-3 * i);
  }
  std::sort(seen.begin(), seen.end());
  const size_t n = seen.size();
  const double median = n % 2 ? seen[n / 2] : 0.5 * (seen[n / 2 - 1] + seen[n / 2]);
  EXPECT_NEAR(error_.Median(r_, p_, theta_, y), median, 1e-12);
  y.setConstant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(std::isnan(error_.Median(r_, p_, theta_, y)));
}

TEST_F(MarkerErrorTest, AnotherPostureOfOneJointMovesOnlyTheMarkersBeyondIt) {
  // the left elbow 0.3 rad further: the forearm and hand markers move, the others do not
  Eigen::VectorXd theta = theta_;
  theta[model_.kinematics.JointIndex("l_elbow")] += 0.3;
  const Eigen::Matrix3Xd moved = Markers(theta);
  int beyond = 0;
  for (int i = 0; i < moved.cols(); ++i) beyond += (moved.col(i) - y_.col(i)).norm() > 1e-6;
  ASSERT_GT(beyond, 0);
  ASSERT_LT(beyond, moved.cols() / 2);  // fewer than half the markers: the median is 0
  EXPECT_LT(error_.Median(r_, p_, theta, y_), 1e-12);
  // the whole arm of markers seen only: then the median is a forearm marker's displacement
  Eigen::Matrix3Xd y = y_;
  std::vector<double> d;
  for (int i = 0; i < moved.cols(); ++i) {
    const double di = (moved.col(i) - y_.col(i)).norm();
    if (di > 1e-6) {
      d.push_back(di);
    } else {
      y.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  }
  std::sort(d.begin(), d.end());
  const double median = d.size() % 2 ? d[d.size() / 2] : 0.5 * (d[d.size() / 2 - 1] + d[d.size() / 2]);
  EXPECT_GT(median, 0.01);
  EXPECT_NEAR(error_.Median(r_, p_, theta, y), median, 1e-12);
}

TEST_F(MarkerErrorTest, WrongSizesAreAnError) {
  EXPECT_THROW(error_.Median(r_, p_, theta_.head(10), y_), FidelityError);
  EXPECT_THROW(error_.Median(r_, p_, theta_, y_.leftCols(3)), FidelityError);
}

}  // namespace
}  // namespace mimic

namespace mimic {
namespace {

TEST_F(MarkerErrorTest, OverATakeTheRobotIsTakenAtTheFrameTimePlusTheLag) {
  // the robot holds theta_ until 5 s, then the left elbow is 0.3 rad further
  Eigen::VectorXd later = theta_;
  later[model_.kinematics.JointIndex("l_elbow")] += 0.3;
  JointSeriesBuilder b(model_.kinematics.num_joints());
  for (int64_t k = 0; k <= 1000; ++k) {
    const int64_t t = k * 10'000'000;  // 100 Hz, 0-10 s
    const Eigen::VectorXd& q = t < 5'000'000'000 ? theta_ : later;
    b.Add(t, std::span<const double>(q.data(), q.size()));
  }
  const JointSeries robot = b.Build();
  // frames at 1, 2, 3, 4 s seeing the arm markers only (those the elbow moves), and one after the end
  Eigen::Matrix3Xd arm = y_;
  const Eigen::Matrix3Xd moved = Markers(later);
  for (int i = 0; i < arm.cols(); ++i) {
    if ((moved.col(i) - y_.col(i)).norm() < 1e-6) arm.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
  }
  std::vector<PoseFrame> frames;
  for (int s : {4, 2, 1, 3, 20}) frames.push_back({s * 1'000'000'000LL, r_, p_, 0.001 * s, arm});

  const MarkerErrorFigures at0 = PostureMarkerErrors(model_, frames, robot, 0.0);
  EXPECT_EQ(at0.frames, 4);  // the frame at 20 s is beyond the robot's series
  EXPECT_LT(at0.max, 1e-12);
  EXPECT_EQ(at0.t_ns.front(), 1'000'000'000);  // in time order
  EXPECT_NEAR(at0.ik_median, 0.0025, 1e-12);
  // 1.5 s later the frames at 4 s see the robot after its change
  const MarkerErrorFigures later_fig = PostureMarkerErrors(model_, frames, robot, 1.5);
  ASSERT_EQ(later_fig.frames, 4);
  EXPECT_GT(later_fig.per_frame[3], 0.01);
  EXPECT_LT(later_fig.per_frame[2], 1e-12);
  EXPECT_NEAR(later_fig.max, later_fig.per_frame[3], 1e-15);
}

}  // namespace
}  // namespace mimic
