// The up axis of a trial detected from its markers (head and shoulders above the feet), and the
// rotations into mimic's z-up world.
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <gtest/gtest.h>

#include "core/capture/trc_reader.h"

namespace mimic {
namespace {

constexpr double kTol = 1e-12;

// A standing performer in mimic's z-up world: head and shoulder markers (columns 0-2), foot markers
// (3-4), leaning `lean_deg` forward; then expressed in a file whose up axis is `axis`.
MarkerTrial StandingTrial(const std::string& axis, double lean_deg = 0.0, int frames = 5) {
  const Eigen::Matrix3d R_file_world = RotationToZUp(axis).transpose();
  const Eigen::Matrix3d lean = Eigen::AngleAxisd(lean_deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const std::vector<Eigen::Vector3d> p_world = {{0.05, 0.0, 1.75}, {0.0, 0.19, 1.45}, {0.0, -0.19, 1.45},
                                                {0.1, 0.1, 0.05},  {0.1, -0.1, 0.05}};
  MarkerTrial t;
  t.source = "standing.trc";
  t.rate_hz = 60.0;
  t.labels = {"HEAD", "LSHO", "RSHO", "LTOE", "RTOE"};
  for (int f = 0; f < frames; ++f) {
    Eigen::Matrix3Xd frame(3, p_world.size());
    for (size_t i = 0; i < p_world.size(); ++i) {
      frame.col(i) = R_file_world * (lean * p_world[i] + Eigen::Vector3d(0.01 * f, 2.0, 0.0));
    }
    t.frames.push_back(frame);
  }
  return t;
}

const std::vector<int> kUpper = {0, 1, 2}, kLower = {3, 4};

TEST(RotationToZUp, EachAxisIsTurnedOntoZByAProperRotation) {
  const std::pair<const char*, Eigen::Vector3d> axes[] = {
      {"+x", Eigen::Vector3d::UnitX()},  {"-x", -Eigen::Vector3d::UnitX()}, {"+y", Eigen::Vector3d::UnitY()},
      {"-y", -Eigen::Vector3d::UnitY()}, {"+z", Eigen::Vector3d::UnitZ()},  {"-z", -Eigen::Vector3d::UnitZ()}};
  for (const auto& [name, v] : axes) {
    SCOPED_TRACE(name);
    const Eigen::Matrix3d R = RotationToZUp(name);
    EXPECT_NEAR(R.determinant(), 1.0, kTol);
    EXPECT_TRUE((R * R.transpose()).isIdentity(kTol));
    EXPECT_TRUE((R * v).isApprox(Eigen::Vector3d::UnitZ(), kTol));
  }
  EXPECT_TRUE(RotationToZUp("+y").isApprox(YUpToZUpRotation(), kTol));
  EXPECT_THROW(RotationToZUp("y"), std::invalid_argument);
  EXPECT_THROW(RotationToZUp("+w"), std::invalid_argument);
}

TEST(DetectUpAxis, FindsEveryAxisAndSaysHowFarTheMarkersAreApart) {
  for (const char* axis : {"+x", "-x", "+y", "-y", "+z", "-z"}) {
    SCOPED_TRACE(axis);
    const UpAxis up = DetectUpAxis(StandingTrial(axis), kUpper, kLower);
    EXPECT_EQ(up.axis, axis);
    EXPECT_EQ(up.frames, 5);
    EXPECT_NEAR(up.height, (1.75 + 1.45 + 1.45) / 3.0 - 0.05, 1e-9);
    EXPECT_NEAR(up.deviation_deg, std::atan2(0.1 - 0.05 / 3.0, up.height) * 180.0 / M_PI, 1e-9);  // feet forward
    EXPECT_NE(up.Describe().find(axis), std::string::npos) << up.Describe();
  }
}

TEST(DetectUpAxis, ALeaningPerformerStillGivesTheNearestAxisAndTheLean) {
  const UpAxis up = DetectUpAxis(StandingTrial("+y", 20.0), kUpper, kLower);
  EXPECT_EQ(up.axis, "+y");
  EXPECT_GT(up.deviation_deg, 15.0);  // 20 deg, less the feet's 3 deg forward of the head
  EXPECT_LT(up.deviation_deg, 20.0);
}

TEST(DetectUpAxis, RefusesAPerformerLyingDownOrNoUsableFrame) {
  try {
    DetectUpAxis(StandingTrial("+y", 50.0), kUpper, kLower);
    ADD_FAILURE() << "no error";
  } catch (const CaptureFileError& e) {
    EXPECT_NE(std::string(e.what()).find("standing.trc"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not upright"), std::string::npos) << e.what();
  }
  MarkerTrial t = StandingTrial("+z");
  for (Eigen::Matrix3Xd& f : t.frames) {
    f.col(3).setConstant(kMissing);
    f.col(4).setConstant(kMissing);
  }
  EXPECT_THROW(DetectUpAxis(t, kUpper, kLower), CaptureFileError);
  EXPECT_THROW(DetectUpAxis(StandingTrial("+z"), kUpper, std::vector<int>{}), CaptureFileError);
}

TEST(OrientTrial, RotatesAYUpTrialIntoZUpAndLeavesAZUpOneAlone) {
  MarkerTrial y_up = StandingTrial("+y");
  const MarkerTrial z_up = StandingTrial("+z");
  y_up.frames[1].col(2).setConstant(kMissing);
  const std::string line = OrientTrial(y_up, "auto", kUpper, kLower);
  EXPECT_NE(line.find("detected +y"), std::string::npos) << line;
  EXPECT_NE(line.find("rotated"), std::string::npos) << line;
  for (int f = 0; f < y_up.num_frames(); ++f) {
    for (int m = 0; m < y_up.num_markers(); ++m) {
      if (f == 1 && m == 2) {
        EXPECT_FALSE(y_up.visible(f, m));  // missing stays missing
      } else {
        EXPECT_TRUE(y_up.frames[f].col(m).isApprox(z_up.frames[f].col(m), 1e-12)) << f << " " << m;
      }
    }
  }
  MarkerTrial unchanged = StandingTrial("+z");
  EXPECT_NE(OrientTrial(unchanged, "auto", kUpper, kLower).find("as mimic's world"), std::string::npos);
  EXPECT_TRUE(unchanged.frames[0].isApprox(z_up.frames[0], 0.0));
  // a given axis is applied without looking at the markers
  MarkerTrial given = StandingTrial("-x");
  EXPECT_NE(OrientTrial(given, "-x", {}, {}).find("-x (given)"), std::string::npos);
  EXPECT_TRUE(given.frames[0].isApprox(z_up.frames[0], 1e-12));
}

}  // namespace
}  // namespace mimic
