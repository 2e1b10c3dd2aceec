// Offline conversion with a model that calibration estimated (not the truth): the synthetic
// performer's expressive trial with 0.2 mm noise and 5 % occlusion.
#include "core/convert/convert.h"

#include <cmath>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "core/calibration/calibrate.h"
#include "core/model/reference_pose.h"
#include "core/synthetic/synthetic_performer.h"

namespace mimic {
namespace {

constexpr double kNoise = 0.0002;                  // m per coordinate
constexpr double kJointRmsLimit = 0.5 * M_PI / 180;  // rad, over all mocap-driven joints

class ConvertTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const KinematicModel db = KinematicModel::Db();
    truth_ = new PerformerModel(MakeSyntheticPerformer(db));
    OcclusionConfig oc;
    oc.fraction = 0.05;
    oc.mean_burst = 12.0;
    SyntheticTrialOptions zo;
    zo.motion = SyntheticMotion::kZero;
    zo.seconds = 3.0;
    SyntheticTrial zero = MakeSyntheticTrial(*truth_, zo);
    SyntheticTrialOptions ro;
    ro.motion = SyntheticMotion::kRom;
    ro.seconds = 20.0;
    ro.seed = 3;
    SyntheticTrial rom = MakeSyntheticTrial(*truth_, ro);
    AddMeasurementErrors(zero.markers, kNoise, oc, 21);
    AddMeasurementErrors(rom.markers, kNoise, oc, 22);
    const LabelledMarkers lm = LabelsFromModel(*truth_, rom.markers, "LSHO", "RSHO");
    model_ = new PerformerModel(Calibrate(db, zero.markers, lm, rom.markers, lm, CalibrationOptions{}));
    SyntheticTrialOptions d;
    d.motion = SyntheticMotion::kDance;
    d.seconds = 30.0;
    d.seed = 4;
    dance_ = new SyntheticTrial(MakeSyntheticTrial(*truth_, d));
    AddMeasurementErrors(dance_->markers, kNoise, oc, 23);
  }
  static void TearDownTestSuite() {
    delete truth_;
    delete model_;
    delete dance_;
  }

  // RMS joint-angle error over the mocap-driven joints from `first` on.
  static double JointRms(const ConvertedTrial& c, int first) {
    double sum = 0.0;
    int n = 0;
    for (size_t f = 0; f < c.frames.size(); ++f) {
      for (int j = 0; j < truth_->kinematics.num_joints(); ++j) {
        if (!truth_->kinematics.joint(j).mocap) continue;
        const double e = c.frames[f].theta[j] - dance_->theta[first + f][j];
        sum += e * e;
        ++n;
      }
    }
    return std::sqrt(sum / n);
  }

  static PerformerModel* truth_;
  static PerformerModel* model_;
  static SyntheticTrial* dance_;
};
PerformerModel* ConvertTest::truth_ = nullptr;
PerformerModel* ConvertTest::model_ = nullptr;
SyntheticTrial* ConvertTest::dance_ = nullptr;

TEST_F(ConvertTest, CalibratedModelTracksTheTruth) {
  const std::vector<int> columns = ModelColumns(*model_, dance_->markers);
  const ConvertedTrial c = ConvertTrial(*model_, dance_->markers, columns, IkOptions{});
  const ConvertSummary s = Summarise(c, model_->kinematics, IkBounds::kHuman);
  const double rms = JointRms(c, 0);
  std::printf("converted %d frames: joint RMS %.3f deg, median residual %.3f mm (p95 %.3f), iterations median %.0f "
              "mean %.2f, %d re-initialised, %d failed\n",
              s.frames, rms * 180 / M_PI, s.residual_median * 1e3, s.residual_p95 * 1e3, s.iterations_median,
              s.iterations_mean, s.reinitialised, s.failed);
  EXPECT_LT(rms, kJointRmsLimit);
  EXPECT_LT(s.residual_median, 2.0 * kNoise * std::sqrt(3.0));  // a marker's 3-D noise is sqrt(3) sigma
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(s.joints_outside_limits, 0);
}

TEST_F(ConvertTest, ColdStartAtAnArbitraryFrame) {
  MarkerTrial tail = dance_->markers;
  const int first = 1777;
  tail.frames.erase(tail.frames.begin(), tail.frames.begin() + first);
  const ConvertedTrial c = ConvertTrial(*model_, tail, ModelColumns(*model_, tail), IkOptions{});
  const ConvertSummary s = Summarise(c, model_->kinematics, IkBounds::kHuman);
  EXPECT_LT(JointRms(c, first), kJointRmsLimit);
  EXPECT_EQ(s.failed, 0);
  EXPECT_EQ(c.frames[0].status, IkStatus::kReinitialised);
}

TEST_F(ConvertTest, CsvHasTheDocumentedColumns) {
  MarkerTrial head = dance_->markers;
  head.frames.resize(50);
  const ConvertedTrial c = ConvertTrial(*model_, head, ModelColumns(*model_, head), IkOptions{});
  const std::string path = ::testing::TempDir() + "/joints.csv";
  WriteJointsCsv(c, head, model_->kinematics, path);
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("frame,time,rx,ry,rz,dx,dy,dz,waist_pitch,", 0), 0u) << header;
  EXPECT_NE(header.find(",r_ankle"), std::string::npos);
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 50);
  EXPECT_THROW(WriteJointsCsv(c, head, model_->kinematics, "/nonexistent/dir/joints.csv"), std::runtime_error);
}

TEST_F(ConvertTest, NoModelMarkerInTheTrialIsAnError) {
  MarkerTrial other = dance_->markers;
  for (std::string& l : other.labels) l = "X" + l;
  EXPECT_THROW(ModelColumns(*model_, other), std::runtime_error);
}

}  // namespace
}  // namespace mimic
