// The per-frame path of the OPTOTRAK emulation allocates nothing (STYLE habit 4): this executable
// replaces the global operator new to count allocations while Sample runs.

#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "core/timing/optotrak_sampler.h"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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
  const MarkerTrial trial = Trial(46, 600);
  OptotrakSamplerConfig config;
  config.noise_sigma = 0.001;
  config.occlusion = {.fraction = 0.1, .mean_burst = 6.0};
  config.loop = true;
  OptotrakSampler sampler(trial, config);
  OptotrakFrame frame = sampler.MakeFrame();
  sampler.Sample(0, frame);  // warm up

  g_allocations = 0;
  g_counting = true;
  int visible = 0;
  // sequential frames, past the end (looping), and a jump back (occlusion streams replay)
  for (std::int64_t k = 1; k < 3 * sampler.num_frames(); ++k) {
    sampler.Sample(k, frame);
    visible += frame.num_visible;
  }
  sampler.Sample(5, frame);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(visible, 0);

  // the counter does count: a vector allocation is seen
  g_allocations = 0;
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(10);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);
}

}  // namespace
}  // namespace mimic
