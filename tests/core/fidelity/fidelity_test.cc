// CompareJointSeries on synthetic series whose answer is known: a delayed copy of the performer gives
// its delay as the best lag and the analytic error at lag 0; an offset on one joint shows in that
// joint alone; non-mocap joints, gaps and the ends of the series are left out as documented.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "core/fidelity/fidelity.h"
#include "tests/core/fidelity/fidelity_test_series.h"

namespace mimic {
namespace {

using fidelity_test::Motion;
using fidelity_test::Sample;
using fidelity_test::Times;

// linear interpolation of the performer (100 Hz with stamps jittered by up to 0.3 of a period, so
// intervals up to 16 ms; |q''| <= 0.8 (2 pi 1.5)^2) errs by at most h^2 / 8 |q''| = 2.3e-3 rad, much less
// on average
constexpr double kInterpolation = 1e-3;     // rad, on an RMS
constexpr double kInterpolationMax = 3e-3;  // rad, on a max
constexpr double kLagTolerance = 2e-4;   // s

class FidelityTest : public ::testing::Test {
 protected:
  const KinematicModel db_ = KinematicModel::Db();
  const std::vector<int> mocap_ = MocapJoints(db_);
  const Motion motion_;
  // the performer at ~100 Hz with jittered stamps, 20 s; the robot at 420 Hz
  const JointSeries performer_ = Sample(Times(0.0, 20.0, 100.0, 0.3), [&](double t) { return motion_.At(t); });
  const std::vector<int64_t> robot_t_ = Times(0.0, 20.0, 420.0);

