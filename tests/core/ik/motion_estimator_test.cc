#include "core/ik/motion_estimator.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

using ik_test::kDeg;

constexpr double kNoise = 0.2e-3;                  // m, per coordinate, as in the trials
constexpr double kMaxJointRms = 0.5 * kDeg;        // joint-angle RMS error over the mocap joints
constexpr double kMaxMedianResidual = 2.0 * kNoise;  // median over frames of the per-frame median
constexpr double kExact = 1e-9;

// Joint-angle errors and residuals over a run.
struct Accuracy {
  double sum_sq = 0.0;
  int count = 0;
  std::vector<double> medians;
  int failed = 0;

  void Add(const KinematicModel& model, const Eigen::VectorXd& truth, const IkResult& r) {
    if (r.status == IkStatus::kFailed) ++failed;
    for (int j = 0; j < model.num_joints(); ++j) {
      if (!model.joint(j).mocap) continue;
      sum_sq += (truth[j] - r.theta[j]) * (truth[j] - r.theta[j]);
      ++count;
    }
    if (std::isfinite(r.median_residual)) medians.push_back(r.median_residual);
  }
  double rms() const { return std::sqrt(sum_sq / count); }
  double median_residual() const {
    std::vector<double> m = medians;
    std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
    return m[m.size() / 2];
  }
};

IkFrameInfo Info(const ik_test::Trial& trial, int k) { return {.frame = k, .time = trial.time(k)}; }

// Runs frames [first, last) of `trial` through `est`, accumulating the accuracy.
Accuracy RunFrames(MotionEstimator& est, const ik_test::Trial& trial, int first, int last, bool strobe = false) {
  Accuracy acc;
  for (int k = first; k < last; ++k) {
    const std::span<const double> offsets =
        strobe ? std::span<const double>(trial.strobe_offsets) : std::span<const double>{};
    const IkResult& r = est.Estimate(Info(trial, k), trial.frames[k], offsets);
    acc.Add(est.model(), trial.theta[k], r);
  }
  return acc;
}

class MotionEstimatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new KinematicModel(KinematicModel::Db());
    trial_ = new ik_test::Trial(ik_test::MakeTrial(*model_, {}));  // 1200 frames, 120 Hz, 0.2 mm, 5 %
  }
  static void TearDownTestSuite() {
    delete trial_;
    delete model_;
  }
  static const KinematicModel& model() { return *model_; }
  static const ik_test::Trial& trial() { return *trial_; }

  static KinematicModel* model_;
  static ik_test::Trial* trial_;
};
KinematicModel* MotionEstimatorTest::model_ = nullptr;
ik_test::Trial* MotionEstimatorTest::trial_ = nullptr;

class MotionEstimatorSolverTest : public MotionEstimatorTest, public ::testing::WithParamInterface<IkSolver> {};

TEST_P(MotionEstimatorSolverTest, TracksTheExpressiveTrial) {
  IkOptions options;
  options.solver = GetParam();
  MotionEstimator est(model(), trial().markers, options);
  const Accuracy acc = RunFrames(est, trial(), 0, trial().num_frames());
  std::printf("[ measured ] joint RMS %.3f deg, median residual %.3f mm, re-inits %ld\n", acc.rms() / kDeg,
              acc.median_residual() * 1e3, static_cast<long>(est.stats().reinitialised));
  EXPECT_LT(acc.rms(), kMaxJointRms);
  EXPECT_LT(acc.median_residual(), kMaxMedianResidual);
  EXPECT_EQ(acc.failed, 0);
  EXPECT_EQ(est.stats().frames, trial().num_frames());
  EXPECT_EQ(est.stats().reinit_first_frame, 1);
  EXPECT_EQ(est.stats().held, 0);
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, MotionEstimatorSolverTest,
                         ::testing::Values(IkSolver::kTiny, IkSolver::kCeres),
                         [](const auto& info) { return info.param == IkSolver::kTiny ? "Tiny" : "Ceres"; });

