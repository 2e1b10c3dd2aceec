#include "core/timing/percentile.h"

#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

namespace mimic {
namespace {

TEST(Percentile, NearestRankIsAlwaysOneOfTheValues) {
  std::vector<int> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);  // 1..100, reversed
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 50), 50);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 99), 99);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 99.5), 100);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 100), 100);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 0), 1);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 1), 1);
  EXPECT_EQ(PercentileInPlace(v.begin(), v.end(), 1.5), 2);
}

TEST(Percentile, SmallRangesClampedPAndEmpty) {
  std::vector<double> one{3.5};
  EXPECT_EQ(PercentileInPlace(one.begin(), one.end(), 50), 3.5);
  EXPECT_EQ(PercentileInPlace(one.begin(), one.end(), 99), 3.5);
  std::vector<double> two{2.0, 1.0};
  EXPECT_EQ(PercentileInPlace(two.begin(), two.end(), 50), 1.0);  // rank ceil(1) = 1: the smaller
  EXPECT_EQ(PercentileInPlace(two.begin(), two.end(), 51), 2.0);
  EXPECT_EQ(PercentileInPlace(two.begin(), two.end(), -5), 1.0);
  EXPECT_EQ(PercentileInPlace(two.begin(), two.end(), 250), 2.0);
  std::vector<int64_t> none;
  EXPECT_EQ(PercentileInPlace(none.begin(), none.end(), 50, int64_t{-1}), -1);
}

TEST(Percentile, ASubrangeOnlyIsReordered) {
  std::vector<int> v{9, 8, 7, 1, 2, 3};
  EXPECT_EQ(PercentileInPlace(v.begin(), v.begin() + 3, 100), 9);
  EXPECT_EQ(v[3], 1);
  EXPECT_EQ(v[4], 2);
  EXPECT_EQ(v[5], 3);
}

}  // namespace
}  // namespace mimic
