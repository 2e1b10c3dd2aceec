#include "core/timing/optotrak_sampler.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace mimic {
namespace {

constexpr double kExactTol = 1e-9;        // m, cubic resampling of a cubic (values ~1 m)
constexpr double kRecordedRate = 120.0;   // Hz, like the CMU and HDM05 trials
constexpr double kNoiseSigma = 0.003;     // m
constexpr double kNoiseStdRelTol = 0.01;  // relative; the estimate's spread is ~0.2 % here
constexpr double kFractionTol = 0.01;     // absolute, occlusion fraction through the sampler

/// x, y, z of a marker as polynomials in time: coeffs(a, d) is the t^d coefficient of axis a.
struct Trajectory {
  Eigen::Matrix<double, 3, Eigen::Dynamic> coeffs;
  Eigen::Vector3d At(double t) const {
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int d = static_cast<int>(coeffs.cols()) - 1; d >= 0; --d) p = p * t + coeffs.col(d);
    return p;
  }
};

/// Random polynomial trajectories of `degree`, moving about a metre over the trial.
std::vector<Trajectory> RandomTrajectories(int num_markers, int degree, double duration,
                                           unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Trajectory> out(num_markers);
  for (Trajectory& tr : out) {
    tr.coeffs.resize(3, degree + 1);
    for (int d = 0; d <= degree; ++d) {
      for (int a = 0; a < 3; ++a) tr.coeffs(a, d) = u(rng) / std::pow(duration, d);
    }
  }
  return out;
}

/// "M0", "M1", ... (appended: GCC 12 warns falsely on "M" + std::to_string(m), PR 105651).
std::string Label(char prefix, int m) {
  std::string label(1, prefix);
  label += std::to_string(m);
  return label;
}

MarkerTrial Record(const std::vector<Trajectory>& trajectories, int num_frames,
                   double rate = kRecordedRate) {
  MarkerTrial trial;
  trial.source = "polynomial.c3d";
  trial.rate_hz = rate;
  const int n = static_cast<int>(trajectories.size());
  for (int m = 0; m < n; ++m) trial.labels.push_back(Label('M', m));
  trial.frames.resize(num_frames);
  for (int j = 0; j < num_frames; ++j) {
    trial.frames[j].resize(3, n);
    for (int m = 0; m < n; ++m) trial.frames[j].col(m) = trajectories[m].At(j / rate);
  }
  return trial;
}

MarkerTrial StillTrial(int num_markers, int num_frames) {
  MarkerTrial trial;
  trial.source = "still.c3d";
  trial.rate_hz = kRecordedRate;
  for (int m = 0; m < num_markers; ++m) trial.labels.push_back(Label('S', m));
  trial.frames.assign(num_frames, Eigen::Matrix3Xd::Zero(3, num_markers));
  for (auto& f : trial.frames) {
    for (int m = 0; m < num_markers; ++m) f.col(m) = Eigen::Vector3d(m, 0.5 * m, 1.0);
  }
  return trial;
}

/// Bitwise-equal positions, NaN equal to NaN.
bool SamePositions(const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) {
  if (a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const double x = a.data()[i], y = b.data()[i];
    if (!(x == y || (std::isnan(x) && std::isnan(y)))) return false;
  }
  return true;
}

