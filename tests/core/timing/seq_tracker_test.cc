// SeqTracker (core/timing/seq_tracker.h): a jump beyond max_gap is a restart, not losses; Reset
// starts a new writer's numbers without a gap or a restart. (Gaps, reordering, duplicates and
// restarts going back: tests/tools/dashboard_model_test.cc.)
#include "core/timing/seq_tracker.h"

#include <gtest/gtest.h>

namespace mimic {
namespace {

TEST(SeqTracker, AJumpBeyondTheLargestPlausibleGapIsARestart) {
  SeqTracker t;
  EXPECT_EQ(t.Observe(0, 100), SeqTracker::Event::kFirst);
  EXPECT_EQ(t.Observe(1, 100), SeqTracker::Event::kInOrder);
  EXPECT_EQ(t.Observe(102, 100), SeqTracker::Event::kGap);  // 100 lost: plausible
  EXPECT_EQ(t.dropped(), 100u);
  EXPECT_EQ(t.Observe(1'000'000'000, 100), SeqTracker::Event::kRestart);
  EXPECT_EQ(t.dropped(), 100u);
  EXPECT_EQ(t.restarts(), 1u);
  EXPECT_EQ(t.highest(), 1'000'000'000u);
  EXPECT_EQ(t.Observe(1'000'000'001, 100), SeqTracker::Event::kInOrder);
  // without a bound every gap counts
  EXPECT_EQ(t.Observe(2'000'000'001), SeqTracker::Event::kGap);
  EXPECT_EQ(t.dropped(), 100u + 999'999'999u);
}

TEST(SeqTracker, ResetStartsANewStreamAndKeepsTheCounts) {
  SeqTracker t;
  t.Observe(5);
  t.Observe(8);
  EXPECT_EQ(t.dropped(), 2u);
  t.Reset();
  EXPECT_EQ(t.Observe(3), SeqTracker::Event::kFirst);  // not a restart: another writer
  EXPECT_EQ(t.Observe(4), SeqTracker::Event::kInOrder);
  EXPECT_EQ(t.dropped(), 2u);
  EXPECT_EQ(t.restarts(), 0u);
}

}  // namespace
}  // namespace mimic
