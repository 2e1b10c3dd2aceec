#pragma once
/// Clock offsets between hosts from a round trip (DESIGN section 8: across hosts the stamps need
/// synchronised clocks; this says how far apart they are). A requester (mimic-dashboard) writes a
/// ping on mimic/clock_ping with its send time t1; every node answers on mimic/clock_pong with t1,
/// its own receive time t2 and send time t3; the requester stamps the pong's arrival t4. Then, as in
/// NTP (RFC 5905, section 8), the responder's clock minus the requester's is
///   offset = ((t2 - t1) + (t3 - t4)) / 2,   round trip = (t4 - t1) - (t3 - t2),
/// exact when the two legs take equally long, and off by at most half the round trip otherwise.
/// ClockOffsetFilter keeps the newest kSamples round trips of one responder and takes the offset of
/// the one with the shortest round trip (NTP's clock filter: queueing only ever adds delay).
///
/// DDS-free, with injected clocks; the topics and the responder each node runs are in
/// clock_responder.h.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "idl/clock_probe.h"

namespace mimic::nodes {

namespace msg = mimic_msgs::msg;

/// The answer to a ping: `pong` gets the ping's requester, seq and t1, `receive_ns` as t2, `now()`
/// as t3 (the responder's clock, read last) and `name`. Returns false for a message that is no ping
/// (t2 or t3 set: a pong seen on the ping topic), which is not answered.
template <class Clock>
bool AnswerPing(const msg::ClockProbe& ping, int64_t receive_ns, const std::string& name, Clock now,
                msg::ClockProbe& pong) {
  if (ping.t2_ns() != 0 || ping.t3_ns() != 0) return false;
  pong.requester(ping.requester());
  pong.seq(ping.seq());
  pong.t1_ns(ping.t1_ns());
  pong.t2_ns(receive_ns);
  pong.responder(name);
  pong.t3_ns(now());
  return true;
}

/// One round trip's figures, ns.
struct ClockSample {
  int64_t offset_ns = 0;      ///< responder's clock minus requester's
  int64_t round_trip_ns = 0;  ///< the two legs, without the responder's own time
};
/// The figures of one pong that arrived at `t4_ns` (requester's clock).
ClockSample ClockSampleOf(const msg::ClockProbe& pong, int64_t t4_ns);

class ClockOffsetFilter {
 public:
  static constexpr int kSamples = 8;
  void Add(const ClockSample& s);
  /// The offset of the shortest round trip among the newest kSamples (nullopt before any).
  std::optional<ClockSample> Estimate() const;

 private:
  std::array<ClockSample, kSamples> samples_{};
  int count_ = 0, next_ = 0;
};

}  // namespace mimic::nodes
