#include "core/timing/burst_occlusion.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/timing/random.h"

namespace mimic {
namespace {

constexpr int kMarkers = 64;
constexpr std::int64_t kFrames = 20000;
// With these sizes a test sees ~10^4-10^5 bursts; each tolerance is about five standard errors of
// its estimate at the configurations tested (the fraction's spread over 40 seeds was at most
// 0.0017, for f = 0.2 with 12-frame bursts).
constexpr double kFractionTol = 0.009;     // absolute, fraction of samples
constexpr double kStartFractionTol = 0.014;  // absolute, 25600 independent frame-0 states
constexpr double kMeanBurstRelTol = 0.04;  // relative, mean burst length
constexpr double kProbabilityTol = 0.015;  // absolute, conditional probabilities
constexpr double kGeometricMeanRelTol = 0.01;  // relative, 2e5 draws (4.5 standard errors at 30)

/// Occlusion pattern of every marker over kFrames frames, queried in order.
std::vector<std::vector<bool>> Pattern(const OcclusionConfig& config) {
  BurstOcclusion occlusion(kMarkers, config);
  std::vector<std::vector<bool>> out(kMarkers, std::vector<bool>(kFrames));
  for (std::int64_t k = 0; k < kFrames; ++k) {
    for (int m = 0; m < kMarkers; ++m) out[m][k] = occlusion.Occluded(m, k);
  }
  return out;
}

double Fraction(const std::vector<std::vector<bool>>& pattern) {
  double occluded = 0.0;
  for (const auto& marker : pattern) {
    for (bool o : marker) occluded += o;
  }
  return occluded / (static_cast<double>(kMarkers) * kFrames);
}

/// Lengths of the bursts that neither start at frame 0 nor reach the last frame.
std::vector<std::int64_t> InteriorBursts(const std::vector<std::vector<bool>>& pattern) {
  std::vector<std::int64_t> bursts;
  for (const auto& marker : pattern) {
    std::int64_t start = -1;
    for (std::int64_t k = 0; k < kFrames; ++k) {
      if (marker[k] && (k == 0 || !marker[k - 1])) start = k;
      if (marker[k] && (k + 1 == kFrames || !marker[k + 1])) {
        if (start > 0 && k + 1 < kFrames) bursts.push_back(k - start + 1);
      }
    }
  }
  return bursts;
}

double Mean(const std::vector<std::int64_t>& v) {
  double sum = 0.0;
  for (auto x : v) sum += static_cast<double>(x);
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

TEST(BurstOcclusion, NoFractionNoOcclusion) {
  BurstOcclusion occlusion(3, OcclusionConfig{.fraction = 0.0, .mean_burst = 4.0});
  for (std::int64_t k = 0; k < 10000; ++k) {
    for (int m = 0; m < 3; ++m) ASSERT_FALSE(occlusion.Occluded(m, k));
  }
}

TEST(BurstOcclusion, FractionOfMissingSamplesIsTheConfiguredOne) {
  for (const OcclusionConfig& config :
       {OcclusionConfig{.fraction = 0.05, .mean_burst = 1.0, .seed = 3},
        OcclusionConfig{.fraction = 0.10, .mean_burst = 5.0, .seed = 4},
        OcclusionConfig{.fraction = 0.20, .mean_burst = 12.0, .seed = 5},
        OcclusionConfig{.fraction = 0.10, .mean_burst = 6.0, .distribution = BurstLength::kConstant,
                        .seed = 6},
        OcclusionConfig{.fraction = 0.30, .mean_burst = 3.0, .distribution = BurstLength::kConstant,
                        .seed = 7}}) {
    SCOPED_TRACE(std::string(BurstLengthName(config.distribution)) + " f=" +
                 std::to_string(config.fraction) + " L=" + std::to_string(config.mean_burst));
    EXPECT_NEAR(Fraction(Pattern(config)), config.fraction, kFractionTol);
  }
}

TEST(BurstOcclusion, FrameZeroStartsInTheStationaryState) {
  // the fraction holds from the first frame on (no warm-up), here over many seeds
  const double f = 0.25;
  int occluded_at_zero = 0;
  constexpr int kSeeds = 400;
  for (int seed = 0; seed < kSeeds; ++seed) {
    BurstOcclusion occlusion(kMarkers, {.fraction = f, .mean_burst = 8.0,
                                        .distribution = BurstLength::kConstant,
                                        .seed = static_cast<std::uint64_t>(seed)});
    for (int m = 0; m < kMarkers; ++m) occluded_at_zero += occlusion.Occluded(m, 0);
  }
  EXPECT_NEAR(occluded_at_zero / static_cast<double>(kSeeds * kMarkers), f, kStartFractionTol);
}

TEST(BurstOcclusion, GeometricBurstsHaveTheConfiguredMeanAndShape) {
  const double mean = 5.0;
  const auto pattern = Pattern({.fraction = 0.1, .mean_burst = mean, .seed = 11});
  const std::vector<std::int64_t> bursts = InteriorBursts(pattern);
  ASSERT_GT(bursts.size(), 10000u);
  EXPECT_NEAR(Mean(bursts) / mean, 1.0, kMeanBurstRelTol);
  // geometric: P(length 1) = 1 / mean, P(length 2) = (1 - 1/mean) / mean
  double ones = 0.0, twos = 0.0;
  for (auto b : bursts) {
    ones += b == 1;
    twos += b == 2;
  }
  EXPECT_NEAR(ones / bursts.size(), 1.0 / mean, kProbabilityTol);
  EXPECT_NEAR(twos / bursts.size(), (1.0 - 1.0 / mean) / mean, kProbabilityTol);
}

TEST(BurstOcclusion, ConstantBurstsAllHaveTheConfiguredLength) {
  const auto pattern = Pattern(
      {.fraction = 0.15, .mean_burst = 7.0, .distribution = BurstLength::kConstant, .seed = 12});
  const std::vector<std::int64_t> bursts = InteriorBursts(pattern);
  ASSERT_GT(bursts.size(), 1000u);
  for (auto b : bursts) ASSERT_EQ(b, 7);
}

TEST(BurstOcclusion, DropOutsComeInBurstsNotAlone) {
  // P(occluded at k+1 | occluded at k) is 1 - 1/mean for geometric bursts, far above the
  // fraction itself (what independent drop-outs would give)
  const double mean = 10.0, f = 0.1;
  const auto pattern = Pattern({.fraction = f, .mean_burst = mean, .seed = 13});
  double both = 0.0, first = 0.0;
  for (const auto& marker : pattern) {
    for (std::int64_t k = 0; k + 1 < kFrames; ++k) {
      first += marker[k];
      both += marker[k] && marker[k + 1];
    }
  }
  const double stay = both / first;
  EXPECT_NEAR(stay, 1.0 - 1.0 / mean, kProbabilityTol);
  EXPECT_GT(stay, 5.0 * f);
}

TEST(BurstOcclusion, AnswersDoNotDependOnQueryOrder) {
  const OcclusionConfig config{.fraction = 0.2, .mean_burst = 4.0, .seed = 21};
  BurstOcclusion sequential(4, config);
  std::vector<std::vector<bool>> expected(4, std::vector<bool>(2000));
  for (std::int64_t k = 0; k < 2000; ++k) {
    for (int m = 0; m < 4; ++m) expected[m][k] = sequential.Occluded(m, k);
  }
  BurstOcclusion jumping(4, config);
  std::mt19937_64 rng(5);
  for (int q = 0; q < 3000; ++q) {
    const int m = static_cast<int>(rng() % 4);
    const std::int64_t k = static_cast<std::int64_t>(rng() % 2000);
    ASSERT_EQ(jumping.Occluded(m, k), expected[m][k]) << "marker " << m << " frame " << k;
  }
}

TEST(BurstOcclusion, SameSeedSamePatternOtherSeedAnother) {
  const OcclusionConfig a{.fraction = 0.1, .mean_burst = 5.0, .seed = 99};
  OcclusionConfig b = a;
  b.seed = 100;
  EXPECT_EQ(Pattern(a), Pattern(a));
  EXPECT_NE(Pattern(a), Pattern(b));
}

TEST(BurstOcclusion, GoldenPatternForAFixedSeed) {
  // the first frames of marker 0 for seed 2024: fixed by mt19937_64 (specified by the standard)
  // and mimic's own geometric sampling, so every run and build gives this pattern
  BurstOcclusion occlusion(1, {.fraction = 0.3, .mean_burst = 3.0, .seed = 2024});
  std::string got;
  for (std::int64_t k = 0; k < 64; ++k) got += occlusion.Occluded(0, k) ? '#' : '.';
  EXPECT_EQ(got, "...#..#.#...##...........#..##...........###...###...#.#..###..#");
}

TEST(BurstOcclusion, RefusesImpossibleConfigurations) {
  const auto error = [](const OcclusionConfig& config) -> std::string {
    try {
      BurstOcclusion occlusion(2, config);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  // bursts of 1 frame with 60 % missing would need visible runs shorter than a frame
  EXPECT_NE(error({.fraction = 0.6, .mean_burst = 1.0}).find("fraction must be in [0, 0.5]"),
            std::string::npos);
  EXPECT_EQ(error({.fraction = 0.5, .mean_burst = 1.0}), "");
  EXPECT_NE(error({.fraction = 1.0, .mean_burst = 100.0}).find("fraction"), std::string::npos);
  EXPECT_NE(error({.fraction = -0.1}).find("fraction"), std::string::npos);
  EXPECT_NE(error({.fraction = 0.1, .mean_burst = 0.5}).find("mean_burst must be >= 1"),
            std::string::npos);
  EXPECT_NE(error({.fraction = 0.1, .mean_burst = 2.5, .distribution = BurstLength::kConstant})
                .find("whole number"),
            std::string::npos);
}

TEST(RandomHelpers, StreamSeedsAreDistinctAndFixed) {
  EXPECT_NE(StreamSeed(1, 2, 3), StreamSeed(1, 2, 4));
  EXPECT_NE(StreamSeed(1, 2, 3), StreamSeed(1, 3, 3));
  EXPECT_NE(StreamSeed(1, 2, 3), StreamSeed(2, 2, 3));
  // SplitMix64 of 0 is a published constant
  EXPECT_EQ(SplitMix64(0), 0xE220A8397B1DCDAFull);
}

TEST(RandomHelpers, GeometricHasItsMean) {
  std::mt19937_64 rng(77);
  constexpr int kDraws = 200000;
  for (double mean : {1.0, 1.5, 4.0, 30.0}) {
    double sum = 0.0;
    std::int64_t smallest = 1 << 30;
    for (int i = 0; i < kDraws; ++i) {
      const std::int64_t n = Geometric(rng, mean);
      sum += static_cast<double>(n);
      smallest = std::min(smallest, n);
    }
    EXPECT_EQ(smallest, 1);
    EXPECT_NEAR(sum / kDraws / mean, 1.0, kGeometricMeanRelTol) << mean;
  }
}

}  // namespace
}  // namespace mimic