  JointSeries Delayed(double d) const {
    return Sample(robot_t_, [&](double t) { return motion_.At(t - d); });
  }
  // the compared set of fidelity.h, written out: t - lag_max >= first, t <= last (no gaps here)
  std::vector<double> ComparedTimes(const FidelityOptions& o) const {
    std::vector<double> out;
    for (int64_t t : robot_t_) {
      if (t - std::llround(o.lag_max * 1e9) >= performer_.t_ns.front() && t <= performer_.t_ns.back()) {
        out.push_back(static_cast<double>(t) * 1e-9);
      }
    }
    return out;
  }
};

TEST_F(FidelityTest, MocapJointsAreTheTwentyTwoOfTable1) {
  EXPECT_EQ(mocap_.size(), 22u);
  for (int j : mocap_) EXPECT_TRUE(db_.joint(j).mocap);
  EXPECT_EQ(std::count(mocap_.begin(), mocap_.end(), db_.JointIndex("l_wrist_flex")), 0);
}

TEST_F(FidelityTest, ADelayedCopyGivesItsDelayAndTheAnalyticErrorAtLagZero) {
  const double d = 0.0374;
  const FidelityOptions o;
  const FidelityReport r = CompareJointSeries(db_, performer_, Delayed(d), mocap_, o);

  // the error at lag 0, from the analytic motion over the same samples
  const std::vector<double> times = ComparedTimes(o);
  ASSERT_EQ(r.compared, static_cast<int64_t>(times.size()));
  double sum = 0, max = 0;
  std::vector<double> joint_sum(mocap_.size(), 0.0);
  for (double t : times) {
    for (size_t i = 0; i < mocap_.size(); ++i) {
      const double e = motion_.At(mocap_[i], t - d) - motion_.At(mocap_[i], t);
      sum += e * e;
      joint_sum[i] += e * e;
      max = std::max(max, std::abs(e));
    }
  }
  const double expected_rms = std::sqrt(sum / (times.size() * mocap_.size()));
  EXPECT_GT(expected_rms, 0.05);  // the delay matters: the test can tell
  EXPECT_NEAR(r.at_zero.overall.rms, expected_rms, kInterpolation);
  EXPECT_NEAR(r.at_zero.overall.max, max, kInterpolationMax);
  for (size_t i = 0; i < mocap_.size(); ++i) {
    EXPECT_NEAR(r.at_zero.joints[i].rms, std::sqrt(joint_sum[i] / times.size()), kInterpolation) << r.joint_names[i];
  }

  // the best lag is the delay, and there the robot is the performer up to the interpolation
  EXPECT_NEAR(r.at_best.lag, d, kLagTolerance);
  EXPECT_LT(r.at_best.overall.rms, kInterpolation);
  EXPECT_LT(r.at_best.overall.max, kInterpolationMax);
  EXPECT_FALSE(r.best_at_limit);
  // the curve: its minimum on the grid is at the grid point nearest the delay
  const auto grid_best = std::min_element(r.rms_by_lag.begin(), r.rms_by_lag.end()) - r.rms_by_lag.begin();
  EXPECT_NEAR(r.lags[grid_best], d, 0.0006);
  EXPECT_EQ(r.lags.size(), 301u);
  EXPECT_DOUBLE_EQ(r.rms_by_lag[0], r.at_zero.overall.rms);
}

TEST_F(FidelityTest, TheDelayIsFoundBetweenGridPointsOfACoarseGrid) {
  FidelityOptions o;
  o.lag_step = 0.02;
  const FidelityReport r = CompareJointSeries(db_, performer_, Delayed(0.1234), mocap_, o);
  EXPECT_NEAR(r.at_best.lag, 0.1234, kLagTolerance);
  EXPECT_EQ(r.lags.size(), 16u);
}

TEST_F(FidelityTest, ARobotAheadOfThePerformerIsBestAtLagZero) {
  const FidelityReport r = CompareJointSeries(db_, performer_, Delayed(-0.05), mocap_);
  EXPECT_LT(r.at_best.lag, 1e-3);
  EXPECT_NEAR(r.at_best.overall.rms, r.at_zero.overall.rms, 1e-3);
  EXPECT_GT(r.at_zero.overall.rms, 0.05);
}

TEST_F(FidelityTest, ADelayBeyondTheSearchIsReportedAtItsLimit) {
  FidelityOptions o;
  o.lag_max = 0.2;
  const FidelityReport r = CompareJointSeries(db_, performer_, Delayed(0.35), mocap_, o);
  EXPECT_TRUE(r.best_at_limit);
  EXPECT_NEAR(r.at_best.lag, 0.2, 1e-3);
}

TEST_F(FidelityTest, AnOffsetOnOneJointShowsInThatJointAloneAndNonMocapJointsDoNotCount) {
  const int hip = db_.JointIndex("r_hip_flex");
  const int wrist = db_.JointIndex("l_wrist_flex");
  const JointSeries robot = Sample(robot_t_, [&](double t) {
    Eigen::VectorXd q = motion_.At(t);
    q[hip] += 0.1;
    q[wrist] += 0.7;  // not a mocap joint: not compared
    return q;
  });
  const FidelityReport r = CompareJointSeries(db_, performer_, robot, mocap_);
  EXPECT_LT(r.at_best.lag, 1e-3);
  ASSERT_GE(r.at_best.worst, 0);
  EXPECT_EQ(r.joint_names[r.at_best.worst], "r_hip_flex");
  for (size_t i = 0; i < r.joints.size(); ++i) {
    if (r.joints[i] == hip) {
      EXPECT_NEAR(r.at_zero.joints[i].rms, 0.1, kInterpolation);
      EXPECT_NEAR(r.at_zero.joints[i].max, 0.1, kInterpolationMax);
    } else {
      EXPECT_LT(r.at_zero.joints[i].rms, kInterpolation) << r.joint_names[i];
    }
  }
  EXPECT_NEAR(r.at_zero.overall.rms, 0.1 / std::sqrt(22.0), kInterpolation);
  EXPECT_NEAR(r.at_zero.overall.max, 0.1, kInterpolationMax);
}

TEST_F(FidelityTest, RobotSamplesOverAPerformerGapAreNotCompared) {
  // the performer is silent from 8 s to 8.5 s; the robot does something else meanwhile
  JointSeries performer = performer_;
  std::vector<int64_t> t;
  std::vector<int> keep;
  for (int k = 0; k < performer.size(); ++k) {
    const double s = static_cast<double>(performer.t_ns[k]) * 1e-9;
    if (s < 8.0 || s > 8.5) keep.push_back(k);
  }
  JointSeries cut;
  cut.q.resize(performer.num_joints(), static_cast<Eigen::Index>(keep.size()));
  for (size_t i = 0; i < keep.size(); ++i) {
    cut.t_ns.push_back(performer.t_ns[keep[i]]);
    cut.q.col(static_cast<Eigen::Index>(i)) = performer.q.col(keep[i]);
  }
  const double d = 0.02;
  const JointSeries robot = Sample(robot_t_, [&](double s) {
    Eigen::VectorXd q = motion_.At(s - d);
    if (s > 8.0 && s < 8.5 + 0.3) q.array() += 2.0;  // would dominate every figure if compared
    return q;
  });
  const FidelityOptions o;
  const FidelityReport r = CompareJointSeries(db_, cut, robot, mocap_, o);
  EXPECT_NEAR(r.at_best.lag, d, kLagTolerance);
  EXPECT_LT(r.at_best.overall.max, kInterpolationMax);
  // exactly the robot samples whose [t - 0.3 s, t] meets the gap are left out
  int64_t expected = 0;
  int64_t gap_a = 0, gap_b = 0;
  for (int k = 0; k + 1 < cut.size(); ++k) {
    if (cut.t_ns[k + 1] - cut.t_ns[k] > 100'000'000) {
      gap_a = cut.t_ns[k];
      gap_b = cut.t_ns[k + 1];
    }
  }
  ASSERT_GT(gap_b, gap_a);
  for (int64_t s : robot_t_) {
    const int64_t lo = s - 300'000'000;
    if (lo < cut.t_ns.front() || s > cut.t_ns.back()) continue;
    if (gap_a < s && gap_b > lo) continue;
    ++expected;
  }
  EXPECT_EQ(r.compared, expected);
  EXPECT_LT(r.compared, static_cast<int64_t>(ComparedTimes(o).size()) - 300);
}

TEST_F(FidelityTest, SampleErrorsAgreeWithTheReport) {
  const FidelityOptions o;
  const FidelityReport r = CompareJointSeries(db_, performer_, Delayed(0.03), mocap_, o);
  for (double lag : {0.0, r.at_best.lag}) {
    const SampleErrors e = SampleErrorsAtLag(performer_, Delayed(0.03), mocap_, o, lag);
    ASSERT_EQ(static_cast<int64_t>(e.rms.size()), r.compared);
    double sum = 0;
    for (double v : e.rms) sum += v * v;
    EXPECT_NEAR(std::sqrt(sum / e.rms.size()), lag == 0.0 ? r.at_zero.overall.rms : r.at_best.overall.rms, 1e-12);
  }
}

TEST_F(FidelityTest, SeriesThatDoNotOverlapAreAnErrorNamingBoth) {
  const JointSeries later = Sample(Times(30.0, 40.0, 420.0), [&](double t) { return motion_.At(t); });
  try {
    CompareJointSeries(db_, performer_, later, mocap_);
    FAIL() << "no error";
  } catch (const FidelityError& e) {
    EXPECT_NE(std::string(e.what()).find("no robot sample to compare"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("30.000"), std::string::npos) << e.what();
  }
}

TEST_F(FidelityTest, BadOptionsAndJointsAreErrorsNamingTheField) {
  FidelityOptions o;
  o.lag_step = 0;
  EXPECT_THROW(o.Validate(), FidelityError);
  o = {};
  o.max_gap = -1;
  try {
    o.Validate();
    FAIL() << "no error";
  } catch (const FidelityError& e) {
    EXPECT_NE(std::string(e.what()).find("max_gap"), std::string::npos);
  }
  EXPECT_THROW(CompareJointSeries(db_, performer_, Delayed(0), {40}), FidelityError);
  EXPECT_THROW(CompareJointSeries(db_, performer_, Delayed(0), {}), FidelityError);
}

TEST(JointSeriesBuilderTest, SortsAndDropsRepeatedTimesAndNonFiniteAngles) {
  JointSeriesBuilder b(2);
  const double a[] = {1, 2}, c[] = {3, 4}, bad[] = {5, NAN}, dup[] = {7, 8};
  b.Add(20, c);
  b.Add(10, a);
  b.Add(15, bad);
  b.Add(20, dup);
  const JointSeries s = b.Build();
  ASSERT_EQ(s.size(), 2);
  EXPECT_EQ(s.t_ns[0], 10);
  EXPECT_EQ(s.t_ns[1], 20);
  EXPECT_EQ(s.q(0, 1), 3);  // the first sample added at t = 20 is kept
  EXPECT_EQ(b.non_finite(), 1);
  EXPECT_EQ(b.duplicates(), 1);
  EXPECT_EQ(b.added(), 4);
  EXPECT_THROW(JointSeriesBuilder(0), FidelityError);
}

}  // namespace
}  // namespace mimic