std::string ErrorOf(const MarkerTrial& trial, const OptotrakSamplerConfig& config) {
  try {
    OptotrakSampler sampler(trial, config);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(OptotrakSampler, CubicResamplingIsExactForPolynomialsUpToDegreeThree) {
  constexpr int kFrames = 240;
  for (int degree = 0; degree <= 3; ++degree) {
    SCOPED_TRACE("degree " + std::to_string(degree));
    const auto trajectories = RandomTrajectories(6, degree, kFrames / kRecordedRate, 10 + degree);
    const MarkerTrial trial = Record(trajectories, kFrames);
    // 6 markers on a Certus: 575 Hz, ~5 output frames per recorded frame, every strobe staggered
    OptotrakSamplerConfig config;
    config.start_time = 0.0;
    OptotrakSampler sampler(trial, config);
    ASSERT_NEAR(sampler.timing().frame_rate, 4600.0 / 8.0, 1e-9);
    OptotrakFrame frame = sampler.MakeFrame();
    double worst = 0.0;
    for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
      sampler.Sample(k, frame);
      ASSERT_EQ(frame.num_visible, 6);
      for (int i = 0; i < 6; ++i) {
        const double t = sampler.FrameStart(k) + sampler.strobe_offsets()[i];
        worst = std::max(worst, (frame.positions.col(i) - trajectories[i].At(t)).norm());
      }
    }
    EXPECT_LT(worst, kExactTol);
  }
}

TEST(OptotrakSampler, ADegreeFourPolynomialShowsTheLagrangeCubicsError) {
  // x = s u^4 in recorded-frame units u: the cubic through nodes first .. first + 3 misses it by
  // exactly s (u - first)(u - first - 1)(u - first - 2)(u - first - 3), which shows both that
  // the interpolation is cubic (not of higher order) and which four samples it uses
  constexpr int kFrames = 30;
  constexpr double kScale = 1e-6;  // m
  MarkerTrial trial;
  trial.source = "quartic.c3d";
  trial.rate_hz = kRecordedRate;
  trial.labels = {"Q"};
  for (int j = 0; j < kFrames; ++j) {
    trial.frames.push_back(Eigen::Matrix3Xd::Zero(3, 1));
    trial.frames.back()(0, 0) = kScale * std::pow(j, 4);
  }
  OptotrakSampler sampler(trial, {});
  double largest_error = 0.0;
  for (double u = 0.0; u <= kFrames - 1; u += 0.125) {
    const int first = std::clamp(static_cast<int>(std::floor(u)) - 1, 0, kFrames - 4);
    const double x = u - first;
    const double expected_error = kScale * x * (x - 1) * (x - 2) * (x - 3);
    const double got = sampler.Interpolate(0, u / kRecordedRate).x();
    EXPECT_NEAR(kScale * std::pow(u, 4) - got, expected_error, kExactTol) << "u " << u;
    largest_error = std::max(largest_error, std::abs(expected_error));
  }
  EXPECT_GT(largest_error, 100 * kExactTol);  // the error is really there
}

TEST(OptotrakSampler, InstantsOnRecordedFramesReturnTheRecordedSamples) {
  const MarkerTrial trial = Record(RandomTrajectories(1, 3, 1.0, 4), 100);
  // 1 marker, frames every 2 recorded frames: every instant is a recorded one
  OptotrakSampler sampler(trial, {.frame_rate = kRecordedRate / 2});
  OptotrakFrame frame = sampler.MakeFrame();
  EXPECT_EQ(sampler.num_frames(), 50);
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    EXPECT_EQ(frame.positions.col(0), trial.frames[2 * k].col(0)) << k;
  }
}

TEST(OptotrakSampler, AGapStaysAGap) {
  constexpr int kFrames = 100;
  constexpr int kGapFrame = 50;
  constexpr int kGapMarker = 2;
  MarkerTrial trial = Record(RandomTrajectories(4, 3, kFrames / kRecordedRate, 5), kFrames);
  trial.frames[kGapFrame].col(kGapMarker).setConstant(kMissing);
  OptotrakSampler sampler(trial, {});
  OptotrakFrame frame = sampler.MakeFrame();
  int missing = 0;
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    for (int i = 0; i < 4; ++i) {
      const double u = (sampler.FrameStart(k) + sampler.strobe_offsets()[i]) * kRecordedRate;
      // the cubic for u uses recorded frames floor(u) - 1 .. floor(u) + 2
      const bool on_frame = std::abs(u - std::round(u)) < 1e-9;
      const bool needs_gap = on_frame ? std::round(u) == kGapFrame
                                      : std::abs(u - kGapFrame) < 2.0;
      const bool expect_missing = i == kGapMarker && needs_gap;
      EXPECT_EQ(!frame.positions.col(i).allFinite(), expect_missing) << "frame " << k << " u " << u;
      missing += !frame.positions.col(i).allFinite();
    }
    EXPECT_EQ(frame.num_visible, 4 - (!frame.positions.col(kGapMarker).allFinite()));
  }
  EXPECT_GT(missing, 0);
  // a gap one sample long removes the output for the 4 recorded periods around it, no more
  EXPECT_NEAR(missing, 4.0 * sampler.timing().frame_rate / kRecordedRate, 2.0);
}

