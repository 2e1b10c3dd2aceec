// The replayer's frames without DDS: marker order, NDI's missing value, OPTOTRAK strobe timing.
#include "nodes/replayer.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "core/capture/c3d_writer.h"
#include "core/synthetic/synthetic_performer.h"
#include "core/timing/optotrak_timing.h"

namespace mimic::nodes {
namespace {

// the wire's missing value (idl/stamps.idl), the one DDS subscribers of other vendors compare with
constexpr double kBadFloat = -3.697314e28;

TEST(NdiMissingValue, TheWireConstantsAreCoresNdiValues) {
  // core/timing/optotrak_timing.h defines NDI's values for the readers; idl/stamps.idl for the wire
  EXPECT_EQ(mimic_msgs::msg::BAD_FLOAT, kBadFloat);
  EXPECT_EQ(static_cast<float>(mimic_msgs::msg::BAD_FLOAT), kNdiBadFloat);
  EXPECT_EQ(static_cast<float>(mimic_msgs::msg::MISSING_BELOW), kNdiMissingBelow);
  EXPECT_TRUE(IsNdiMissing(static_cast<float>(mimic_msgs::msg::BAD_FLOAT)));
}

class ReplayerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const PerformerModel truth = MakeSyntheticPerformer(KinematicModel::Db());
    SyntheticTrialOptions o;
    o.motion = SyntheticMotion::kDance;
    o.seconds = 2.0;
    trial_ = MakeSyntheticTrial(truth, o).markers;
    // marker 5 never seen, to check the missing value
    for (auto& f : trial_.frames) f.col(5).setConstant(kMissing);
    // ctest runs each test as its own process, in parallel: every test gets its own files
    dir_ = ::testing::TempDir() + "/replayer_" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::create_directories(dir_);
    config_.trial = dir_ + "/replayer_trial.c3d";
    config_.model = dir_ + "/replayer_model.yaml";
    WriteC3d(trial_, config_.trial);
    SavePerformerModel(truth, config_.model);
  }
  std::string dir_;
  MarkerTrial trial_;
  ReplayerConfig config_;
};

TEST_F(ReplayerTest, FramesFollowTheModelsMarkerOrderAndOptotrakTiming) {
  ReplayerCore core(config_);
  const int n = core.num_markers();
  EXPECT_EQ(n, 46);
  // Certus: 4600 Hz / (46 + 2) markers
  EXPECT_NEAR(core.frame_rate(), 4600.0 / 48.0, 1e-9);
  auto msg = std::make_unique<mimic_msgs::msg::MarkerFrame>();
  ASSERT_TRUE(core.Fill(3, 1'000'000'000, *msg));
  EXPECT_EQ(msg->seq(), 3u);
  EXPECT_EQ(msg->num_markers(), 46u);
  // capture instant = the frame's last strobe; strobe offsets step back one marker period each
  const int64_t period = static_cast<int64_t>(std::llround(1e9 / core.frame_rate()));
  const int64_t last_strobe = static_cast<int64_t>(std::llround(1e9 * 45 / 4600.0));
  EXPECT_NEAR(msg->stamps().capture_ns(), 1'000'000'000 + 3 * period + last_strobe, 2);
  EXPECT_EQ(msg->markers()[45].strobe_offset_ns(), 0);
  EXPECT_NEAR(msg->markers()[0].strobe_offset_ns(), -last_strobe, 1);
  // marker i of the frame is the model's marker i, sampled at its own strobe instant
  const PerformerModel& model = core.model();
  for (int i = 0; i < n; ++i) {
    const int col = trial_.MarkerIndex(model.markers[i].name);
    ASSERT_GE(col, 0);
    if (col == 5) {
      EXPECT_FALSE(msg->markers()[i].visible());
      EXPECT_EQ(msg->markers()[i].p_world()[0], kBadFloat);
      continue;
    }
    EXPECT_TRUE(msg->markers()[i].visible()) << model.markers[i].name;
    // between recorded frames 3 and 4 (trial at 120 Hz, OPTOTRAK at 95.8 Hz): near frame 3's sample
    const double t = 3.0 / core.frame_rate() + i / 4600.0;
    const int f = static_cast<int>(t * 120.0);
    EXPECT_LT((Eigen::Vector3d(msg->markers()[i].p_world().data()) - trial_.frames[f].col(col)).norm(), 0.02);
  }
}

TEST_F(ReplayerTest, EndsWithTheTrialUnlessLooping) {
  ReplayerCore once(config_);
  auto msg = std::make_unique<mimic_msgs::msg::MarkerFrame>();
  EXPECT_TRUE(once.Fill(once.frames_per_pass() - 1, 0, *msg));
  EXPECT_FALSE(once.Fill(once.frames_per_pass(), 0, *msg));
  config_.loop = true;
  ReplayerCore looping(config_);
  ASSERT_TRUE(looping.Fill(looping.frames_per_pass() + 2, 0, *msg));
  EXPECT_EQ(msg->loop(), 1u);
  EXPECT_EQ(msg->frame(), 2u);
}

TEST_F(ReplayerTest, ModelMessageCarriesNamesPartsAndYaml) {
  ReplayerCore core(config_);
  auto m = std::make_unique<mimic_msgs::msg::PerformerModel>();
  core.FillModel(7, 123, *m);
  EXPECT_EQ(m->seq(), 7u);
  ASSERT_EQ(m->num_markers(), 46u);
  EXPECT_EQ(std::string(m->markers()[0].name().c_str()), core.model().markers[0].name);
  EXPECT_EQ(m->markers()[0].part(), static_cast<int16_t>(core.model().markers[0].part));
  EXPECT_NE(std::string(m->model_yaml().c_str()).find("mimic_performer_model"), std::string::npos);
}

TEST_F(ReplayerTest, BadInputNamesTheFileOrFlag) {
  ReplayerConfig c = config_;
  c.speed = 0;
  try {
    c.Validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--speed"), std::string::npos);
  }
  c = config_;
  c.trial = dir_ + "/no_such_trial.c3d";
  try {
    ReplayerCore core(c);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_trial.c3d"), std::string::npos) << e.what();
  }
  // a trial without the model's markers
  MarkerTrial other = trial_;
  other.labels[0] = "XXXX";
  WriteC3d(other, dir_ + "/other.c3d");
  c = config_;
  c.trial = dir_ + "/other.c3d";
  try {
    ReplayerCore core(c);
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("lacks the model's markers"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace mimic::nodes
