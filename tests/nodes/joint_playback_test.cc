// Joint playback (mimic-replayer --joints) without DDS: poses from a joint CSV, their timing with
// lead-in, start, speed and loops, and errors that name the file and the field.
#include "nodes/joint_playback.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

namespace mimic::nodes {
namespace {

class JointPlaybackTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/joint_playback_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
    // 1 s at 100 Hz: every joint moves on its own sine, the root turns about z and moves along x
    for (int i = 0; i < 101; ++i) {
      const double t = 0.01 * i;
      clip_.frame.push_back(i + 1);
      clip_.time.push_back(t);
      clip_.r.push_back(Eigen::Vector3d(0, 0, 0.5 * t));
      clip_.d.push_back(Eigen::Vector3d(0.1 * t, 0, 0.9));
      Eigen::VectorXd q(db_.num_joints());
      for (int j = 0; j < db_.num_joints(); ++j) {
        const Joint& jt = db_.joint(j);
        q[j] = 0.5 * (jt.lower + jt.upper) + 0.2 * (jt.upper - jt.lower) * std::sin(2 * M_PI * t + j);
      }
      clip_.theta.push_back(q);
    }
    config_.joints = dir_ + "/clip.csv";
    WriteJointClipCsv(clip_, db_, config_.joints);
    clip_ = ReadJointClipCsv(config_.joints, db_);  // the file's precision: what playback must reproduce
  }
  const KinematicModel db_ = KinematicModel::Db();
  std::string dir_;
  JointClip clip_;
  JointPlaybackConfig config_;
};

TEST_F(JointPlaybackTest, PosesCarryTheFilesJointsAndRootAtItsTimes) {
  config_.lead_in = 0.0;
  const JointPlaybackCore core(db_, config_);
  EXPECT_EQ(core.frames_per_pass(), 101);
  EXPECT_NEAR(core.rate_hz(), 100.0, 1e-9);
  EXPECT_EQ(core.lead_in_frames(), 0);
  mimic_msgs::msg::BodyPose pose;
  const int64_t start = 5'000'000'000;
  for (int64_t k : {0, 1, 37, 100}) {
    ASSERT_TRUE(core.Fill(k, start, pose)) << k;
    EXPECT_EQ(pose.seq(), static_cast<uint64_t>(k));
    EXPECT_EQ(pose.source_seq(), static_cast<uint64_t>(k));
    EXPECT_EQ(pose.stamps().capture_ns(), start + 10'000'000 * k);
    EXPECT_EQ(pose.stamps().publish_ns(), 0);
    EXPECT_EQ(pose.status(), mimic_msgs::msg::POSE_OK);
    ASSERT_EQ(pose.num_joints(), 30u);
    for (int j = 0; j < 30; ++j) EXPECT_NEAR(pose.joint_angles()[j], clip_.theta[k][j], 1e-9) << k << " " << j;
    EXPECT_NEAR(pose.p_world_body()[0], clip_.d[k][0], 1e-9);
    EXPECT_NEAR(pose.r_world_body()[2], clip_.r[k][2], 1e-9);
    // the quaternion is the rotation vector's rotation
    const Eigen::Quaterniond q(pose.q_world_body()[0], pose.q_world_body()[1], pose.q_world_body()[2],
                               pose.q_world_body()[3]);
    EXPECT_NEAR(q.angularDistance(Eigen::Quaterniond(Eigen::AngleAxisd(0.005 * k, Eigen::Vector3d::UnitZ()))), 0,
                1e-8);
  }
  EXPECT_FALSE(core.Fill(101, start, pose)) << "past the end of a clip that does not loop";
}

TEST_F(JointPlaybackTest, LeadInRepeatsTheFirstFrameThenPlaysTheClip) {
  config_.lead_in = 0.5;
  const JointPlaybackCore core(db_, config_);
  ASSERT_EQ(core.lead_in_frames(), 50);
  mimic_msgs::msg::BodyPose pose;
  for (int64_t k = 0; k < 50; ++k) {
    ASSERT_TRUE(core.Fill(k, 0, pose));
    EXPECT_EQ(core.ClipFrame(k), 0);
    EXPECT_EQ(pose.stamps().capture_ns(), 10'000'000 * k);
    EXPECT_NEAR(pose.joint_angles()[13], clip_.theta[0][13], 1e-12);
  }
  ASSERT_TRUE(core.Fill(50 + 20, 0, pose));
  EXPECT_EQ(core.ClipFrame(70), 20);
  EXPECT_EQ(pose.stamps().capture_ns(), 500'000'000 + 200'000'000);
  EXPECT_NEAR(pose.joint_angles()[13], clip_.theta[20][13], 1e-12);
  EXPECT_TRUE(core.Fill(150, 0, pose));
  EXPECT_FALSE(core.Fill(151, 0, pose));
}

TEST_F(JointPlaybackTest, LoopsStartAndSpeedMoveTheClock) {
  config_.lead_in = 0.0;
  config_.loop = true;
  config_.start = 0.5;
  config_.speed = 2.0;
  const JointPlaybackCore core(db_, config_);
  ASSERT_EQ(core.frames_per_pass(), 51);  // frames at 0.50 .. 1.00 s
  mimic_msgs::msg::BodyPose pose;
  ASSERT_TRUE(core.Fill(0, 0, pose));
  EXPECT_NEAR(pose.joint_angles()[3], clip_.theta[50][3], 1e-12);
  // the second pass follows the first after its span plus one frame period, at twice the speed
  ASSERT_TRUE(core.Fill(51 + 4, 0, pose));
  EXPECT_EQ(core.ClipFrame(55), 54);
  EXPECT_EQ(pose.stamps().capture_ns(), (510'000'000 + 40'000'000) / 2);
  EXPECT_EQ(pose.seq(), 55u);
  EXPECT_NEAR(core.rate_hz(), 200.0, 1e-9);
}

TEST_F(JointPlaybackTest, BadFilesAndSettingsAreNamed) {
  JointPlaybackConfig c = config_;
  c.joints = dir_ + "/missing.csv";
  try {
    JointPlaybackCore core(db_, c);
    FAIL() << "a missing file must throw";
  } catch (const JointClipError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.csv"), std::string::npos) << e.what();
  }
  // a wrong header names the column
  const std::string bad = dir_ + "/bad.csv";
  std::ofstream(bad) << "frame,time,rx,ry,rz,dx,dy,dz,knee\n1,0,0,0,0,0,0,0,0\n";
  c.joints = bad;
  EXPECT_THROW(JointPlaybackCore(db_, c), JointClipError);
  c = config_;
  c.start = 5.0;
  try {
    JointPlaybackCore core(db_, c);
    FAIL() << "a start past the end must throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--start"), std::string::npos) << e.what();
  }
  c = config_;
  c.speed = 0.0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = config_;
  c.lead_in = -1.0;
  EXPECT_THROW(c.Validate(), std::invalid_argument);
  c = config_;
  c.joints.clear();
  EXPECT_THROW(c.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace mimic::nodes