TEST(OptotrakSampler, FramesFitTheTrialAndLoopingRepeatsThem) {
  constexpr int kFrames = 120;
  const MarkerTrial trial = Record(RandomTrajectories(32, 3, 1.0, 6), kFrames);
  OptotrakSamplerConfig config;
  config.start_time = 0.1;
  OptotrakSampler sampler(trial, config);
  const double end = (kFrames - 1) / kRecordedRate;
  const double last_strobe = sampler.strobe_offsets()[31];
  const std::int64_t n = sampler.num_frames();
  EXPECT_LE(sampler.FrameStart(n - 1) + last_strobe, end + 1e-12);
  EXPECT_GT(sampler.FrameStart(n) + last_strobe, end);
  OptotrakFrame frame = sampler.MakeFrame();
  sampler.Sample(n, frame);  // past the end without looping: all missing
  EXPECT_EQ(frame.num_visible, 0);
  EXPECT_FALSE(frame.positions.allFinite());

  config.loop = true;
  OptotrakSampler looping(trial, config);
  OptotrakFrame first = looping.MakeFrame();
  for (std::int64_t k : {std::int64_t{0}, std::int64_t{7}, n - 1}) {
    looping.Sample(k, first);
    looping.Sample(k + 3 * n, frame);
    EXPECT_EQ(frame.index, k + 3 * n);
    EXPECT_EQ(frame.time, first.time);
    EXPECT_TRUE(SamePositions(frame.positions, first.positions)) << k;
  }
}

TEST(OptotrakSampler, ColumnsChooseTheReplayedMarkersInStrobeOrder) {
  const MarkerTrial trial = Record(RandomTrajectories(5, 1, 1.0, 7), 50);
  OptotrakSamplerConfig config;
  config.columns = {4, 0, 2};
  OptotrakSampler sampler(trial, config);
  EXPECT_EQ(sampler.num_markers(), 3);
  EXPECT_EQ(sampler.labels(), (std::vector<std::string>{"M4", "M0", "M2"}));
  EXPECT_NEAR(sampler.timing().frame_rate, 4600.0 / 5.0, 1e-9);
  EXPECT_NEAR(sampler.strobe_offsets()[2], 2.0 / 4600.0, 1e-15);
}

TEST(OptotrakSampler, NoiseHasTheConfiguredStatistics) {
  constexpr int kMarkers = 20;
  const MarkerTrial trial = StillTrial(kMarkers, 2400);
  OptotrakSamplerConfig config;
  config.noise_sigma = kNoiseSigma;
  config.seed = 42;
  OptotrakSampler sampler(trial, config);
  OptotrakFrame frame = sampler.MakeFrame();
  double sum = 0.0, sum_sq = 0.0, sum_xy = 0.0;
  std::int64_t count = 0;
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    for (int i = 0; i < kMarkers; ++i) {
      const Eigen::Vector3d e = frame.positions.col(i) - trial.frames[0].col(i);
      sum += e.sum();
      sum_sq += e.squaredNorm();
      sum_xy += e.x() * e.y();
      count += 3;
    }
  }
  ASSERT_GT(count, 200000);
  const double mean = sum / count;
  const double std = std::sqrt(sum_sq / count - mean * mean);
  // mean within 5 standard errors of 0, std within 1 % of sigma, axes uncorrelated
  EXPECT_LT(std::abs(mean), 5.0 * kNoiseSigma / std::sqrt(static_cast<double>(count)));
  EXPECT_NEAR(std / kNoiseSigma, 1.0, kNoiseStdRelTol);
  const double correlation = sum_xy / (count / 3.0) / (kNoiseSigma * kNoiseSigma);
  EXPECT_LT(std::abs(correlation), 5.0 / std::sqrt(count / 3.0));
}

TEST(OptotrakSampler, OcclusionsAddToRecordedGapsAtTheConfiguredFraction) {
  constexpr int kMarkers = 32;
  const MarkerTrial trial = StillTrial(kMarkers, 6000);
  OptotrakSamplerConfig config;
  config.occlusion = {.fraction = 0.15, .mean_burst = 8.0};
  config.seed = 8;
  OptotrakSampler sampler(trial, config);
  OptotrakFrame frame = sampler.MakeFrame();
  double missing = 0.0;
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    missing += kMarkers - frame.num_visible;
  }
  EXPECT_NEAR(missing / (kMarkers * static_cast<double>(sampler.num_frames())), 0.15, kFractionTol);
}

