// The bounded FIFO hand-over: order, overflow counting, concurrent producer and consumer.
#include "nodes/handover_queue.h"

#include <array>
#include <atomic>
#include <thread>

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

TEST(HandoverQueue, FifoOrderAndOverflowCounted) {
  HandoverQueue<int, 4> q;
  EXPECT_EQ(q.Front(), nullptr);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.Push(i));
  EXPECT_FALSE(q.Push(99));  // full: refused, counted, nothing overwritten
  EXPECT_EQ(q.overflows(), 1u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_NE(q.Front(), nullptr);
    EXPECT_EQ(*q.Front(), i);
    q.Pop();
  }
  EXPECT_EQ(q.Front(), nullptr);
  EXPECT_TRUE(q.Push(5));  // wraps around
  ASSERT_NE(q.Front(), nullptr);
  EXPECT_EQ(*q.Front(), 5);
}

struct Item {
  std::array<uint64_t, 16> v{};
};

TEST(HandoverQueue, TwoProducersOneConsumerLoseNothingThatWasAccepted) {
  HandoverQueue<Item, 64> q;
  constexpr uint64_t kPerProducer = 100000;
  std::atomic<uint64_t> accepted{0};
  auto produce = [&](uint64_t base) {
    Item item;
    for (uint64_t i = 0; i < kPerProducer; ++i) {
      item.v.fill(base + i);
      if (q.Push(item)) accepted.fetch_add(1);
    }
  };
  std::thread a(produce, 0), b(produce, 1'000'000);
  std::atomic<bool> producers_done{false};
  std::thread joiner([&] {
    a.join();
    b.join();
    producers_done = true;
  });
  uint64_t popped = 0, last_a = 0, last_b = 0;
  bool torn = false, reordered = false, first_a = true, first_b = true;
  while (true) {
    const bool finished = producers_done.load();
    if (const Item* it = q.Front()) {
      for (uint64_t x : it->v) torn = torn || x != it->v[0];
      const uint64_t x = it->v[0];
      if (x >= 1'000'000) {
        reordered = reordered || (!first_b && x <= last_b);
        last_b = x;
        first_b = false;
      } else {
        reordered = reordered || (!first_a && x <= last_a);
        last_a = x;
        first_a = false;
      }
      q.Pop();
      ++popped;
    } else if (finished) {
      break;
    }
  }
  joiner.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(reordered);  // each producer's items come out in its order
  EXPECT_EQ(popped, accepted.load());
  EXPECT_EQ(popped + q.overflows(), 2 * kPerProducer);
}

}  // namespace
}  // namespace mimic::nodes
