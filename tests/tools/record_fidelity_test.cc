// Fidelity of a recording (tools/record_fidelity.h) on a recording written here with the real CDR
// codec and no DDS: the robot follows the performer 25 ms late, after a lead-in that is not compared;
// failed poses are left out; marker frames are matched to their poses, so the marker error of a robot
// posture that is the performer's is the ik's own; the performer's stream is written as a uniform
// joint trajectory CSV; a --joints playback is compared with the performer it was made from.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "core/kinematics/forward_kinematics.h"
#include "core/synthetic/synthetic_performer.h"
#include "nodes/joint_playback.h"
#include "sim/planning/joint_clip.h"
#include "tools/record_fidelity.h"

namespace mimic::tools {
namespace {

namespace msg = mimic_msgs::msg;
namespace rec = recording;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 50'000 * kMs;  // CLOCK_MONOTONIC of the first frame
constexpr int64_t kDelay = 25 * kMs;

class RecordFidelityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("mimic_record_fidelity_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "run.mrec").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // the performer's angles at t (s): the mocap joints move, the rest stay 0
  Eigen::VectorXd Angles(double t) const {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(db_.num_joints());
    for (int j = 0; j < db_.num_joints(); ++j) {
      if (db_.joint(j).mocap) q[j] = 0.3 * std::sin(2 * M_PI * (0.4 + 0.03 * j) * t + j);
    }
    return q;
  }

  // 8 s at 100 Hz: markers and body poses (every 50th FAILED with wild angles), plant at 400 Hz
  // following 25 ms late after 1 s of lead-in at zero, the model with its YAML
  void WriteRecording() {
    const std::string model_file = (dir_ / "performer.yaml").string();
    SavePerformerModel(model_, model_file);
    std::ifstream yaml_in(model_file);
    const std::string yaml((std::istreambuf_iterator<char>(yaml_in)), std::istreambuf_iterator<char>());

    rec::RecordingWriter w(path_, false);
    w.WriteSession({1, 2, 0, "shm", "host", "test"});
    w.WriteChannel({0, "mimic/markers", markers_.type_name(), rec::kCdrEncoding, ""});
    w.WriteChannel({1, "mimic/body_pose", poses_.type_name(), rec::kCdrEncoding, ""});
    w.WriteChannel({2, "mimic/plant_state", plants_.type_name(), rec::kCdrEncoding, ""});
    w.WriteChannel({3, "mimic/model", models_.type_name(), rec::kCdrEncoding, ""});
    // the frames' markers in model_'s order (the file's order is another: matched by name)
    auto m = std::make_unique<msg::PerformerModel>();
    m->num_markers(static_cast<uint32_t>(model_.markers.size()));
    for (size_t i = 0; i < model_.markers.size(); ++i) m->markers()[i].name(model_.markers[i].name);
    m->model_yaml(yaml);
    w.WriteSample(3, kT0, models_.Serialize(*m));

    const std::vector<BodyPoint> points = model_.BodyPoints();
    KinematicsWorkspace ws(model_.kinematics);
    const Eigen::Vector3d r(0, 0, 0.4), p(0.2, 0.1, 1.3);
    auto frame = std::make_unique<msg::MarkerFrame>();
    auto pose = std::make_unique<msg::BodyPose>();
    auto plant = std::make_unique<msg::PlantState>();
    uint64_t plant_seq = 0;
    for (int k = 0; k < 800; ++k) {
      const int64_t t = kT0 + k * 10 * kMs;
      const Eigen::VectorXd q = Angles(t * 1e-9);
      UpdateKinematics(model_.kinematics, r, p, q, ws);
      frame->seq(k);
      frame->stamps().capture_ns(t);
      frame->num_markers(static_cast<uint32_t>(points.size()));
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d y = PointInWorld(ws, points[i]) + Eigen::Vector3d(0.002, 0, 0);  // 2 mm off
        for (int a = 0; a < 3; ++a) frame->markers()[i].p_world()[a] = y[a];
        frame->markers()[i].visible(true);
      }
      w.WriteSample(0, t + kMs, markers_.Serialize(*frame));

      pose->seq(k);
      pose->source_seq(k);
      pose->stamps().capture_ns(t);
      pose->status(k % 50 == 7 ? msg::POSE_FAILED : msg::POSE_OK);
      pose->num_joints(db_.num_joints());
      for (int j = 0; j < db_.num_joints(); ++j) pose->joint_angles()[j] = k % 50 == 7 ? 3.0 : q[j];
      for (int a = 0; a < 3; ++a) {
        pose->r_world_body()[a] = r[a];
        pose->p_world_body()[a] = p[a];
      }
      pose->residual_median(0.002);
      w.WriteSample(1, t + 2 * kMs, poses_.Serialize(*pose));

      for (int i = 0; i < 4; ++i) {
        const int64_t tick = t + i * 2500000;
        const bool lead_in = tick < kT0 + 1000 * kMs;
        plant->seq(plant_seq++);
        plant->tick_ns(tick);
        plant->num_joints(db_.num_joints());
        plant->transition(lead_in);
        plant->stamps().capture_ns(lead_in ? 0 : tick - 5 * kMs);
        const Eigen::VectorXd qr = lead_in ? Eigen::VectorXd::Zero(db_.num_joints()) : Angles((tick - kDelay) * 1e-9);
        for (int j = 0; j < db_.num_joints(); ++j) plant->position()[j] = qr[j];
        w.WriteSample(2, tick + kMs, plants_.Serialize(*plant));
      }
    }
  }

