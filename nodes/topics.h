#pragma once
/// The topics of DESIGN section 7: name, type and QoS profile names (the QoS itself is only in
/// nodes/qos/mimic_qos.xml). Writer<JointCommandTopic> / Reader<JointCommandTopic> (endpoint.h)
/// take one of these as their parameter.

#include <string>

#include "idl/body_posePubSubTypes.h"
#include "idl/joint_commandPubSubTypes.h"
#include "idl/latency_recordPubSubTypes.h"
#include "idl/marker_framePubSubTypes.h"
#include "idl/performer_modelPubSubTypes.h"
#include "idl/plant_statePubSubTypes.h"

namespace mimic::nodes {

namespace msg = mimic_msgs::msg;

/// The QoS profiles: streams are best effort keep-last-1 with deadline and liveliness; latency is
/// reliable keep-last-256; the model is reliable transient-local keep-last-1. A topic names two pairs:
/// kWriterProfile / kReaderProfile for the shared-memory participant (one host, where nothing is lost
/// on the way) and kUdpWriterProfile / kUdpReaderProfile for the UDP participant (across hosts); they
/// differ only on the chain's hops, which are reliable over UDP (mimic.chain.*, nodes/README.md).
inline constexpr const char* kStreamWriterProfile = "mimic.stream.writer";
inline constexpr const char* kStreamReaderProfile = "mimic.stream.reader";
/// The chain's hops over UDP (markers, body pose, joint command): reliable keep-last-1, repaired at once.
inline constexpr const char* kChainWriterProfile = "mimic.chain.writer";
inline constexpr const char* kChainReaderProfile = "mimic.chain.reader";

/// Frames of markers, replayer -> ik, at the capture rate.
struct MarkersTopic {
  using PubSubType = msg::MarkerFramePubSubType;
  using Msg = msg::MarkerFrame;
  static constexpr const char* kName = "mimic/markers";
  static constexpr const char* kWriterProfile = kStreamWriterProfile;
  static constexpr const char* kReaderProfile = kStreamReaderProfile;
  static constexpr const char* kUdpWriterProfile = kChainWriterProfile;
  static constexpr const char* kUdpReaderProfile = kChainReaderProfile;
};

/// Body poses, ik -> limiter, one per solved frame.
struct BodyPoseTopic {
  using PubSubType = msg::BodyPosePubSubType;
  using Msg = msg::BodyPose;
  static constexpr const char* kName = "mimic/body_pose";
  static constexpr const char* kWriterProfile = kStreamWriterProfile;
  static constexpr const char* kReaderProfile = kStreamReaderProfile;
  static constexpr const char* kUdpWriterProfile = kChainWriterProfile;
  static constexpr const char* kUdpReaderProfile = kChainReaderProfile;
};

/// DB joint commands, limiter -> plant, one per body pose (and at the hold rate while holding).
struct JointCommandTopic {
  using PubSubType = msg::JointCommandPubSubType;
  using Msg = msg::JointCommand;
  static constexpr const char* kName = "mimic/joint_command";
  static constexpr const char* kWriterProfile = kStreamWriterProfile;
  static constexpr const char* kReaderProfile = kStreamReaderProfile;
  static constexpr const char* kUdpWriterProfile = kChainWriterProfile;
  static constexpr const char* kUdpReaderProfile = kChainReaderProfile;
};

/// The simulated robot's state, plant -> anyone, at 420 Hz or decimated.
struct PlantStateTopic {
  using PubSubType = msg::PlantStatePubSubType;
  using Msg = msg::PlantState;
  static constexpr const char* kName = "mimic/plant_state";
  static constexpr const char* kWriterProfile = kStreamWriterProfile;
  static constexpr const char* kReaderProfile = kStreamReaderProfile;
  static constexpr const char* kUdpWriterProfile = kWriterProfile;
  static constexpr const char* kUdpReaderProfile = kReaderProfile;
};

/// One latency record per tracking command the plant applied.
struct LatencyTopic {
  using PubSubType = msg::LatencyRecordPubSubType;
  using Msg = msg::LatencyRecord;
  static constexpr const char* kName = "mimic/latency";
  static constexpr const char* kWriterProfile = "mimic.latency.writer";
  static constexpr const char* kReaderProfile = "mimic.latency.reader";
  static constexpr const char* kUdpWriterProfile = kWriterProfile;
  static constexpr const char* kUdpReaderProfile = kReaderProfile;
};

/// The performer model and marker names, on change, transient local.
struct ModelTopic {
  using PubSubType = msg::PerformerModelPubSubType;
  using Msg = msg::PerformerModel;
  static constexpr const char* kName = "mimic/model";
  static constexpr const char* kWriterProfile = "mimic.model.writer";
  static constexpr const char* kReaderProfile = "mimic.model.reader";
  static constexpr const char* kUdpWriterProfile = kWriterProfile;
  static constexpr const char* kUdpReaderProfile = kReaderProfile;
};

/// The writer profile of topic T for a participant of `transport` ("udp": across hosts; else one host).
template <class T>
const char* WriterProfile(const std::string& transport) {
  return transport == "udp" ? T::kUdpWriterProfile : T::kWriterProfile;
}
/// The reader profile of topic T for a participant of `transport`.
template <class T>
const char* ReaderProfile(const std::string& transport) {
  return transport == "udp" ? T::kUdpReaderProfile : T::kReaderProfile;
}

}  // namespace mimic::nodes