TEST_F(MotionEstimatorTest, ResultCarriesTheSourceAndAllJoints) {
  MotionEstimator est(model(), trial().markers);
  const IkFrameInfo info{.frame = 7, .time = 0.5, .capture_ns = 11, .publish_ns = 22, .receive_ns = 33};
  const IkResult& r = est.Estimate(info, trial().frames[0]);
  EXPECT_EQ(r.source.frame, 7);
  EXPECT_EQ(r.source.time, 0.5);
  EXPECT_EQ(r.source.capture_ns, 11);
  EXPECT_EQ(r.source.publish_ns, 22);
  EXPECT_EQ(r.source.receive_ns, 33);
  EXPECT_EQ(r.status, IkStatus::kReinitialised);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kFirstFrame);
  ASSERT_EQ(r.theta.size(), 30);
  for (int j = 0; j < 30; ++j) {
    if (!model().joint(j).mocap) {
      EXPECT_EQ(r.theta[j], 0.0) << model().joint(j).name;
    }
  }
  EXPECT_GT(r.iterations, 0);
  EXPECT_LE(r.median_residual, r.max_residual);
  EXPECT_LE(r.rms_residual, r.max_residual);
  EXPECT_EQ(r.markers_used + r.markers_missing + r.markers_absurd, est.num_markers());
  EXPECT_EQ(est.num_estimated_joints(), 22);
  // the pose reproduces the markers
  EXPECT_LT((r.X_world_B().translation() - trial().d[0]).norm(), 1e-3);
}

TEST_F(MotionEstimatorTest, ColdStartAtAnArbitraryFrame) {
  MotionEstimator est(model(), trial().markers);
  // a copy: the next frames overwrite the estimator's result
  const IkResult first = est.Estimate(Info(trial(), 537), trial().frames[537]);
  EXPECT_EQ(first.status, IkStatus::kReinitialised);
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[537], first.theta), kMaxJointRms);
  const Accuracy acc = RunFrames(est, trial(), 538, trial().num_frames());
  std::printf("[ measured ] cold start at 537: first frame %.3f deg, then joint RMS %.3f deg, "
              "median residual %.3f mm\n",
              ik_test::JointRmsError(model(), trial().theta[537], first.theta) / kDeg, acc.rms() / kDeg,
              acc.median_residual() * 1e3);
  EXPECT_LT(acc.rms(), kMaxJointRms);
  EXPECT_LT(acc.median_residual(), kMaxMedianResidual);
  EXPECT_EQ(acc.failed, 0);
}

TEST_F(MotionEstimatorTest, ColdStartsAlmostEverywhereLandOnTheTruth) {
  // a fresh estimator at 120 frames across the trial: the first estimate must be right nearly
  // always (a frame where a part shows too few markers to be posed can be ambiguous from markers
  // alone: the head with one marker left, whose rotation about that marker's line is unobservable)
  constexpr double kMinShare = 0.95;
  int good = 0, total = 0;
  for (int k = 0; k < trial().num_frames(); k += 10, ++total) {
    MotionEstimator est(model(), trial().markers);
    const IkResult& r = est.Estimate(Info(trial(), k), trial().frames[k]);
    EXPECT_NE(r.status, IkStatus::kFailed) << "frame " << k;
    good += ik_test::JointRmsError(model(), trial().theta[k], r.theta) < kMaxJointRms;
  }
  std::printf("[ measured ] cold starts within %.1f deg RMS: %d of %d\n", kMaxJointRms / kDeg, good, total);
  EXPECT_GE(good, kMinShare * total) << good << " of " << total;
}

TEST_F(MotionEstimatorTest, DbLimitsHoldForAMotionBeyondThem) {
  ik_test::TrialOptions o;
  o.num_frames = 600;
  o.exceed_db_limits = 20 * kDeg;
  const ik_test::Trial beyond = ik_test::MakeTrial(model(), o);
  IkOptions options;
  options.bounds = IkBounds::kDb;
  MotionEstimator est(model(), beyond.markers, options);
  int at_limit = 0;
  for (int k = 0; k < beyond.num_frames(); ++k) {
    const IkResult& r = est.Estimate(Info(beyond, k), beyond.frames[k]);
    ASSERT_NE(r.status, IkStatus::kFailed) << "frame " << k;
    for (int j = 0; j < model().num_joints(); ++j) {
      const Joint& joint = model().joint(j);
      EXPECT_GE(r.theta[j], joint.lower) << joint.name << " frame " << k;
      EXPECT_LE(r.theta[j], joint.upper) << joint.name << " frame " << k;
      at_limit += joint.mocap && (r.theta[j] == joint.lower || r.theta[j] == joint.upper);
    }
  }
  std::printf("[ measured ] DB limits: %d joint-frames at a limit over %d frames, none beyond\n", at_limit,
              beyond.num_frames());
  EXPECT_GT(at_limit, beyond.num_frames());  // the limits were pressed against, often
  // the same motion with human limits goes beyond DB's
  MotionEstimator human(model(), beyond.markers);
  int beyond_db = 0;
  for (int k = 0; k < beyond.num_frames(); k += 10) {
    const IkResult& r = human.Estimate(Info(beyond, k), beyond.frames[k]);
    for (int j = 0; j < model().num_joints(); ++j) {
      beyond_db += r.theta[j] < model().joint(j).lower - kDeg || r.theta[j] > model().joint(j).upper + kDeg;
    }
  }
  EXPECT_GT(beyond_db, 0);
}

