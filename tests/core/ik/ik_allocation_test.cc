// The per-frame path allocates nothing: 1,000+ frames through MotionEstimator (TinySolver) with
// every branch taken (warm start, occlusion, invalid coordinates, held frames, a gap and a residual
// jump that re-initialise, strobe correction), counting every heap allocation of the process.
//
// Counted with tests/allocation_counter.h (operator new and malloc: Eigen allocates with
// std::malloc).

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/ik/motion_estimator.h"
#include "tests/allocation_counter.h"
#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

constexpr int kFrames = 1100;

// One frame as the estimator gets it, prepared before counting starts.
struct Input {
  IkFrameInfo info;
  Eigen::Matrix3Xd markers;
};

TEST(IkAllocationTest, EstimateAllocatesNothingOverAThousandFrames) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel model = KinematicModel::Db();
  ik_test::TrialOptions o;
  o.num_frames = kFrames;
  const ik_test::Trial trial = ik_test::MakeTrial(model, o);
  const int m = static_cast<int>(trial.markers.size());
  std::vector<double> offsets(m);
  for (int i = 0; i < m; ++i) offsets[i] = i / 4600.0;
  o.seed = 9;
  o.num_frames = 1;
  o.occlusion = 0.0;
  const ik_test::Trial elsewhere = ik_test::MakeTrial(model, o);

  // the frame sequence: frames 500-519 dropped (a gap), 200-204 with too few markers (held),
  // frame 300 with invalid coordinates, frame 800 a posture from elsewhere (a residual jump)
  std::vector<Input> inputs;
  for (int k = 0; k < kFrames; ++k) {
    if (k >= 500 && k < 520) continue;
    Input in{{.frame = k, .time = trial.time(k), .capture_ns = k}, trial.frames[k]};
    if (k >= 200 && k < 205) in.markers.rightCols(m - 6).setConstant(std::numeric_limits<double>::quiet_NaN());
    if (k == 300) {
      in.markers(0, 1) = std::numeric_limits<double>::infinity();
      in.markers(1, 2) = 1e4;
    }
    if (k == 800) in.markers = elsewhere.frames[0];
    inputs.push_back(in);
  }

  IkOptions options;
  options.strobe_correction = true;
  options.max_iterations = 3;  // so that the jump at frame 800 does call for the initialiser
  MotionEstimator est(model, trial.markers, options);
  std::vector<IkResult> results(inputs.size());

  alloc_counter::StartCounting();
  for (size_t f = 0; f < inputs.size(); ++f) {
    results[f] = est.Estimate(inputs[f].info, inputs[f].markers, offsets);
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();

  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  // every branch was taken
  EXPECT_GE(static_cast<long>(inputs.size()), 1000);
  EXPECT_EQ(est.stats().held, 5);
  EXPECT_EQ(est.stats().reinit_gap, 1);
  EXPECT_GE(est.stats().reinit_residual, 1);
  EXPECT_GE(est.stats().markers_absurd, 1);
  EXPECT_GT(est.stats().markers_missing, 0);
  EXPECT_GT(est.stats().ok, 900);
  EXPECT_EQ(results.back().source.capture_ns, kFrames - 1);
}

// The continuity prior at the shoulders' lock and the hold it carries from frame to frame after an
// arm leaves the lock (continuity_prior.h) allocate nothing either.
TEST(IkAllocationTest, TheContinuityPriorThroughTheShoulderLockAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel model = KinematicModel::Db();
  ik_test::TrialOptions o;
  o.num_frames = kFrames;
  o.max_shoulder_abd = 150.0 * ik_test::kDeg;  // through 90 deg abduction
  const ik_test::Trial trial = ik_test::MakeTrial(model, o);
  // the arms do pass the lock (the prior's reach, sigma = sqrt(1 - |sin abd|) < 0.2) and leave it
  int locked = 0, free = 0;
  for (const Eigen::VectorXd& theta : trial.theta) {
    for (const char* name : {"l_shoulder_abd", "r_shoulder_abd"}) {
      const double sigma = std::sqrt(1.0 - std::abs(std::sin(theta[model.JointIndex(name)])));
      ++(sigma < 0.2 ? locked : free);
    }
  }
  ASSERT_GT(locked, 50);
  ASSERT_GT(free, 50);

  MotionEstimator est(model, trial.markers);
  std::vector<IkResult> results(trial.num_frames());
  alloc_counter::StartCounting();
  for (int k = 0; k < trial.num_frames(); ++k) {
    results[k] = est.Estimate({.frame = k, .time = trial.time(k)}, trial.frames[k]);
  }
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(est.stats().ok, 1000);
}

}  // namespace
}  // namespace mimic
