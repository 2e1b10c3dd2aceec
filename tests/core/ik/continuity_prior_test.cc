// The continuity prior at DB's shoulder gimbal lock (continuity_prior.h) and the estimator's
// behaviour through it: arms raised through 90 deg abduction, a T-pose held, a re-initialisation
// in the T-pose. The trajectories are built here from DB's model (the markers of ik_test_trial.h).
#include "core/ik/continuity_prior.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "core/ik/motion_estimator.h"
#include "tests/core/ik/ik_test_trial.h"

namespace mimic {
namespace {

using ik_test::kDeg;

class ContinuityPriorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { model_ = new KinematicModel(KinematicModel::Db()); }
  static void TearDownTestSuite() { delete model_; }
  static const KinematicModel& model() { return *model_; }
  static int J(const char* name) { return model().JointIndex(name); }
  static KinematicModel* model_;
};
KinematicModel* ContinuityPriorTest::model_ = nullptr;

TEST_F(ContinuityPriorTest, FindsDbsThreeAxisJointsProximalFirst) {
  const std::vector<ThreeAxisJoint> found = FindThreeAxisJoints(model());
  ASSERT_EQ(found.size(), 4u);
  auto has = [&](const char* a, const char* b, const char* c) {
    for (const ThreeAxisJoint& t : found) {
      if (t.joints == std::array<int, 3>{J(a), J(b), J(c)}) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("l_shoulder_flex", "l_shoulder_abd", "l_shoulder_rot"));
  EXPECT_TRUE(has("r_shoulder_flex", "r_shoulder_abd", "r_shoulder_rot"));
  EXPECT_TRUE(has("neck_pitch", "neck_roll", "neck_yaw"));
  // the tree is rooted at the torso: the waist is crossed from yaw to pitch
  EXPECT_TRUE(has("waist_yaw", "waist_roll", "waist_pitch"));
}

TEST_F(ContinuityPriorTest, ConditioningOfTheShoulderFollowsItsAbduction) {
  const std::vector<ThreeAxisJoint> three = FindThreeAxisJoints(model());
  const std::vector<BodyPoint> markers = ik_test::MakeMarkers(model());
  MarkerResidual residual(model(), markers, {}, IkBounds::kHuman, static_cast<int>(three.size()));
  ContinuityPrior prior(residual, three, 0.3, 0.2);
  int shoulder = -1;
  for (int g = 0; g < prior.num_joints(); ++g) {
    if (three[g].joints[0] == J("l_shoulder_flex")) shoulder = g;
  }
  ASSERT_GE(shoulder, 0);
  std::vector<double> x(residual.num_unknowns(), 0.0);
  const int abd = 6 + residual.EstimatedIndex(J("l_shoulder_abd"));
  const int flex = 6 + residual.EstimatedIndex(J("l_shoulder_flex"));
  const int rot = 6 + residual.EstimatedIndex(J("l_shoulder_rot"));
  for (double a : {0.0, 30.0, 60.0, 80.0, 89.0, 90.0, 100.0, 150.0}) {
    x[abd] = a * kDeg;
    x[flex] = 0.4;  // flexion does not change the conditioning
    Eigen::Vector3d v;
    const double sigma = prior.Conditioning(shoulder, x.data(), &v);
    EXPECT_NEAR(sigma, std::sqrt(1.0 - std::abs(std::sin(a * kDeg))), 1e-7) << a;
    if (a == 90.0) {
      // the null direction: flexion and rotation against each other, abduction untouched
      EXPECT_NEAR(std::abs(v[0]), std::sqrt(0.5), 1e-9);
      EXPECT_NEAR(v[1], 0.0, 1e-9);
      EXPECT_NEAR(std::abs(v[2]), std::sqrt(0.5), 1e-9);
    }
  }
  // the prior applies near the lock only, as a row along the null direction v
  std::vector<int> all(markers.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  residual.SetMarkers(all, Eigen::Matrix3Xd::Zero(3, residual.num_markers()));
  x[abd] = 40 * kDeg;
  EXPECT_EQ(prior.Apply(x.data()), 0);
  x[abd] = 85 * kDeg;
  EXPECT_EQ(prior.Apply(x.data()), 1);
  Eigen::VectorXd r(residual.num_residuals());
  const int row = 3 * residual.num_markers() + residual.num_estimated() + shoulder;
  auto prior_row = [&](double d_flex, double d_abd, double d_rot) {
    std::vector<double> moved = x;
    moved[flex] += d_flex;
    moved[abd] += d_abd;
    moved[rot] += d_rot;
    residual.Evaluate(moved.data(), r.data(), nullptr, 0);
    return r[row];
  };
  Eigen::Vector3d v;
  prior.Conditioning(shoulder, x.data(), &v);
  EXPECT_EQ(prior_row(0, 0, 0), 0.0);               // nothing at the reference
  EXPECT_GT(std::abs(prior_row(0.1, 0, -0.1)), 0.0);  // flexion against rotation: the null direction
  EXPECT_NEAR(prior_row(0.2, 0, -0.2), 2 * prior_row(0.1, 0, -0.1), 1e-12);  // linear
  EXPECT_NEAR(prior_row(0.1 * v[2], 0.0, -0.1 * v[0]), 0.0, 1e-12);  // nothing across v
}

// A trajectory of DB's joints and its noisy markers; the root still, or turning about the vertical
// by `yaw` (rad, of time) from its rest heading.
struct ArmTrial {
  std::vector<BodyPoint> markers;
  std::vector<Eigen::VectorXd> theta;
  std::vector<Eigen::Matrix3Xd> frames;
  double rate_hz = 120.0;
};

ArmTrial MakeArmTrial(const KinematicModel& model, double seconds, double noise,
                      const std::function<void(double, Eigen::VectorXd&)>& pose,
                      const std::function<double(double)>& yaw = {}) {
  ArmTrial trial;
  trial.markers = ik_test::MakeMarkers(model);
  std::mt19937 rng(5);
  std::normal_distribution<double> gauss(0.0, noise);
  const Eigen::Vector3d r(0.0, 0.0, 0.3), d(0.2, -0.1, 1.4);
  for (int k = 0; k < static_cast<int>(seconds * trial.rate_hz); ++k) {
    Eigen::VectorXd theta = Eigen::VectorXd::Zero(model.num_joints());
    pose(k / trial.rate_hz, theta);
    const Eigen::Vector3d r_k = yaw ? Eigen::Vector3d(r + Eigen::Vector3d(0.0, 0.0, yaw(k / trial.rate_hz))) : r;
    Eigen::Matrix3Xd y = ik_test::MarkerPositions(model, trial.markers, r_k, d, theta);
    for (int i = 0; i < y.cols(); ++i) {
      for (int c = 0; c < 3; ++c) y(c, i) += gauss(rng);
    }
    trial.theta.push_back(theta);
    trial.frames.push_back(y);
  }
  return trial;
}

// What a run of the estimator over a trial gives.
struct ArmRun {
  long flips = 0, flips_reinitialised = 0, reinitialised = 0, failed = 0;
  double max_step = 0.0;        // largest change of an arm joint between frames (rad)
  double worst_median = 0.0;    // largest per-frame median marker residual (m)
  double far_sq = 0.0;          // joint error away from the lock (sigma > 0.3)
  long far_n = 0;
  double far_rms() const { return std::sqrt(far_sq / std::max(far_n, 1L)); }
};

ArmRun Estimate(const KinematicModel& model, const ArmTrial& trial, const IkOptions& options) {
  MotionEstimator est(model, trial.markers, options);
  ArmRun run;
  Eigen::VectorXd previous;
  const int arm_joints[] = {model.JointIndex("l_shoulder_flex"), model.JointIndex("l_shoulder_abd"),
                            model.JointIndex("l_shoulder_rot"),  model.JointIndex("r_shoulder_flex"),
                            model.JointIndex("r_shoulder_abd"), model.JointIndex("r_shoulder_rot")};
  for (int k = 0; k < static_cast<int>(trial.frames.size()); ++k) {
    const IkResult& r = est.Estimate({.frame = k, .time = k / trial.rate_hz}, trial.frames[k]);
    run.failed += r.status == IkStatus::kFailed;
    run.worst_median = std::max(run.worst_median, r.median_residual);
    if (k > 0) {
      for (int j : arm_joints) run.max_step = std::max(run.max_step, std::abs(r.theta[j] - previous[j]));
    }
    previous = r.theta;
    // away from both locks every angle is determined: compare with the truth
    const double la = trial.theta[k][model.JointIndex("l_shoulder_abd")];
    const double ra = trial.theta[k][model.JointIndex("r_shoulder_abd")];
    if (std::sqrt(1.0 - std::abs(std::sin(la))) > 0.3 && std::sqrt(1.0 - std::abs(std::sin(ra))) > 0.3) {
      for (int j = 0; j < model.num_joints(); ++j) {
        if (!model.joint(j).mocap) continue;
        run.far_sq += (r.theta[j] - trial.theta[k][j]) * (r.theta[j] - trial.theta[k][j]);
        ++run.far_n;
      }
    }
  }
  run.flips = est.stats().flips;
  run.flips_reinitialised = est.stats().flips_reinitialised;
  run.reinitialised = est.stats().reinitialised;
  return run;
}

// Both arms rise sideways from hanging through 90 deg to 110 deg and come down, again and again,
// the left one with a little flexion and rotation, the right one held in a T-pose in between; the
// elbows straight, as in a T-pose. 0.5 mm noise per coordinate.
ArmTrial ThroughTheLock(const KinematicModel& model) {
  const int lf = model.JointIndex("l_shoulder_flex"), la = model.JointIndex("l_shoulder_abd"),
            lr = model.JointIndex("l_shoulder_rot"), ra = model.JointIndex("r_shoulder_abd"),
            rr = model.JointIndex("r_shoulder_rot");
  return MakeArmTrial(model, 12.0, 0.5e-3, [=](double t, Eigen::VectorXd& theta) {
    // left: abduction 10 -> 110 -> 10 deg, period 4 s; flexion and rotation swaying
    theta[la] = (60.0 - 50.0 * std::cos(2 * M_PI * t / 4.0)) * kDeg;
    theta[lf] = 10.0 * kDeg * std::sin(2 * M_PI * t / 3.0);
    theta[lr] = 15.0 * kDeg * std::sin(2 * M_PI * t / 5.0);
    // right: up to the T-pose in 2 s, held for 4 s with a slow turn of the arm about itself, down
    const double up = std::clamp(t / 2.0, 0.0, 1.0) - std::clamp((t - 8.0) / 2.0, 0.0, 1.0);
    theta[ra] = 90.0 * kDeg * (0.5 - 0.5 * std::cos(M_PI * up));
    theta[rr] = (t > 2.0 && t < 8.0) ? 20.0 * kDeg * std::sin(2 * M_PI * (t - 2.0) / 6.0) : 0.0;
  });
}

TEST_F(ContinuityPriorTest, ArmsThroughNinetyDegreesAbductionDoNotFlip) {
  const ArmTrial trial = ThroughTheLock(model());
  const ArmRun with = Estimate(model(), trial, IkOptions{});
  IkOptions off;
  off.singularity_damping = 0.0;
  const ArmRun without = Estimate(model(), trial, off);
  std::printf("[ measured ] through the lock: flips %ld (without the prior %ld), largest arm step %.3f rad "
              "(%.3f), worst median residual %.2f mm (%.2f), joint RMS away from the lock %.3f deg (%.3f)\n",
              with.flips, without.flips, with.max_step, without.max_step, with.worst_median * 1e3,
              without.worst_median * 1e3, with.far_rms() / kDeg, without.far_rms() / kDeg);
  EXPECT_EQ(with.flips, 0);
  EXPECT_EQ(with.failed, 0);
  EXPECT_LT(with.max_step, 0.1);  // without the prior: 0.133 rad (printed above)
  // the markers are still fitted to the noise, and away from the lock the angles are the truth
  EXPECT_LT(with.worst_median, 4 * 0.5e-3 * std::sqrt(3.0));
  EXPECT_LT(with.far_rms(), 0.5 * kDeg);
}

// The held lag (DESIGN section 10). The left arm rests near the lock (abduction 92 deg, the elbow
// bent) while its flexion and rotation turn 30 deg against each other, which moves its markers by
// a few millimetres only, and the torso turns slowly by 10 deg: the prior holds the estimate's split
// near the previous frame's, so the estimate lags the truth along the lock's null direction. Then
// the arm leaves the lock fast (abduction 92 -> 124 deg in 6 frames) and the split becomes
// observable: the held lag must be let go over several frames, not in one jump (a flip when the
// markers hardly move, as on HDM05's HDM_bd_05-01_01_120 at frame 673).
TEST_F(ContinuityPriorTest, AHeldLagIsLetGoGraduallyWhenTheArmLeavesTheLock) {
  const int lf = J("l_shoulder_flex"), la = J("l_shoulder_abd"), lr = J("l_shoulder_rot"), le = J("l_elbow");
  // the sign of rotation against flexion that moves no marker at the lock
  const std::vector<BodyPoint> markers = ik_test::MakeMarkers(model());
  auto moved = [&](double sign) {
    Eigen::VectorXd a = Eigen::VectorXd::Zero(model().num_joints());
    a[la] = 90.0 * kDeg;
    a[le] = 60.0 * kDeg;
    Eigen::VectorXd b = a;
    b[lf] += 0.1;
    b[lr] += sign * 0.1;
    const Eigen::Vector3d r(0.0, 0.0, 0.3), d(0.2, -0.1, 1.4);
    return (ik_test::MarkerPositions(model(), markers, r, d, a) - ik_test::MarkerPositions(model(), markers, r, d, b))
        .norm();
  };
  const double null_sign = moved(1.0) < moved(-1.0) ? 1.0 : -1.0;
  ASSERT_LT(moved(null_sign), 1e-6);

  constexpr double kHold = 0.6, kFrame = 1.0 / 120.0;
  auto ramp = [](double u) { return 0.5 - 0.5 * std::cos(M_PI * std::clamp(u, 0.0, 1.0)); };
  const ArmTrial trial = MakeArmTrial(
      model(), 1.0, 0.5e-3,
      [&](double t, Eigen::VectorXd& theta) {
        const double split = 30.0 * kDeg * ramp((t - 0.05) / 0.5);
        theta[lf] = split;
        theta[lr] = null_sign * split;
        theta[le] = 60.0 * kDeg;
        theta[la] = (92.0 + 32.0 * ramp((t - kHold) / (6 * kFrame))) * kDeg;
      },
      [&](double t) { return 10.0 * kDeg * ramp(t / kHold); });

  auto run = [&](const IkOptions& options, double* lag, double* max_step, double* end_error) {
    MotionEstimator est(model(), trial.markers, options);
    Eigen::VectorXd previous;
    *lag = *max_step = *end_error = 0.0;
    long flips = 0;
    for (int k = 0; k < static_cast<int>(trial.frames.size()); ++k) {
      const IkResult& r = est.Estimate({.frame = k, .time = k * kFrame}, trial.frames[k]);
      EXPECT_NE(r.status, IkStatus::kFailed) << k;
      if (k > 0) {
        for (int j : {lf, la, lr}) *max_step = std::max(*max_step, std::abs(r.theta[j] - previous[j]));
      }
      previous = r.theta;
      const double t = k * kFrame;
      if (std::abs(t - kHold) < 0.5 * kFrame) *lag = std::abs(r.theta[lf] - trial.theta[k][lf]);
      if (t > kHold + 0.2) {
        for (int j : {lf, la, lr}) *end_error = std::max(*end_error, std::abs(r.theta[j] - trial.theta[k][j]));
      }
    }
    flips = est.stats().flips;
    return flips;
  };
  double true_step = 0.0;
  for (size_t k = 1; k < trial.theta.size(); ++k) {
    for (int j : {lf, la, lr}) true_step = std::max(true_step, std::abs(trial.theta[k][j] - trial.theta[k - 1][j]));
  }
  ASSERT_LT(true_step, 0.2);
  double lag = 0.0, max_step = 0.0, end_error = 0.0;
  const long flips = run(IkOptions{}, &lag, &max_step, &end_error);
  IkOptions at_once;  // the hold follows the conditioning alone
  at_once.singularity_release_time = 0.0;
  double lag_at_once = 0.0, step_at_once = 0.0, end_error_at_once = 0.0;
  run(at_once, &lag_at_once, &step_at_once, &end_error_at_once);
  std::printf("[ measured ] held lag at the exit: flexion %.1f deg behind, largest shoulder step %.3f rad "
              "(let go at once: %.3f; the truth's: %.3f), error 0.2 s after the exit %.2f deg, flips %ld\n",
              lag / kDeg, max_step, step_at_once, true_step, end_error / kDeg, flips);
  // the mechanism is there: at the lock the estimate's split is held well behind the truth, and
  // let go at once it jumps by more than a flip's step
  EXPECT_GT(lag, 10.0 * kDeg);
  EXPECT_GT(step_at_once, 0.25);
  // faded in time, it is let go in smaller steps, to the truth
  EXPECT_LT(max_step, 0.2);
  EXPECT_LT(end_error, 1.0 * kDeg);
}

TEST_F(ContinuityPriorTest, AReinitialisationInATPoseKeepsTheBranch) {
  // the left arm reaches the T-pose by a horizontal swing from straight ahead (flexion 90 deg,
  // abduction 0 -> 90 deg), so its estimate there has flexion near 90 deg and the rotation
  // against it; after a gap of 20 frames the initialiser starts afresh in the T-pose
  const int lf = J("l_shoulder_flex"), la = J("l_shoulder_abd");
  const ArmTrial trial = MakeArmTrial(model(), 4.0, 0.5e-3, [=](double t, Eigen::VectorXd& theta) {
    theta[lf] = 90.0 * kDeg;
    theta[la] = 90.0 * kDeg * std::clamp(t / 2.0, 0.0, 1.0);
  });
  MotionEstimator est(model(), trial.markers);
  const int gap_from = 300, gap_to = 321;  // frames 301..320 not seen
  Eigen::VectorXd before;
  for (int k = 0; k <= gap_from; ++k) before = est.Estimate({.frame = k, .time = k / 120.0}, trial.frames[k]).theta;
  ASSERT_NEAR(before[la], 90 * kDeg, 2 * kDeg);
  const IkResult& r = est.Estimate({.frame = gap_to, .time = gap_to / 120.0}, trial.frames[gap_to]);
  EXPECT_EQ(r.status, IkStatus::kReinitialised);
  EXPECT_EQ(r.reinit_reason, IkReinitReason::kGap);
  std::printf("[ measured ] T-pose re-initialisation: flexion %.1f -> %.1f deg, rotation %.1f -> %.1f deg\n",
              before[lf] / kDeg, r.theta[lf] / kDeg, before[J("l_shoulder_rot")] / kDeg,
              r.theta[J("l_shoulder_rot")] / kDeg);
  for (const char* name : {"l_shoulder_flex", "l_shoulder_abd", "l_shoulder_rot"}) {
    EXPECT_NEAR(r.theta[J(name)], before[J(name)], 0.1) << name;
  }
  EXPECT_EQ(r.flipped, 0u);
}

TEST_F(ContinuityPriorTest, AFirstFrameInATPoseTakesTheSplitNearestZero) {
  // DB in a T-pose (abduction 90 deg, no flexion or rotation): from markers alone only the sum of
  // flexion and rotation is known; the first frame takes the angles nearest DB's zero
  const int la = J("l_shoulder_abd"), ra = J("r_shoulder_abd");
  const ArmTrial trial = MakeArmTrial(model(), 0.5, 0.5e-3, [=](double, Eigen::VectorXd& theta) {
    theta[la] = theta[ra] = 90.0 * kDeg;
  });
  MotionEstimator est(model(), trial.markers);
  const IkResult& r = est.Estimate({.frame = 0, .time = 0.0}, trial.frames[0]);
  for (const char* name : {"l_shoulder_flex", "l_shoulder_rot", "r_shoulder_flex", "r_shoulder_rot"}) {
    EXPECT_NEAR(r.theta[J(name)], 0.0, 3 * kDeg) << name;
  }
}

}  // namespace
}  // namespace mimic