TEST_F(MotionEstimatorTest, ReinitialisesAfterALongGap) {
  MotionEstimator est(model(), trial().markers);
  RunFrames(est, trial(), 0, 200);
  const IkResult& r = est.Estimate(Info(trial(), 500), trial().frames[500]);  // 300 frames later
  EXPECT_EQ(r.status, IkStatus::kReinitialised);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kGap);
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[500], r.theta), kMaxJointRms);
  const Accuracy acc = RunFrames(est, trial(), 501, 700);
  EXPECT_LT(acc.rms(), kMaxJointRms);
  EXPECT_EQ(acc.failed, 0);
  EXPECT_EQ(est.stats().reinit_gap, 1);
}

TEST_F(MotionEstimatorTest, AfterAGapTheJointsLandWhereTheMarkersPutThemNotNearTheFrameBeforeIt) {
  // a poorly fitting model (15 mm of marker noise: the random-walk prior, rms / continuity_step, is
  // then strong) and a 0.5 s gap over which the joints move on: the first frame after it is solved
  // as well as its noise allows, not pulled back toward the frame before the gap
  ik_test::TrialOptions o;
  o.noise = 15e-3;
  o.occlusion = 0.0;
  const ik_test::Trial noisy = ik_test::MakeTrial(model(), o);
  IkOptions options;
  options.max_rms_residual = 0.2;
  MotionEstimator est(model(), noisy.markers, options);
  RunFrames(est, noisy, 0, 201);
  const IkResult& r = est.Estimate(Info(noisy, 261), noisy.frames[261]);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kGap);
  // how far the solution lies back toward the frame before the gap: the share of the way from the
  // truth to that frame, along the line between them (0: not pulled back at all)
  const Eigen::VectorXd& truth = noisy.theta[261];
  const Eigen::VectorXd& before = noisy.theta[200];
  double along = 0.0, span = 0.0;
  for (int j = 0; j < model().num_joints(); ++j) {
    if (!model().joint(j).mocap) continue;
    along += (r.theta[j] - truth[j]) * (before[j] - truth[j]);
    span += (before[j] - truth[j]) * (before[j] - truth[j]);
  }
  const double back = along / span;
  std::printf("moved over the gap %.2f deg RMS; after it %.2f deg off, %.3f of the way back\n",
              ik_test::JointRmsError(model(), truth, before) / kDeg, ik_test::JointRmsError(model(), truth, r.theta) / kDeg,
              back);
  ASSERT_GT(ik_test::JointRmsError(model(), truth, before), 10.0 * kDeg);
  EXPECT_LT(std::abs(back), 0.06);  // the prior toward the frame before the gap: 0.175
}

TEST_F(MotionEstimatorTest, ShortGapsAreBridgedByTheWarmStart) {
  MotionEstimator est(model(), trial().markers);  // max_gap_frames 10
  RunFrames(est, trial(), 0, 100);
  const IkResult& r = est.Estimate(Info(trial(), 106), trial().frames[106]);  // 6 frames dropped
  EXPECT_EQ(r.status, IkStatus::kOk);
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[106], r.theta), kMaxJointRms);
  EXPECT_EQ(est.stats().reinit_gap, 0);
}

TEST_F(MotionEstimatorTest, AFrameIndexGoingBackwardsReinitialises) {
  MotionEstimator est(model(), trial().markers);
  RunFrames(est, trial(), 300, 320);
  const IkResult& r = est.Estimate(Info(trial(), 100), trial().frames[100]);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kGap);
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[100], r.theta), kMaxJointRms);
}

