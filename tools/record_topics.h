#pragma once
/// The mimic topics mimic-record can record and mimic-report can read: a short name for the command
/// line, the topic (nodes/topics.h) and the IDL file of its type; and the CDR (de)serialisation of a
/// sample through its Fast DDS type support, so that a recording holds the bytes as they travel.

#include <cstring>
#include <fstream>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "nodes/topics.h"

namespace mimic::tools {

/// Calls `f(std::type_identity<Topic>{}, short_name, idl_file)` for every mimic topic, in pipeline
/// order (markers first, model last).
template <class F>
void ForEachTopic(F&& f) {
  using namespace mimic::nodes;
  f(std::type_identity<MarkersTopic>{}, std::string_view("markers"), std::string_view("marker_frame.idl"));
  f(std::type_identity<BodyPoseTopic>{}, std::string_view("body_pose"), std::string_view("body_pose.idl"));
  f(std::type_identity<JointCommandTopic>{}, std::string_view("joint_command"), std::string_view("joint_command.idl"));
  f(std::type_identity<PlantStateTopic>{}, std::string_view("plant_state"), std::string_view("plant_state.idl"));
  f(std::type_identity<LatencyTopic>{}, std::string_view("latency"), std::string_view("latency_record.idl"));
  f(std::type_identity<ModelTopic>{}, std::string_view("model"), std::string_view("performer_model.idl"));
}

/// The short names ForEachTopic knows, comma-separated (for help texts).
inline std::string TopicShortNames() {
  std::string names;
  ForEachTopic([&](auto, std::string_view name, std::string_view) {
    if (!names.empty()) names += ",";
    names += name;
  });
  return names;
}

/// The IDL text of `idl_file` and of stamps.idl (which every mimic type includes), read from
/// `idl_dir`; each file is preceded by a "// ---- file: name" line. Empty when the files are missing.
inline std::string IdlText(const std::string& idl_dir, std::string_view idl_file) {
  std::string text;
  for (std::string_view name : {std::string_view("stamps.idl"), idl_file}) {
    std::ifstream in(idl_dir + "/" + std::string(name));
    if (!in) return {};
    std::ostringstream content;
    content << in.rdbuf();
    text += "// ---- file: " + std::string(name) + "\n" + content.str();
  }
  return text;
}

/// Serialises samples of topic T as Fast DDS does on the wire (encapsulation + XCDR1).
template <class T>
class CdrCodec {
 public:
  using Msg = typename T::Msg;

  /// The type name Fast DDS registers ("mimic_msgs::msg::JointCommand").
  std::string type_name() const { return type_.getName(); }

  /// Serialises `msg` into the codec's payload buffer (reused; grows to the largest sample) and
  /// returns its bytes, valid until the next call. Empty on failure.
  std::span<const uint8_t> Serialize(const Msg& msg) {
    // serialize and the size provider take a non-const pointer but only read the sample
    void* data = const_cast<Msg*>(&msg);
    const uint32_t size = type_.getSerializedSizeProvider(data)();
    if (payload_.max_size < size) payload_.reserve(size);
    payload_.length = 0;
    if (!type_.serialize(data, &payload_)) return {};
    return {payload_.data, payload_.length};
  }

  /// Deserialises `bytes` into `msg`; false if they are not a valid sample of T.
  bool Deserialize(std::span<const uint8_t> bytes, Msg& msg) {
    if (payload_.max_size < bytes.size()) payload_.reserve(static_cast<uint32_t>(bytes.size()));
    std::memcpy(payload_.data, bytes.data(), bytes.size());
    payload_.length = static_cast<uint32_t>(bytes.size());
    payload_.pos = 0;
    try {
      return type_.deserialize(&payload_, &msg);
    } catch (const std::exception&) {
      return false;  // Fast CDR throws NotEnoughMemoryException for a short buffer
    }
  }

 private:
  typename T::PubSubType type_;
  eprosima::fastrtps::rtps::SerializedPayload_t payload_;
};

}  // namespace mimic::tools
