// mimic-concat's library (ConcatenateClips, the joint CSV) on short synthetic clips written the way
// mimic-synth writes its *_truth.csv files, and the mimic-concat executable on them.
#include "sim/planning/clip_concat.h"

#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"
#include "tests/sim/planning/dense_check.h"

namespace mimic {
namespace {

using testing::DenseChecker;
using testing::Posture;

constexpr double kRate = 120.0;          // Hz, mimic-synth's default
constexpr double kCsvTol = 5e-9;         // rad: the CSV's 9 significant digits
constexpr double kTimeTol = 1e-6;        // s: the CSV's 6 decimals
constexpr double kLimitTol = 1e-9;       // relative slack on velocity limits
constexpr std::uint32_t kSeed = 11;

namespace fs = std::filesystem;

class ClipConcat : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MIMIC_BINARY_DIR) / "test_tmp" /
           (std::string("clip_concat_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A synthetic trial standing in `pose` (with the synthetic performer's sway of the root), written
  // as mimic-synth writes *_truth.csv, read back.
  std::string WriteStandingClip(const std::string& name, const Eigen::VectorXd& pose, double seconds) {
    SyntheticTrialOptions o;
    o.motion = SyntheticMotion::kZero;
    o.seconds = seconds;
    o.rate_hz = kRate;
    o.reference_pose = pose;
    const PerformerModel performer = MakeSyntheticPerformer(db_);
    const SyntheticTrial trial = MakeSyntheticTrial(performer, o);
    const std::string path = (dir_ / (name + "_truth.csv")).string();
    WriteTruthCsv(trial, performer.kinematics, path);
    return path;
  }

  // Seeded, and budgets far above what the requests take (a few ms), so that the paths do not
  // depend on the machine's load.
  PlannerOptions Seeded() const {
    PlannerOptions o;
    o.seed = kSeed;
    o.solve_time = 5.0;
    o.simplify_time = 5.0;
    return o;
  }

  const KinematicModel db_ = KinematicModel::Db();
  fs::path dir_;
};

Eigen::VectorXd HandBeforeBelly(const KinematicModel& db) {
  return Posture(db, {{"r_shoulder_flex", 20}, {"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 120}});
}
Eigen::VectorXd HandBehindBack(const KinematicModel& db) {
  return Posture(db, {{"r_shoulder_flex", -40}, {"r_shoulder_abd", -4}, {"r_shoulder_rot", -60}, {"r_elbow", 75}});
}

TEST_F(ClipConcat, TwoSyntheticClipsJoinedByAPlannedTransition) {
  const JointClip a = ReadJointClipCsv(WriteStandingClip("belly", HandBeforeBelly(db_), 1.0), db_);
  const JointClip b = ReadJointClipCsv(WriteStandingClip("back", HandBehindBack(db_), 0.5), db_);
  ASSERT_EQ(a.num_frames(), 120);
  ASSERT_EQ(b.num_frames(), 60);
  EXPECT_NEAR(a.rate_hz(), kRate, 1e-3);

  TransitionPlanner planner(db_, Seeded());
  ASSERT_FALSE(planner.IsMotionValid(a.theta.back(), b.theta.front()));  // the forearm would cut the torso
  const ConcatResult r = ConcatenateClips({{"belly.csv", a}, {"back.csv", b}}, planner, {});
  ASSERT_EQ(r.transitions.size(), 1u);
  const TransitionReport& t = r.transitions.front();
  EXPECT_FALSE(t.direct);
  EXPECT_GE(t.waypoints, 3);
  EXPECT_EQ(t.from, "belly.csv (last frame, 0.992 s)");
  EXPECT_EQ(t.to, "back.csv (first frame, 0.000 s)");

  // uniform frames: clip a (119 periods), the transition (whole periods), clip b (59 periods)
  EXPECT_DOUBLE_EQ(r.rate_hz, kRate);
  const int transition_frames = static_cast<int>(std::ceil(t.duration * kRate - 1e-6));
  ASSERT_EQ(r.clip.num_frames(), 119 + transition_frames + 59 + 1);
  for (int k = 0; k < r.clip.num_frames(); ++k) ASSERT_NEAR(r.clip.time[k], k / kRate, 1e-12);
  EXPECT_NEAR(t.start, 119 / kRate, 1e-12);

  // the clips' frames are kept exactly where they fall on the grid
  for (int f = 0; f < a.num_frames(); ++f) {
    ASSERT_EQ(r.clip.theta[f], a.theta[f]) << "frame " << f;
    ASSERT_EQ(r.clip.d[f], a.d[f]);
  }
  const int b0 = 119 + transition_frames;
  for (int f = 0; f < b.num_frames(); ++f) ASSERT_LT((r.clip.theta[b0 + f] - b.theta[f]).norm(), 1e-12) << f;

  // the transition frames: free of collision (with the path between them), within DB's limits,
  // and no joint faster than DB's velocity limit from frame to frame
  DenseChecker dense(db_);
  std::vector<Eigen::VectorXd> transition(r.clip.theta.begin() + 119, r.clip.theta.begin() + b0 + 1);
  EXPECT_EQ(dense.CheckPath(transition), "");
  for (size_t k = 1; k < transition.size(); ++k)
    for (int j = 0; j < db_.num_joints(); ++j)
      ASSERT_LE(std::abs(transition[k][j] - transition[k - 1][j]) * kRate, db_.joint(j).velocity * (1 + kLimitTol));
  // the root pose moves from one clip's to the other's
  EXPECT_EQ(r.clip.d[119], a.d.back());
  EXPECT_LT((r.clip.d[b0] - b.d.front()).norm(), 1e-12);
}

TEST_F(ClipConcat, WrittenAtomicallyAndReadBack) {
  const JointClip a = ReadJointClipCsv(WriteStandingClip("zero", Eigen::VectorXd::Zero(db_.num_joints()), 0.5), db_);
  const JointClip b = ReadJointClipCsv(WriteStandingClip("tpose", ReferencePose(db_, "tpose"), 0.5), db_);
  TransitionPlanner planner(db_, Seeded());
  ConcatOptions o;
  o.rate_hz = 420.0;  // resampled to the plant's rate
  o.pause = 0.1;
  o.to_zero = true;
  const ConcatResult r = ConcatenateClips({{"zero.csv", a}, {"tpose.csv", b}}, planner, o);
  ASSERT_EQ(r.transitions.size(), 2u);
  EXPECT_EQ(r.transitions.back().to, "the zero posture");
  EXPECT_LT(r.clip.theta.back().norm(), 1e-12);
  // the pause: still for 0.1 s after the first clip's last frame
  const int end_a = static_cast<int>(std::ceil(a.duration() * 420.0 - 1e-6));
  for (int k = end_a; k <= end_a + 42; ++k) EXPECT_LT((r.clip.theta[k] - a.theta.back()).norm(), 1e-12) << k;

  const std::string out = (dir_ / "joined.csv").string();
  WriteJointClipCsv(r.clip, db_, out);
  const JointClip back = ReadJointClipCsv(out, db_);
  ASSERT_EQ(back.num_frames(), r.clip.num_frames());
  for (int k = 0; k < back.num_frames(); ++k) {
    ASSERT_EQ(back.frame[k], k + 1);
    ASSERT_NEAR(back.time[k], r.clip.time[k], kTimeTol);
    ASSERT_LT((back.theta[k] - r.clip.theta[k]).cwiseAbs().maxCoeff(), kCsvTol * 10) << k;
  }
  // nothing but the output is left in the folder (the temporary file was renamed)
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.path().filename().string().find(".tmp") != std::string::npos;
  EXPECT_EQ(files, 0);
  // a folder that does not exist: an error naming the file, nothing written
  EXPECT_THROW(WriteJointClipCsv(r.clip, db_, (dir_ / "no" / "such.csv").string()), JointClipError);
}

TEST_F(ClipConcat, ImpossibleTransitionNamesTheClipsAndTheBodies) {
  const JointClip a = ReadJointClipCsv(WriteStandingClip("zero", Eigen::VectorXd::Zero(db_.num_joints()), 0.25), db_);
  // a clip that begins with the right forearm inside the belly
  const Eigen::VectorXd in_torso = Posture(db_, {{"r_shoulder_abd", -9}, {"r_shoulder_rot", -60}, {"r_elbow", 134}});
  const JointClip b = ReadJointClipCsv(WriteStandingClip("bad", in_torso, 0.25), db_);
  TransitionPlanner planner(db_, Seeded());
  try {
    ConcatenateClips({{"zero.csv", a}, {"bad.csv", b}}, planner, {});
    FAIL() << "no error";
  } catch (const ConcatError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("transition 1 from zero.csv (last frame"), std::string::npos) << m;
    EXPECT_NE(m.find("to bad.csv (first frame"), std::string::npos) << m;
    EXPECT_NE(m.find("goal posture in collision: torso with r_lower_arm"), std::string::npos) << m;
  }
}

TEST_F(ClipConcat, ClampToLimitsBringsHumanRangeFramesIntoDbLimits) {
  // the performer's elbow reaches 145 deg; DB's stops at 135
  const JointClip a = ReadJointClipCsv(WriteStandingClip("zero", Eigen::VectorXd::Zero(db_.num_joints()), 0.25), db_);
  const JointClip b =
      ReadJointClipCsv(WriteStandingClip("elbow", Posture(db_, {{"l_elbow", 145}, {"l_shoulder_flex", 60}}), 0.25), db_);
  TransitionPlanner planner(db_, Seeded());
  EXPECT_THROW(ConcatenateClips({{"zero.csv", a}, {"elbow.csv", b}}, planner, {}), ConcatError);
  ConcatOptions o;
  o.clamp_to_limits = true;
  const ConcatResult r = ConcatenateClips({{"zero.csv", a}, {"elbow.csv", b}}, planner, o);
  EXPECT_EQ(r.clamped_values, b.num_frames());  // one joint in every frame of the second clip
  for (const Eigen::VectorXd& q : r.clip.theta)
    EXPECT_LE(q[db_.JointIndex("l_elbow")], db_.joint(db_.JointIndex("l_elbow")).upper);
}

TEST_F(ClipConcat, ReaderNamesFileLineAndColumn) {
  const std::string good = WriteStandingClip("zero", Eigen::VectorXd::Zero(db_.num_joints()), 0.1);
  std::ifstream in(good);
  std::string header, line1, line2;
  std::getline(in, header);
  std::getline(in, line1);
  std::getline(in, line2);
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  };
  auto message = [&](const std::string& path) {
    try {
      ReadJointClipCsv(path, db_);
    } catch (const JointClipError& e) {
      return std::string(e.what());
    }
    return std::string("read");
  };
  // a renamed joint column
  std::string bad_header = header;
  bad_header.replace(bad_header.find("l_elbow"), 7, "l_elbo");
  EXPECT_NE(message(write("h.csv", bad_header + "\n" + line1 + "\n")).find("h.csv:1: header column 22 is 'l_elbo', expected 'l_elbow'"),
            std::string::npos);
  // a value that is not a number
  std::string bad_value = line2;
  bad_value.replace(bad_value.rfind(','), std::string::npos, ",abc");
  EXPECT_NE(message(write("v.csv", header + "\n" + line1 + "\n" + bad_value + "\n")).find("v.csv:3: column 'r_ankle': 'abc'"),
            std::string::npos);
  // time going backwards
  EXPECT_NE(message(write("t.csv", header + "\n" + line2 + "\n" + line1 + "\n")).find("t.csv:3: column 'time'"),
            std::string::npos);
  EXPECT_NE(message(write("e.csv", header + "\n")).find("no frames"), std::string::npos);
  EXPECT_NE(message((dir_ / "missing.csv").string()).find("missing.csv: cannot open"), std::string::npos);
  // extra columns after the 38 are ignored
  const JointClip extra = ReadJointClipCsv(write("x.csv", header + ",residual\n" + line1 + ",0.5\n"), db_);
  EXPECT_EQ(extra.num_frames(), 1);
}

TEST_F(ClipConcat, ExecutableJoinsTheClipsLikeTheLibrary) {
  const fs::path exe = fs::path(MIMIC_BINARY_DIR) / "bin" / "mimic-concat";
  if (!fs::exists(exe)) GTEST_SKIP() << exe << " is not built (cmake --build ... --target mimic-concat)";
  const std::string a = WriteStandingClip("belly", HandBeforeBelly(db_), 0.5);
  const std::string b = WriteStandingClip("back", HandBehindBack(db_), 0.5);
  const std::string out = (dir_ / "joined.csv").string();
  const std::string cmd = exe.string() + " " + a + " " + b + " --out " + out + " --seed " + std::to_string(kSeed) +
                          " --solve-time 5 --simplify-time 5 --from-zero > " + (dir_ / "log.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << cmd;
  const JointClip joined = ReadJointClipCsv(out, db_);

  // the same join through the library, with the same seed
  TransitionPlanner planner(db_, Seeded());
  ConcatOptions o;
  o.from_zero = true;
  const ConcatResult r = ConcatenateClips(
      {{"belly_truth.csv", ReadJointClipCsv(a, db_)}, {"back_truth.csv", ReadJointClipCsv(b, db_)}}, planner, o);
  ASSERT_EQ(joined.num_frames(), r.clip.num_frames());
  for (int k = 0; k < joined.num_frames(); ++k)
    ASSERT_LT((joined.theta[k] - r.clip.theta[k]).cwiseAbs().maxCoeff(), 10 * kCsvTol) << k;

  // bad usage: exit status 2
  const int usage = std::system((exe.string() + " " + a + " > /dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(usage), 2);
}

}  // namespace
}  // namespace mimic
