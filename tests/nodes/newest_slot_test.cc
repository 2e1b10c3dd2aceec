// The newest-wins hand-over: what the reader sees, what is counted as dropped, no torn values.
#include "nodes/newest_slot.h"

#include <array>
#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "nodes/clock.h"

namespace mimic::nodes {
namespace {

TEST(NewestSlot, ReaderSeesOnlyTheNewestAndCountsOverwrites) {
  NewestSlot<int> slot;
  EXPECT_EQ(slot.TakeNewest(), nullptr);
  slot.Put(1);
  slot.Put(2);
  slot.Put(3);
  const int* v = slot.TakeNewest();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 3);
  EXPECT_EQ(slot.TakeNewest(), nullptr);  // nothing new since
  EXPECT_EQ(slot.puts(), 3u);
  EXPECT_EQ(slot.overwritten(), 2u);
  slot.Put(4);
  v = slot.TakeNewest();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 4);
  EXPECT_EQ(slot.overwritten(), 2u);
}

TEST(NewestSlot, TakenValueStaysValidWhileTheWriterGoesOn) {
  NewestSlot<int> slot;
  slot.Put(10);
  const int* v = slot.TakeNewest();
  ASSERT_NE(v, nullptr);
  for (int i = 0; i < 10; ++i) slot.Put(100 + i);  // the writer cycles the other two buffers
  EXPECT_EQ(*v, 10);
  v = slot.TakeNewest();
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 109);
}

TEST(NewestSlot, WaitReturnsWhenPutAndTimesOutOtherwise) {
  NewestSlot<int> slot;
  EXPECT_FALSE(slot.WaitUntil(MonotonicNs() + 1'000'000));  // nothing put: times out
  slot.Put(7);
  EXPECT_TRUE(slot.WaitUntil(MonotonicNs() + 10 * kNsPerSecond));
  ASSERT_NE(slot.TakeNewest(), nullptr);
}

// A value whose elements all equal its sequence number: a torn copy would mix two of them.
struct Sample {
  std::array<uint64_t, 64> v{};
};

TEST(NewestSlot, ConcurrentWriterAndReaderNeverTearAndNeverGoBack) {
  NewestSlot<Sample> slot;
  constexpr uint64_t kCount = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    Sample s;
    for (uint64_t i = 1; i <= kCount; ++i) {
      s.v.fill(i);
      slot.Put(s);
    }
    done = true;
  });
  uint64_t last = 0, taken = 0;
  bool torn = false, backwards = false;
  while (true) {
    const bool finished = done.load();
    if (const Sample* s = slot.TakeNewest()) {
      ++taken;
      for (uint64_t x : s->v) torn = torn || x != s->v[0];
      backwards = backwards || s->v[0] <= last;
      last = s->v[0];
    } else if (finished) {
      break;
    }
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(last, kCount);  // the newest value is never lost
  EXPECT_EQ(slot.puts(), kCount);
  EXPECT_EQ(slot.overwritten() + taken, kCount);
}

}  // namespace
}  // namespace mimic::nodes
