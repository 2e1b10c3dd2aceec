#pragma once
/// The clock round trip on DDS (clock_probe.h): the ping and pong topics and the responder every node
/// runs, so that a requester (mimic-dashboard) can estimate each node's clock offset.

#include <string>

#include "idl/clock_probePubSubTypes.h"
#include "nodes/clock_probe.h"
#include "nodes/endpoint.h"

namespace mimic::nodes {

/// Pings, requester -> every node: best effort (a lost one is just not answered).
struct ClockPingTopic {
  using PubSubType = msg::ClockProbePubSubType;
  using Msg = msg::ClockProbe;
  static constexpr const char* kName = "mimic/clock_ping";
  static constexpr const char* kWriterProfile = "mimic.clock.writer";
  static constexpr const char* kReaderProfile = "mimic.clock.reader";
  static constexpr const char* kUdpWriterProfile = kWriterProfile;
  static constexpr const char* kUdpReaderProfile = kReaderProfile;
};
/// Pongs, every node -> the requester.
struct ClockPongTopic {
  using PubSubType = msg::ClockProbePubSubType;
  using Msg = msg::ClockProbe;
  static constexpr const char* kName = "mimic/clock_pong";
  static constexpr const char* kWriterProfile = "mimic.clock.writer";
  static constexpr const char* kReaderProfile = "mimic.clock.reader";
  static constexpr const char* kUdpWriterProfile = kWriterProfile;
  static constexpr const char* kUdpReaderProfile = kReaderProfile;
};

/// Answers pings on `participant` as `participant.options().name` (on the DDS thread: a small
/// best-effort write, which never waits).
class ClockResponder {
 public:
  explicit ClockResponder(Participant& participant);

 private:
  std::string name_;
  Writer<ClockPongTopic> pongs_;
  msg::ClockProbe pong_;  // written only from the ping reader's handler (serialised by its lock)
  Reader<ClockPingTopic> pings_;
};

}  // namespace mimic::nodes
