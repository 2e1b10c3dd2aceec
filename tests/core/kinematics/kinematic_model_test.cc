#include "core/kinematics/kinematic_model.h"

#include <fstream>
#include <numeric>

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

namespace mimic {
namespace {

const std::string kDbUrdf = std::string(MIMIC_SOURCE_DIR) + "/sim/db/db.urdf";
const std::string kDbLimits = std::string(MIMIC_SOURCE_DIR) + "/sim/db/limits.yaml";
constexpr double kDeg = M_PI / 180.0;

// The documented joint order (DESIGN section 5; sim/db/README.md).
const std::vector<std::string> kJointOrder = {
    "waist_pitch",    "waist_roll",     "waist_yaw",      "neck_pitch",    "neck_roll",
    "neck_yaw",       "l_eye_pan",      "l_eye_tilt",     "r_eye_pan",     "r_eye_tilt",
    "l_shoulder_flex", "l_shoulder_abd", "l_shoulder_rot", "l_elbow",      "l_wrist_flex",
    "l_wrist_dev",    "r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot", "r_elbow",
    "r_wrist_flex",   "r_wrist_dev",    "l_hip_flex",     "l_hip_abd",     "l_knee",
    "l_ankle",        "r_hip_flex",     "r_hip_abd",      "r_knee",        "r_ankle"};

TEST(KinematicModel, DbHasThirtyJointsInTheDocumentedOrder) {
  const KinematicModel m = KinematicModel::Db();
  ASSERT_EQ(m.num_joints(), 30);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(m.joint(i).name, kJointOrder[i]) << "joint " << i;
  int mocap = 0;
  for (const Joint& j : m.joints()) mocap += j.mocap;
  EXPECT_EQ(mocap, 22);  // paper Table 1: waist 3, neck 3, shoulders 2x3, elbows 2, hips 2x2, knees 2, ankles 2
}

TEST(KinematicModel, DbLimitsAreStricterThanHumanLimits) {
  const KinematicModel m = KinematicModel::Db();
  for (const Joint& j : m.joints()) {
    EXPECT_LT(j.lower, j.upper) << j.name;
    EXPECT_LE(j.lower, 0.0) << j.name << ": zero configuration must be within DB's limits";
    EXPECT_GE(j.upper, 0.0) << j.name;
    EXPECT_GE(j.lower, j.human_lower) << j.name;
    EXPECT_LE(j.upper, j.human_upper) << j.name;
    EXPECT_GT(j.velocity, 0.0) << j.name;
    EXPECT_GT(j.effort, 0.0) << j.name;
    EXPECT_GT(j.acceleration, 0.0) << j.name;
  }
  // published human ranges the issue names
  const Joint& hip = m.joint(m.JointIndex("l_hip_flex"));
  EXPECT_NEAR(hip.human_lower, -30 * kDeg, 1e-9);
  EXPECT_NEAR(hip.human_upper, 120 * kDeg, 1e-9);
  const Joint& knee = m.joint(m.JointIndex("r_knee"));
  EXPECT_NEAR(knee.human_lower, 0.0, 1e-9);
  EXPECT_NEAR(knee.human_upper, 120 * kDeg, 1e-9);
  const Joint& elbow = m.joint(m.JointIndex("l_elbow"));
  EXPECT_NEAR(elbow.human_upper, 150 * kDeg, 1e-9);
}

TEST(KinematicModel, DbMassesSumToAnAdult) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(kDbUrdf);
  ASSERT_TRUE(urdf);
  double total = 0.0;
  for (const auto& [name, link] : urdf->links_) {
    ASSERT_TRUE(link->inertial) << name;
    EXPECT_GT(link->inertial->mass, 0.0) << name;
    total += link->inertial->mass;
  }
  EXPECT_GE(total, 75.0);
  EXPECT_LE(total, 85.0);
}

TEST(KinematicModel, BodyFrameAndAxesAtZeroConfiguration) {
  const KinematicModel m = KinematicModel::Db();
  // B is the torso frame; every axis is parallel to a body axis with the coordinate along it 0
  EXPECT_TRUE(m.G(BodyPart::kTorso).isApprox(Eigen::Isometry3d::Identity()));
  for (const Joint& j : m.joints()) {
    EXPECT_DOUBLE_EQ(j.n_B.cwiseAbs().sum(), 1.0) << j.name;
    EXPECT_DOUBLE_EQ(std::abs(j.n_B[j.body_axis]), 1.0) << j.name;
    EXPECT_EQ(j.q_B[j.body_axis], 0.0) << j.name;
  }
  // B's origin is midway between the shoulder joints; the body is 1.85 m tall
  const Eigen::Vector3d ls = m.joint(m.JointIndex("l_shoulder_abd")).q_B;  // an x axis: y, z kept
  const Eigen::Vector3d rs = m.joint(m.JointIndex("r_shoulder_abd")).q_B;
  EXPECT_NEAR(ls.y() + rs.y(), 0.0, 1e-12);
  EXPECT_NEAR(ls.z(), 0.0, 1e-12);
  EXPECT_GT(ls.y(), 0.15);
  // the waist is crossed backwards from the torso to the pelvis
  const auto& path = m.PathToPart(BodyPart::kPelvis);
  ASSERT_EQ(path.size(), 3u);
  EXPECT_EQ(m.joint(path[0].joint).name, "waist_yaw");
  EXPECT_EQ(m.joint(path[2].joint).name, "waist_pitch");
  for (const ChainStep& s : path) EXPECT_EQ(s.sign, -1.0);
  // the left leg runs through the waist, then hip, knee, ankle
  const auto& leg = m.PathToPart(BodyPart::kLeftFoot);
  ASSERT_EQ(leg.size(), 7u);
  EXPECT_EQ(m.joint(leg[6].joint).name, "l_ankle");
  EXPECT_EQ(leg[6].sign, 1.0);
}

TEST(KinematicModel, ChainsHoldTheirJoints) {
  const KinematicModel m = KinematicModel::Db();
  auto names = [&](Chain c) {
    std::vector<std::string> out;
    for (int j : m.ChainJoints(c)) out.push_back(m.joint(j).name);
    return out;
  };
  EXPECT_EQ(names(Chain::kHead), (std::vector<std::string>{"neck_pitch", "neck_roll", "neck_yaw"}));
  EXPECT_EQ(names(Chain::kTorso), (std::vector<std::string>{"waist_yaw", "waist_roll", "waist_pitch"}));
  EXPECT_EQ(names(Chain::kLeftLeg),
            (std::vector<std::string>{"l_hip_flex", "l_hip_abd", "l_knee", "l_ankle"}));
  EXPECT_EQ(names(Chain::kRightArm),
            (std::vector<std::string>{"r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot", "r_elbow",
                                      "r_wrist_flex", "r_wrist_dev"}));
}

// Malformed models: each error names the source, the joint or link, and the problem.
std::string ErrorOf(const std::string& urdf, const std::string& limits = "") {
  try {
    KinematicModel::FromUrdfString(urdf, "test.urdf", limits);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

std::string MiniUrdf(const std::string& joint_xml) {
  return R"(<robot name="mini"><link name="pelvis"/><link name="torso"/>)" + joint_xml + "</robot>";
}

TEST(KinematicModelErrors, UnreadableFile) {
  try {
    KinematicModel::FromUrdfFile("/nonexistent/db.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/db.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos);
  }
}

TEST(KinematicModelErrors, NotXml) {
  const std::string e = ErrorOf("<robot name='x'><link name='a'>");
  EXPECT_NE(e.find("test.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("XML"), std::string::npos) << e;
}

TEST(KinematicModelErrors, UnsupportedJointType) {
  const std::string e = ErrorOf(MiniUrdf(
      R"(<joint name="slide" type="prismatic"><parent link="pelvis"/><child link="torso"/>
         <axis xyz="0 0 1"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(e.find("test.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("'slide'"), std::string::npos) << e;
  EXPECT_NE(e.find("prismatic"), std::string::npos) << e;
}

TEST(KinematicModelErrors, AxisNotParallelToABodyAxis) {
  const std::string e = ErrorOf(MiniUrdf(
      R"(<joint name="tilted" type="revolute"><parent link="pelvis"/><child link="torso"/>
         <axis xyz="0 0.6 0.8"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(e.find("'tilted'"), std::string::npos) << e;
  EXPECT_NE(e.find("not parallel to a body axis"), std::string::npos) << e;
}

TEST(KinematicModelErrors, RotatedJointFrameTiltsTheAxis) {
  // the axis is z in its joint frame, but that frame is rotated 30 degrees about x relative to B
  const std::string e = ErrorOf(
      R"(<robot name="mini"><link name="pelvis"/><link name="torso"/><link name="head"/>
         <joint name="mount" type="fixed"><parent link="pelvis"/><child link="torso"/></joint>
         <joint name="rot" type="revolute"><parent link="torso"/><child link="head"/>
         <origin rpy="0.5236 0 0"/><axis xyz="0 0 1"/>
         <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)");
  EXPECT_NE(e.find("'rot'"), std::string::npos) << e;
  EXPECT_NE(e.find("not parallel to a body axis"), std::string::npos) << e;
}

TEST(KinematicModelErrors, RevoluteJointWithoutLimits) {
  const std::string e = ErrorOf(MiniUrdf(
      R"(<joint name="free" type="revolute"><parent link="pelvis"/><child link="torso"/>
         <axis xyz="0 0 1"/></joint>)"));
  EXPECT_NE(e.find("test.urdf"), std::string::npos) << e;
}

TEST(KinematicModelErrors, MissingBodyPart) {
  const std::string e = ErrorOf(MiniUrdf(
      R"(<joint name="waist" type="revolute"><parent link="pelvis"/><child link="torso"/>
         <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>)"));
  EXPECT_NE(e.find("test.urdf"), std::string::npos) << e;
  EXPECT_NE(e.find("no link named 'head'"), std::string::npos) << e;
}

TEST(KinematicModelErrors, NoTorso) {
  const std::string e = ErrorOf(R"(<robot name="x"><link name="pelvis"/></robot>)");
  EXPECT_NE(e.find("'torso'"), std::string::npos) << e;
}

TEST(KinematicModelErrors, JointMissingFromLimitsFile) {
  // the DB URDF with a limits file that lacks a joint
  const std::string path = ::testing::TempDir() + "/limits_missing.yaml";
  {
    std::ofstream out(path);
    out << "joints:\n  waist_pitch: {human: [-30, 90], db_acceleration: 25, mocap: true}\n";
  }
  try {
    KinematicModel::FromUrdfFile(kDbUrdf, path);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'waist_roll' is missing"), std::string::npos) << e.what();
  }
}

TEST(KinematicModelErrors, BadHumanLimits) {
  const std::string path = ::testing::TempDir() + "/limits_bad.yaml";
  {
    std::ofstream out(path);
    out << "joints:\n  waist_pitch: {human: [90, -30]}\n";
  }
  try {
    KinematicModel::FromUrdfFile(kDbUrdf, path);
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("joints.waist_pitch.human"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mimic