  const KinematicModel db_ = KinematicModel::Db();
  const PerformerModel model_ = MakeSyntheticPerformer(db_);
  CdrCodec<nodes::MarkersTopic> markers_;
  CdrCodec<nodes::BodyPoseTopic> poses_;
  CdrCodec<nodes::PlantStateTopic> plants_;
  CdrCodec<nodes::ModelTopic> models_;
  std::filesystem::path dir_;
  std::string path_;
};

TEST_F(RecordFidelityTest, TheRecordingGivesTheDelayAndTheMarkerErrorOfThePosture) {
  WriteRecording();
  const RecordedFidelityInput in = ReadFidelityInput(path_, db_.num_joints());
  EXPECT_EQ(in.poses, 800);
  EXPECT_EQ(in.poses_failed, 16);
  EXPECT_EQ(in.performer.size(), 784);
  EXPECT_EQ(in.plant_lead_in, 400);  // the first second
  EXPECT_EQ(in.robot.size(), 2800);
  EXPECT_EQ(in.frames.size(), 784u);
  ASSERT_FALSE(in.model_yaml.empty());

  const std::optional<PerformerModel> model = FidelityModel(in, "");
  ASSERT_TRUE(model.has_value());
  ASSERT_EQ(model->markers.size(), model_.markers.size());
  bool reordered = false;
  for (size_t i = 0; i < model_.markers.size(); ++i) reordered = reordered || model->markers[i].name != model_.markers[i].name;
  EXPECT_TRUE(reordered);  // the test does match by name
  const RecordedFidelity f = AnalyseFidelity(db_, in, model, FidelityOptions{});
  EXPECT_NEAR(f.joints.at_best.lag, 0.025, 3e-4);
  EXPECT_GT(f.joints.at_zero.overall.rms, 0.02);
  EXPECT_LT(f.joints.at_best.overall.rms, 1e-3);
  // compared: from the first tracking tick (1 s: the performer is known 0.3 s before it) to the last pose
  EXPECT_EQ(f.joints.first_ns, kT0 + 1000 * kMs);
  EXPECT_EQ(f.joints.last_ns, kT0 + 7990 * kMs);
  ASSERT_TRUE(f.markers_best.has_value());
  // at the best lag the robot's posture is the performer's: the markers are 2 mm off, as measured
  EXPECT_NEAR(f.markers_best->median, 0.002, 1e-4);
  EXPECT_GT(f.markers_zero->median, f.markers_best->median + 0.001);
  EXPECT_NEAR(f.markers_zero->ik_median, 0.002, 1e-12);

  const std::string line = FidelityMachineLine(f);
  EXPECT_NE(line.find("lag 25.0 ms"), std::string::npos) << line;

  // the performer's stream, uniform at 10 ms, in mimic-convert's columns
  const std::string csv = (dir_ / "joints.csv").string();
  WritePerformerJointsCsv(db_, in, f.joints.first_ns, f.joints.last_ns, csv);
  std::ifstream rows(csv);
  std::string header, row;
  std::getline(rows, header);
  EXPECT_EQ(header.rfind("frame,time,rx,ry,rz,dx,dy,dz,waist_pitch,", 0), 0u) << header;
  int n = 0;
  double last_time = -1;
  while (std::getline(rows, row)) {
    const double time = std::stod(row.substr(row.find(',') + 1));
    if (n > 0) {
      EXPECT_NEAR(time - last_time, 0.01, 1e-6);
    }
    last_time = time;
    ++n;
  }
  EXPECT_EQ(n, static_cast<int>((f.joints.last_ns - f.joints.first_ns) / (10 * kMs)) + 1);
}

TEST_F(RecordFidelityTest, APlaybackIsComparedWithThePerformerItWasMadeFrom) {
  WriteRecording();
  // the recording as a --joints playback with a 1 s lead-in (poses 0-99 at 100 Hz): pose k showed
  // frame k - 100 of `played`, which holds the poses' angles; the performer's trajectory is the
  // played one with every mocap joint 0.01 rad off
  constexpr int kLead = 100;
  constexpr double kOff = 0.01;
  auto write_csv = [&](const std::string& path, double off) {
    std::ofstream out(path);
    out << "frame,time,rx,ry,rz,dx,dy,dz";
    for (int j = 0; j < db_.num_joints(); ++j) out << "," << db_.joint(j).name;
    out << "\n";
    out.precision(17);
    for (int k = kLead; k < 800; ++k) {
      const Eigen::VectorXd q = Angles((kT0 + k * 10 * kMs) * 1e-9);
      out << k - kLead << "," << (k - kLead) * 0.01 << ",0,0,0.4,0.2,0.1,1.3";
      for (int j = 0; j < db_.num_joints(); ++j) out << "," << q[j] + (db_.joint(j).mocap ? off : 0.0);
      out << "\n";
    }
  };
  nodes::JointPlaybackConfig pc;
  pc.joints = (dir_ / "played.csv").string();
  pc.lead_in = 1.0;
  write_csv(pc.joints, 0.0);
  write_csv((dir_ / "performer.csv").string(), kOff);
  const nodes::JointPlaybackCore playback(db_, pc);
  ASSERT_EQ(playback.lead_in_frames(), kLead);
  const JointClip performer = ReadJointClipCsv((dir_ / "performer.csv").string(), db_);

  const RecordedFidelityInput in = ReadFidelityInput(path_, db_.num_joints(), {&playback, &performer});
  EXPECT_EQ(in.poses_failed, 16);
  EXPECT_EQ(in.poses_lead_in, kLead - 2);  // poses 7 and 57 failed
  EXPECT_EQ(in.performer.size(), 800 - kLead - 14);
  EXPECT_EQ(in.played.size(), in.performer.size());
  // the played poses against the performer: the offset, exactly
  FidelityOptions same;
  same.lag_max = 0.0;
  const FidelityReport bound = CompareJointSeries(db_, in.performer, in.played, MocapJoints(db_), same);
  EXPECT_NEAR(bound.at_zero.overall.rms, kOff, 1e-9);
  // the robot followed the played poses 25 ms late: against the performer, the offset at that lag
  const RecordedFidelity f = AnalyseFidelity(db_, in, std::nullopt, FidelityOptions{});
  EXPECT_NEAR(f.joints.at_best.lag, 0.025, 3e-4);
  EXPECT_NEAR(f.joints.at_best.overall.rms, kOff, 1e-3);
  // without the playback the same recording compares the robot with the poses it was given
  const RecordedFidelity plain = AnalyseFidelity(db_, ReadFidelityInput(path_, db_.num_joints()), std::nullopt, FidelityOptions{});
  EXPECT_LT(plain.joints.at_best.overall.rms, 1e-3);
}

TEST_F(RecordFidelityTest, ARecordingWithoutPlantStatesIsAnErrorSayingSo) {
  {
    rec::RecordingWriter w(path_, false);
    w.WriteSession({1, 2, 0, "shm", "host", "test"});
    w.WriteChannel({1, "mimic/body_pose", poses_.type_name(), rec::kCdrEncoding, ""});
    auto pose = std::make_unique<msg::BodyPose>();
    pose->num_joints(db_.num_joints());
    for (int k = 0; k < 10; ++k) {
      pose->stamps().capture_ns(kT0 + k * 10 * kMs);
      w.WriteSample(1, kT0, poses_.Serialize(*pose));
    }
  }
  try {
    ReadFidelityInput(path_, db_.num_joints());
    FAIL() << "no error";
  } catch (const FidelityError& e) {
    EXPECT_NE(std::string(e.what()).find("plant states (mimic/plant_state)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mimic::tools