TEST_F(MotionEstimatorTest, ADivergedSolutionIsReinitialisedNotPropagated) {
  // the performer "teleports" to the posture of another trial between two frames; with two LM
  // steps per solve the warm start from the old posture cannot get there, the residual jumps, and
  // the initialiser (exact but for noise here: nothing is occluded) plus two steps recovers
  ik_test::TrialOptions o;
  o.seed = 2;
  o.num_frames = 30;
  o.occlusion = 0.0;
  const ik_test::Trial other = ik_test::MakeTrial(model(), o);
  IkOptions options;
  options.max_iterations = 3;
  MotionEstimator est(model(), trial().markers, options);
  RunFrames(est, trial(), 0, 100);
  const IkResult& r = est.Estimate(Info(trial(), 100), other.frames[0]);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kResidual);
  EXPECT_EQ(r.status, IkStatus::kReinitialised);
  EXPECT_LT(ik_test::JointRmsError(model(), other.theta[0], r.theta), kMaxJointRms);
  EXPECT_LT(r.rms_residual, 3 * kNoise);
  EXPECT_EQ(est.stats().reinit_residual, 1);
  // and the new posture is tracked from there on
  Accuracy after;
  for (int k = 1; k < other.num_frames(); ++k) {
    after.Add(model(), other.theta[k], est.Estimate(Info(trial(), 100 + k), other.frames[k]));
  }
  EXPECT_LT(after.rms(), kMaxJointRms);
  EXPECT_EQ(after.failed, 0);
}

TEST_F(MotionEstimatorTest, InvalidCoordinatesAreCountedAndDropped) {
  MotionEstimator est(model(), trial().markers);
  RunFrames(est, trial(), 0, 50);
  Eigen::Matrix3Xd y = trial().frames[50];
  int occluded = 0;
  for (int i = 0; i < y.cols(); ++i) occluded += !y.col(i).allFinite();
  // five markers visible in this frame get bad coordinates
  std::vector<int> v;
  for (int i = 0; i < y.cols() && v.size() < 5; ++i) {
    if (y.col(i).allFinite()) v.push_back(i);
  }
  y(0, v[0]) = std::numeric_limits<double>::quiet_NaN();   // one NaN coordinate
  y(1, v[1]) = std::numeric_limits<double>::infinity();
  y(2, v[2]) = -std::numeric_limits<double>::infinity();
  y(0, v[3]) = 1e3;                                        // 1 km
  y.col(v[4]).setConstant(-3.697314e28);                   // NDI's BAD_FLOAT, unconverted
  const IkResult& r = est.Estimate(Info(trial(), 50), y);
  EXPECT_EQ(r.markers_missing, occluded + 3);
  EXPECT_EQ(r.markers_absurd, 2);
  EXPECT_EQ(r.markers_used, est.num_markers() - occluded - 5);
  EXPECT_EQ(r.status, IkStatus::kOk);
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[50], r.theta), kMaxJointRms);
  EXPECT_TRUE(r.theta.allFinite());
  EXPECT_EQ(est.stats().markers_absurd, 2);
}

TEST_F(MotionEstimatorTest, FramesWithTooFewMarkersAreHeld) {
  MotionEstimator est(model(), trial().markers);  // min_markers 10
  RunFrames(est, trial(), 0, 100);
  const IkResult previous = est.Estimate(Info(trial(), 100), trial().frames[100]);
  for (int k = 101; k <= 105; ++k) {
    Eigen::Matrix3Xd y = trial().frames[k];
    y.rightCols(y.cols() - 8).setConstant(std::numeric_limits<double>::quiet_NaN());
    const IkResult& r = est.Estimate(Info(trial(), k), y);
    EXPECT_EQ(r.status, IkStatus::kHeld) << k;
    EXPECT_EQ(r.source.frame, k);
    EXPECT_TRUE(r.theta.isApprox(previous.theta, kExact));
    EXPECT_TRUE(r.p_world_B.isApprox(previous.p_world_B, kExact));
    EXPECT_TRUE(std::isnan(r.median_residual));
  }
  EXPECT_EQ(est.stats().held, 5);
  const IkResult& next = est.Estimate(Info(trial(), 106), trial().frames[106]);
  EXPECT_EQ(next.status, IkStatus::kOk);  // 5 frames skipped: within max_gap_frames
  EXPECT_LT(ik_test::JointRmsError(model(), trial().theta[106], next.theta), kMaxJointRms);
}

