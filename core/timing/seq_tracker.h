#pragma once
/// Sequence numbers of one stream (a topic's samples, one writer's commands): lost samples (gaps),
/// samples arriving after a later one (out of order), duplicates, and restarts of the publisher
/// (its numbers begin again). Defined once for mimic: the dashboard follows each topic with it, the
/// plant the joint commands of the writer it follows. Header-only, no allocation.

#include <cstdint>
#include <limits>

namespace mimic {

/// A sequence number lower than the highest seen is a restart when it is 0, when it is more than
/// kReorderWindow below, or when the writer was lost (WriterLost) since the last sample; otherwise it
/// is out of order (and no longer counted as lost). A number more than `max_gap` above the highest
/// (Observe's second argument) is a restart too, not a gap: a jump no real loss explains (numbers
/// from elsewhere, e.g. a writer starting at 10^9) leaves the lost count alone.
class SeqTracker {
 public:
  static constexpr uint64_t kReorderWindow = 64;
  enum class Event { kFirst, kInOrder, kGap, kOutOfOrder, kDuplicate, kRestart };

  Event Observe(uint64_t seq, uint64_t max_gap = std::numeric_limits<uint64_t>::max()) {
    if (!started_) {
      started_ = true;
      writer_lost_ = false;
      highest_ = seq;
      return Event::kFirst;
    }
    const bool lost = writer_lost_;
    writer_lost_ = false;
    if (seq == highest_ + 1) {
      highest_ = seq;
      return Event::kInOrder;
    }
    if (seq > highest_) {
      if (seq - highest_ - 1 > max_gap) {
        ++restarts_;
        highest_ = seq;
        return Event::kRestart;
      }
      dropped_ += seq - highest_ - 1;
      highest_ = seq;
      return Event::kGap;
    }
    if (seq == 0 || lost || highest_ - seq > kReorderWindow) {
      ++restarts_;
      highest_ = seq;
      return Event::kRestart;
    }
    if (seq == highest_) {
      ++duplicates_;
      return Event::kDuplicate;
    }
    ++out_of_order_;
    if (dropped_ > 0) --dropped_;  // counted lost when the gap opened; it came after all
    return Event::kOutOfOrder;
  }
  /// The stream's writers all lost liveliness: the next lower number is a restart.
  void WriterLost() { writer_lost_ = started_; }
  /// Forgets the stream (a new writer): the next number is a kFirst; the counts stay.
  void Reset() {
    started_ = false;
    writer_lost_ = false;
  }

  uint64_t dropped() const { return dropped_; }
  uint64_t out_of_order() const { return out_of_order_; }
  uint64_t duplicates() const { return duplicates_; }
  uint64_t restarts() const { return restarts_; }
  /// The highest number seen since the first (or the last restart); 0 before any.
  uint64_t highest() const { return highest_; }

 private:
  bool started_ = false;
  bool writer_lost_ = false;
  uint64_t highest_ = 0;
  uint64_t dropped_ = 0;
  uint64_t out_of_order_ = 0;
  uint64_t duplicates_ = 0;
  uint64_t restarts_ = 0;
};

}  // namespace mimic
