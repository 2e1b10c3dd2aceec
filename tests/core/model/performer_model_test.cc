// The performer model file: round trip, validation with messages naming the file and field.
#include "core/model/performer_model.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kRoundTrip = 1e-6;  // m / rad: the file keeps 10 significant digits

class PerformerModelFile : public ::testing::Test {
 protected:
  const KinematicModel db_ = KinematicModel::Db();
  const PerformerModel truth_ = MakeSyntheticPerformer(db_);
  // ctest runs each test as its own process, in parallel: every test gets its own files
  const std::string dir_ = ::testing::TempDir() + "/" +
                           ::testing::UnitTest::GetInstance()->current_test_info()->name();
  void SetUp() override { std::filesystem::create_directories(dir_); }

  std::string Saved(const std::string& name) const {
    const std::string path = dir_ + "/" + name;
    SavePerformerModel(truth_, path);
    return path;
  }
  static std::string Read(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string ErrorOfEdited(const std::string& from, const std::string& to) const {
    std::string text = Read(Saved("edit_src.yaml"));
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    const std::string path = dir_ + "/edited.yaml";
    std::ofstream(path) << text;
    try {
      LoadPerformerModel(path);
    } catch (const PerformerModelError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(PerformerModelFile, RoundTrip) {
  const PerformerModel back = LoadPerformerModel(Saved("truth.yaml"));
  ASSERT_EQ(back.markers.size(), truth_.markers.size());
  const std::vector<BodyPoint> a = truth_.BodyPoints(), b = back.BodyPoints();
  for (size_t i = 0; i < a.size(); ++i) {
    const int k = back.MarkerIndex(truth_.markers[i].name);  // the file groups markers by part
    ASSERT_GE(k, 0) << truth_.markers[i].name;
    EXPECT_EQ(back.markers[k].part, truth_.markers[i].part);
    EXPECT_EQ(a[i].link, b[k].link);
    EXPECT_LT((a[i].p0_B - b[k].p0_B).norm(), kRoundTrip);
  }
  for (int j = 0; j < db_.num_joints(); ++j) {
    EXPECT_LT((back.kinematics.joint(j).q_B - truth_.kinematics.joint(j).q_B).norm(), kRoundTrip);
    EXPECT_NEAR(back.kinematics.joint(j).human_upper, truth_.kinematics.joint(j).human_upper, kRoundTrip);
  }
  EXPECT_EQ(back.source.markerset, "synthetic");
}

TEST_F(PerformerModelFile, AtomicWriteLeavesNoTemporary) {
  const std::string path = Saved("atomic.yaml");
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  EXPECT_THROW(SavePerformerModel(truth_, "/nonexistent-dir/model.yaml"), PerformerModelError);
}

TEST_F(PerformerModelFile, MissingFile) {
  try {
    LoadPerformerModel("/nonexistent/model.yaml");
    FAIL();
  } catch (const PerformerModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/model.yaml: no such file"), std::string::npos);
  }
}

TEST_F(PerformerModelFile, UnknownBodyPart) {
  const std::string e = ErrorOfEdited("  l_hand:", "  l_paw:");
  EXPECT_NE(e.find("edited.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("parts.l_paw: unknown body part"), std::string::npos) << e;
}

TEST_F(PerformerModelFile, UnknownJoint) {
  const std::string e = ErrorOfEdited("  l_knee:", "  l_knee2:");
  EXPECT_NE(e.find("joints.l_knee2: not a joint of DB"), std::string::npos) << e;
}

TEST_F(PerformerModelFile, AxisOtherThanDbs) {
  const std::string e = ErrorOfEdited("axis: +y", "axis: +z");
  EXPECT_NE(e.find(".axis: is +z, DB's structure has +y"), std::string::npos) << e;
}

TEST_F(PerformerModelFile, NonFiniteNumber) {
  const std::string e = ErrorOfEdited("C7: [", "C7: [.nan, ");
  EXPECT_NE(e.find("parts.torso.markers.C7"), std::string::npos) << e;
}

TEST_F(PerformerModelFile, LimitsOutOfOrder) {
  const std::string e = ErrorOfEdited("human_limits: [0, 120]", "human_limits: [120, 0]");
  EXPECT_NE(e.find("human_limits: lower limit is not below upper limit"), std::string::npos) << e;
}

TEST_F(PerformerModelFile, MarkerNamedTwice) {
  const std::string e = ErrorOfEdited("STRN:", "C7:");
  EXPECT_NE(e.find("marker named twice"), std::string::npos) << e;
}

// Found by tests/fuzz/run_fuzzer.sh model: yaml-cpp's exceptions (BadSubscript on a scalar,
// TypedBadConversion of a key that is a list) escaped the loader instead of a PerformerModelError.
TEST_F(PerformerModelFile, SectionsAndKeysOfTheWrongKind) {
  struct Edit {
    const char* from;
    const char* to;
    const char* expected;
  };
  const Edit edits[] = {
      {"source:\n  zero:", "source: here\nsource_old:\n  zero:", "source: expected a map"},
      {"frames: [", "frames: 7\n    frames_old: [", "source.zero.frames: expected [first, last]"},
      {"\n  torso:\n    G:", "\n  [torso]: 1\n  torso:\n    G:", "parts: a key that is a list or map"},
      {"C7: [", "[C7]: [", "parts.torso.markers: a key that is a list or map"},
      {"\n  l_knee:", "\n  {l_knee: 1}: 0\n  l_knee:", "joints: a key that is a list or map"},
      {"\nchains:", "\nchains:\n  l_arm: 3\nchains_old:", "chains.l_arm: expected a map"},
      // a finite angle whose square overflows gave a NaN frame (seen in review, not by the fuzzer)
      {"\n  rotation_vector: [", "\n  rotation_vector: [1e200, 0, 0]\n  rotation_vector_old: [",
       "body_frame_in_zero_trial.rotation_vector: more than one turn (360 deg)"},
  };
  for (const Edit& edit : edits) {
    const std::string e = ErrorOfEdited(edit.from, edit.to);
    EXPECT_NE(e.find(std::string("edited.yaml: ") + edit.expected), std::string::npos) << edit.to << " -> " << e;
  }
}

TEST_F(PerformerModelFile, NotAModel) {
  const std::string path = dir_ + "/not_a_model.yaml";
  std::ofstream(path) << "hello: world\n";
  try {
    LoadPerformerModel(path);
    FAIL();
  } catch (const PerformerModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not a mimic performer model"), std::string::npos);
  }
}

TEST_F(PerformerModelFile, ScaledUrdfLoadsAsDbsStructure) {
  const std::string urdf = dir_ + "/performer.urdf";
  WritePerformerUrdf(truth_, std::string(MIMIC_SOURCE_DIR) + "/sim/db/db.urdf", urdf);
  const KinematicModel scaled = KinematicModel::FromUrdfFile(urdf);
  ASSERT_EQ(scaled.num_joints(), db_.num_joints());
  // the scaled URDF puts every axis where the performer model has it, relative to its torso frame,
  // which sits on the waist yaw axis at the height of the torso markers' centroid
  Eigen::Vector3d origin = truth_.kinematics.joint(truth_.kinematics.JointIndex("waist_yaw")).q_B;
  origin.z() = truth_.kinematics.G(BodyPart::kTorso).translation().z();
  for (int j = 0; j < db_.num_joints(); ++j) {
    const Joint& a = scaled.joint(j);
    const Joint& b = truth_.kinematics.joint(j);
    EXPECT_EQ(a.n_B, b.n_B) << a.name;
    Eigen::Vector3d qb = b.q_B - origin;
    qb[b.body_axis] = 0.0;
    EXPECT_LT((a.q_B - qb).norm(), 1e-5) << a.name;
  }
}

TEST(ReferencePose, NamedAndFilePoses) {
  const KinematicModel db = KinematicModel::Db();
  EXPECT_EQ(ReferencePose(db, "zero").norm(), 0.0);
  EXPECT_NEAR(ReferencePose(db, "tpose")[db.JointIndex("l_shoulder_abd")], M_PI / 2, 1e-12);
  EXPECT_NEAR(ReferencePose(db, "apose")[db.JointIndex("r_shoulder_abd")], M_PI / 4, 1e-12);
  const std::string path = ::testing::TempDir() + "/pose.yaml";
  std::ofstream(path) << "joints: {l_elbow: 20, r_knee: 10}\n";
  const Eigen::VectorXd p = ReferencePose(db, path);
  EXPECT_NEAR(p[db.JointIndex("l_elbow")], 20 * M_PI / 180, 1e-12);
  EXPECT_THROW(ReferencePose(db, "karate"), std::invalid_argument);
  std::ofstream(path) << "joints: {l_elbow: 200}\n";
  try {
    ReferencePose(db, path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("joints.l_elbow"), std::string::npos) << e.what();
  }
}

// Found by tests/fuzz/run_fuzzer.sh model: a pose file that is not a map threw YAML::BadSubscript,
// a joint key that is a list YAML::TypedBadConversion.
TEST(ReferencePose, FilesOfTheWrongShape) {
  const KinematicModel db = KinematicModel::Db();
  const std::string path = ::testing::TempDir() + "/pose_shape.yaml";
  const std::pair<const char*, const char*> cases[] = {
      {"hello\n", ": expected a map with joints"},
      {"- joints\n", ": expected a map with joints"},
      {"joints: {[l_elbow]: 20}\n", ": joints: a key that is a list or map"},
  };
  for (const auto& [text, expected] : cases) {
    std::ofstream(path) << text;
    try {
      ReferencePose(db, path);
      ADD_FAILURE() << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(path + expected), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mimic