TEST_F(MotionEstimatorTest, AFirstFrameWithTooFewMarkersFails) {
  MotionEstimator est(model(), trial().markers);
  Eigen::Matrix3Xd y = trial().frames[0];
  y.rightCols(y.cols() - 5).setConstant(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(est.Estimate(Info(trial(), 0), y).status, IkStatus::kFailed);
  EXPECT_EQ(est.stats().failed, 1);
  EXPECT_EQ(est.Estimate(Info(trial(), 1), trial().frames[1]).status, IkStatus::kReinitialised);
}

TEST_F(MotionEstimatorTest, AHiddenLimbKeepsItsAnglesAndTheRestIsTracked) {
  // the left lower arm and hand vanish for half a second: the elbow, which only they observe,
  // keeps its last angle (weak prior); the shoulder is still seen through the upper arm
  MotionEstimator est(model(), trial().markers);
  RunFrames(est, trial(), 0, 300);
  const int elbow = model().JointIndex("l_elbow");
  const double elbow_before = est.Estimate(Info(trial(), 300), trial().frames[300]).theta[elbow];
  const int lower_arm = model().PartLink(BodyPart::kLeftLowerArm), hand = model().PartLink(BodyPart::kLeftHand);
  Accuracy others;
  for (int k = 301; k < 360; ++k) {
    Eigen::Matrix3Xd y = trial().frames[k];
    for (int i = 0; i < y.cols(); ++i) {
      if (trial().markers[i].link == lower_arm || trial().markers[i].link == hand) {
        y.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      }
    }
    const IkResult& r = est.Estimate(Info(trial(), k), y);
    EXPECT_NEAR(r.theta[elbow], elbow_before, kExact) << k;
    Eigen::VectorXd truth = trial().theta[k];
    IkResult masked = r;
    truth[elbow] = masked.theta[elbow] = 0.0;
    others.Add(model(), truth, masked);
  }
  EXPECT_LT(others.rms(), kMaxJointRms);
  EXPECT_EQ(others.failed, 0);
}

TEST_F(MotionEstimatorTest, StrobeCorrectionRemovesTheSamplingSkew) {
  // OPTOTRAK-like: 46 markers strobed at 4600 Hz, frames at 90 Hz (at most 4600 / 48 = 96 Hz):
  // the last marker is sampled 9.8 ms after the first; a brisk motion
  ik_test::TrialOptions o;
  o.num_frames = 600;
  o.rate_hz = 90.0;
  o.strobe_rate_hz = 4600.0;
  o.speed = 1.5;
  const ik_test::Trial strobed = ik_test::MakeTrial(model(), o);
  IkOptions plain_options, corrected_options;
  corrected_options.strobe_correction = true;
  MotionEstimator plain(model(), strobed.markers, plain_options);
  MotionEstimator corrected(model(), strobed.markers, corrected_options);
  const Accuracy without = RunFrames(plain, strobed, 0, strobed.num_frames(), true);
  const Accuracy with = RunFrames(corrected, strobed, 0, strobed.num_frames(), true);
  std::printf("[ measured ] strobe skew: joint RMS %.3f deg uncorrected, %.3f deg corrected\n",
              without.rms() / kDeg, with.rms() / kDeg);
  EXPECT_LT(with.rms(), kMaxJointRms);
  EXPECT_LT(with.rms(), 0.5 * without.rms());
  EXPECT_LT(with.median_residual(), kMaxMedianResidual);
  EXPECT_EQ(with.failed, 0);
}

TEST_F(MotionEstimatorTest, TurningRoundAndRoundKeepsTheRotationVectorWrapped) {
  ik_test::TrialOptions o;
  o.num_frames = 1200;
  o.yaw_rate = 2.0;  // rad/s: about 4 turns in 10 s
  const ik_test::Trial turning = ik_test::MakeTrial(model(), o);
  MotionEstimator est(model(), turning.markers);
  Accuracy acc;
  for (int k = 0; k < turning.num_frames(); ++k) {
    const IkResult& r = est.Estimate(Info(turning, k), turning.frames[k]);
    EXPECT_LE(r.r_world_B.norm(), M_PI + kExact) << k;
    acc.Add(model(), turning.theta[k], r);
  }
  EXPECT_LT(acc.rms(), kMaxJointRms);
  EXPECT_EQ(acc.failed, 0);
}

TEST_F(MotionEstimatorTest, AMarkerWithZeroWeightIsIgnored) {
  // marker 10 is stuck 5 cm off its place: with weight 0 the estimate does not notice
  ik_test::Trial bad = trial();
  for (Eigen::Matrix3Xd& y : bad.frames) y(0, 10) += 0.05;
  IkOptions weighted;
  weighted.marker_weights.assign(bad.markers.size(), 1.0);
  weighted.marker_weights[10] = 0.0;
  MotionEstimator ignoring(model(), bad.markers, weighted);
  MotionEstimator trusting(model(), bad.markers);
  const Accuracy ignored = RunFrames(ignoring, bad, 0, 300);
  const Accuracy trusted = RunFrames(trusting, bad, 0, 300);
  EXPECT_LT(ignored.rms(), kMaxJointRms);
  EXPECT_GT(trusted.rms(), 2.0 * ignored.rms());
}

TEST_F(MotionEstimatorTest, ResetForgetsThePast) {
  MotionEstimator est(model(), trial().markers);
  RunFrames(est, trial(), 0, 20);
  est.Reset();
  EXPECT_EQ(est.stats().frames, 0);
  const IkResult& r = est.Estimate(Info(trial(), 20), trial().frames[20]);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kFirstFrame);
}