TEST(OptotrakSampler, SameSeedSameOutputWhateverTheOrderOfCalls) {
  const MarkerTrial trial = Record(RandomTrajectories(10, 3, 2.0, 9), 240);
  OptotrakSamplerConfig config;
  config.noise_sigma = 0.001;
  config.occlusion = {.fraction = 0.1, .mean_burst = 4.0};
  config.seed = 1234;
  OptotrakSampler a(trial, config), b(trial, config);
  OptotrakFrame fa = a.MakeFrame(), fb = b.MakeFrame();
  std::vector<Eigen::Matrix3Xd> sequential;
  for (std::int64_t k = 0; k < a.num_frames(); ++k) {
    a.Sample(k, fa);
    sequential.push_back(fa.positions);
  }
  // the second sampler answers frames in a scrambled order and agrees bit for bit
  std::mt19937_64 rng(3);
  for (int q = 0; q < 500; ++q) {
    const std::int64_t k = static_cast<std::int64_t>(rng() % a.num_frames());
    b.Sample(k, fb);
    ASSERT_TRUE(SamePositions(fb.positions, sequential[k])) << k;
  }
  // another seed, other noise
  config.seed = 1235;
  OptotrakSampler c(trial, config);
  OptotrakFrame fc = c.MakeFrame();
  c.Sample(10, fc);
  EXPECT_FALSE(SamePositions(fc.positions, sequential[10]));
}

TEST(OptotrakSampler, GoldenNoiseForAFixedSeed) {
  // frame 0's first noise value for seed 7: mt19937_64 (specified by the standard) and mimic's own
  // Box-Muller, so every run of every build gives it (to the last bits of libm's log and cos)
  const MarkerTrial trial = StillTrial(1, 10);
  OptotrakSampler sampler(trial, {.noise_sigma = 1.0, .seed = 7});
  OptotrakFrame frame = sampler.MakeFrame();
  sampler.Sample(0, frame);
  EXPECT_NEAR(frame.positions(0, 0) - trial.frames[0](0, 0), -0.38791183062819901, 1e-12);
}

TEST(OptotrakSampler, ResampleTrialMatchesSampleFrameByFrame) {
  MarkerTrial trial = Record(RandomTrajectories(8, 2, 1.5, 11), 180);
  trial.manufacturer = "Test Lab";
  trial.units_in_file = "mm";
  OptotrakSamplerConfig config;
  config.system = OptotrakSystem::k3020;
  config.frame_rate = 200.0;
  config.noise_sigma = 0.0005;
  config.seed = 5;
  const MarkerTrial resampled = ResampleTrial(trial, config);
  OptotrakSampler sampler(trial, config);
  EXPECT_EQ(resampled.rate_hz, 200.0);
  EXPECT_EQ(resampled.num_frames(), sampler.num_frames());
  EXPECT_EQ(resampled.labels, trial.labels);
  EXPECT_EQ(resampled.units_in_file, "mm");
  EXPECT_NE(resampled.manufacturer.find("OPTOTRAK emulation (3020) of Test Lab"),
            std::string::npos);
  OptotrakFrame frame = sampler.MakeFrame();
  for (std::int64_t k = 0; k < sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    ASSERT_TRUE(SamePositions(resampled.frames[k], frame.positions)) << k;
  }
}

TEST(OptotrakSampler, RefusesBadConfigurationsNamingTheField) {
  const MarkerTrial trial = Record(RandomTrajectories(4, 1, 1.0, 12), 30);
  EXPECT_NE(ErrorOf(trial, {.columns = {0, 7}})
                .find("columns[1] = 7 is not a column of polynomial.c3d"),
            std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.columns = {1, 1}}).find("columns[1]: column 1 listed twice"),
            std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.noise_sigma = -1.0}).find("noise_sigma must be >= 0 m"),
            std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.start_time = -0.5}).find("start_time must be >= 0 s"),
            std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.start_time = 10.0}).find("no OPTOTRAK frame fits"), std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.frame_rate = 1000.0}).find("frame_rate must be in (0, 766.666"),
            std::string::npos);
  EXPECT_NE(ErrorOf(trial, {.occlusion = {.fraction = 0.9}}).find("fraction must be in [0, 0.5]"),
            std::string::npos);
  MarkerTrial short_trial = trial;
  short_trial.frames.resize(3);
  EXPECT_NE(ErrorOf(short_trial, {}).find("at least 4 frames"), std::string::npos);
  MarkerTrial no_rate = trial;
  no_rate.rate_hz = 0.0;
  EXPECT_NE(ErrorOf(no_rate, {}).find("rate_hz must be positive"), std::string::npos);
}

}  // namespace
}  // namespace mimic
