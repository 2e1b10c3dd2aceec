// The per-frame path of the OPTOTRAK emulation allocates nothing (STYLE habit 4): this executable
// counts allocations at the malloc level while Sample runs (tests/allocation_counter.h: operator new
// and malloc, which Eigen uses, alike).

#include <cstdint>

#include <gtest/gtest.h>

#include "core/timing/optotrak_sampler.h"
#include "tests/allocation_counter.h"

namespace mimic {
namespace {

MarkerTrial Trial(int num_markers, int num_frames) {
  MarkerTrial trial;
  trial.source = "alloc.c3d";
  trial.rate_hz = 120.0;
  for (int m = 0; m < num_markers; ++m) trial.labels.push_back(std::string(1, 'A' + m % 26));
  for (int j = 0; j < num_frames; ++j) {
    Eigen::Matrix3Xd f(3, num_markers);
    for (int m = 0; m < num_markers; ++m) f.col(m) = Eigen::Vector3d(m, 0.01 * j, 1.0);
    if (j % 17 == 0) f.col(j % num_markers).setConstant(kMissing);  // some recorded gaps
    trial.frames.push_back(f);
  }
  return trial;
}

TEST(OptotrakSamplerAllocations, SampleAllocatesNothing) {
  if (!alloc_counter::kCountingAllocations) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const MarkerTrial trial = Trial(46, 600);
  OptotrakSamplerConfig config;
  config.noise_sigma = 0.001;
  config.occlusion = {.fraction = 0.1, .mean_burst = 6.0};
  config.loop = true;
  OptotrakSampler sampler(trial, config);
  OptotrakFrame frame = sampler.MakeFrame();
  sampler.Sample(0, frame);  // warm up

  alloc_counter::StartCounting();
  int visible = 0;
  // sequential frames, past the end (looping), and a jump back (occlusion streams replay)
  for (std::int64_t k = 1; k < 3 * sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    visible += frame.num_visible;
  }
  sampler.Sample(5, frame);
  const alloc_counter::Count c = alloc_counter::StopCounting();
  EXPECT_EQ(c.news, 0);
  EXPECT_EQ(c.mallocs, 0);
  EXPECT_GT(visible, 0);
}

}  // namespace
}  // namespace mimic