TEST_F(MotionEstimatorTest, AMovedEstimatorCarriesOn) {
  // the estimator's parts point at one another; a move must keep them valid
  std::vector<MotionEstimator> estimators;
  estimators.emplace_back(model(), trial().markers);
  RunFrames(estimators[0], trial(), 0, 100);
  MotionEstimator moved = std::move(estimators[0]);
  estimators.clear();
  const IkResult& r = moved.Estimate(Info(trial(), 100), trial().frames[100]);
  EXPECT_EQ(r.status, IkStatus::kOk);  // warm, from the state it had
  const Accuracy acc = RunFrames(moved, trial(), 101, 300);
  EXPECT_LT(acc.rms(), kMaxJointRms);
}

TEST_F(MotionEstimatorTest, WrongSizesThrow) {
  MotionEstimator est(model(), trial().markers);
  const Eigen::Matrix3Xd short_frame = trial().frames[0].leftCols(10);
  EXPECT_THROW(est.Estimate(Info(trial(), 0), short_frame), std::invalid_argument);
  const std::vector<double> offsets(3, 0.0);
  EXPECT_THROW(est.Estimate(Info(trial(), 0), trial().frames[0], offsets), std::invalid_argument);
}

TEST_F(MotionEstimatorTest, InvalidOptionsNameTheirField) {
  struct Case {
    const char* field;
    void (*spoil)(IkOptions&);
  };
  const Case cases[] = {
      {"max_iterations", [](IkOptions& o) { o.max_iterations = 1; }},
      {"function_tolerance", [](IkOptions& o) { o.function_tolerance = 0.0; }},
      {"parameter_tolerance", [](IkOptions& o) { o.parameter_tolerance = 1.0; }},
      {"max_bound_restarts", [](IkOptions& o) { o.max_bound_restarts = -1; }},
      {"marker_weights", [](IkOptions& o) { o.marker_weights = {1.0, 2.0}; }},
      {"marker_weights", [](IkOptions& o) { o.marker_weights.assign(46, -1.0); }},
      {"prior_stiffness", [](IkOptions& o) { o.prior_stiffness = 0.0; }},
      {"absurd_coordinate", [](IkOptions& o) { o.absurd_coordinate = -1.0; }},
      {"min_markers", [](IkOptions& o) { o.min_markers = 2; }},
      {"max_gap_frames", [](IkOptions& o) { o.max_gap_frames = -1; }},
      {"max_rms_residual", [](IkOptions& o) { o.max_rms_residual = std::numeric_limits<double>::quiet_NaN(); }},
      {"residual_jump_ratio", [](IkOptions& o) { o.residual_jump_ratio = 1.0; }},
      {"residual_jump_floor", [](IkOptions& o) { o.residual_jump_floor = 0.0; }},
  };
  for (const Case& c : cases) {
    IkOptions o;
    c.spoil(o);
    try {
      MotionEstimator est(model(), trial().markers, o);
      ADD_FAILURE() << c.field << ": accepted";
    } catch (const IkConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace mimic
