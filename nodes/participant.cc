#include "nodes/participant.h"
#include "core/resources/resource_path.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

namespace mimic::nodes {

using eprosima::fastdds::dds::DomainParticipantFactory;
using eprosima::fastdds::dds::DomainParticipantQos;
using eprosima::fastrtps::types::ReturnCode_t;

std::string DefaultQosFile() { return ResourcePath("nodes/qos/mimic_qos.xml"); }

std::string LoadQosProfiles(const std::string& path) {
  std::string file = path;
  if (file.empty()) {
    const char* env = std::getenv("MIMIC_QOS_FILE");
    file = env && *env ? env : DefaultQosFile();
  }
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(file)) return file;
  if (!std::ifstream(file)) throw DdsError(file + ": cannot open the QoS profiles file");
  if (DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(file + ": Fast DDS rejected the QoS profiles file (its log above says where)");
  }
  loaded.insert(file);
  return file;
}

std::string ParticipantProfile(const std::string& transport) {
  if (transport == "shm") return "mimic.shm";
  if (transport == "udp") return "mimic.udp";
  throw DdsError("transport '" + transport + "': expected shm or udp");
}

bool Ros2NamesFromEnvironment() {
  const char* env = std::getenv("MIMIC_ROS2_NAMES");
  const std::string v = env ? env : "";
  if (v.empty() || v == "0" || v == "false" || v == "no" || v == "off") return false;
  if (v == "1" || v == "true" || v == "yes" || v == "on") return true;
  throw DdsError("MIMIC_ROS2_NAMES='" + v + "': expected 1 or 0 (true/false, yes/no, on/off)");
}

std::string DdsTopicName(const std::string& name, bool ros2_names) { return ros2_names ? "rt/" + name : name; }

std::string DdsTypeName(const std::string& type, bool ros2_names) {
  if (!ros2_names) return type;
  const size_t last = type.rfind("::");
  if (last == std::string::npos) return "dds_::" + type + "_";
  return type.substr(0, last) + "::dds_::" + type.substr(last + 2) + "_";
}

std::string SecurityDir(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("MIMIC_SECURITY_DIR");
  return env ? env : "";
}

std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& dir,
                                                                    const std::string& identity) {
  // Fast DDS takes file:// URIs of absolute paths
  const std::string root = std::filesystem::absolute(dir).lexically_normal().string();
  const std::string ca = root + "/ca.cert.pem";
  const std::string governance = root + "/governance.p7s";
  const std::string cert = root + "/" + identity + "/cert.pem";
  const std::string key = root + "/" + identity + "/key.pem";
  const std::string permissions = root + "/" + identity + "/permissions.p7s";
  for (const std::string& f : {ca, governance, cert, key, permissions}) {
    if (!std::ifstream(f)) {
      throw DdsError(f + ": cannot read this DDS Security file of '" + identity + "' (make it with " +
                     "tools/security/make_certs.sh " + dir + " " + identity + ")");
    }
  }
  const std::string pki = "dds.sec.auth.builtin.PKI-DH.";
  const std::string ac = "dds.sec.access.builtin.Access-Permissions.";
  return {{"dds.sec.auth.plugin", "builtin.PKI-DH"},
          {pki + "identity_ca", "file://" + ca},
          {pki + "identity_certificate", "file://" + cert},
          {pki + "private_key", "file://" + key},
          {"dds.sec.access.plugin", "builtin.Access-Permissions"},
          {ac + "permissions_ca", "file://" + ca},
          {ac + "governance", "file://" + governance},
          {ac + "permissions", "file://" + permissions},
          {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"}};
}

Participant::Participant(const ParticipantOptions& options) : options_(options) {
  ros2_names_ = options.naming == TopicNaming::kRos2 ||
                (options.naming == TopicNaming::kFromEnvironment && Ros2NamesFromEnvironment());
  const std::string file = LoadQosProfiles(options.qos_file);
  const std::string profile = ParticipantProfile(options.transport);
  if (options.domain < 0 || options.domain > 232) {
    throw DdsError("domain " + std::to_string(options.domain) + ": expected 0-232");
  }
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(file + ": no participant profile '" + profile + "'");
  }
  qos.name(options.name);  // a label for DDS tools, not a QoS policy
  // DDS Security: the participant's identity is its name (participant.h)
  security_dir_ = SecurityDir(options.security_dir);
  if (!security_dir_.empty() && options.domain > kMaxSecureDomain) {
    throw DdsError("domain " + std::to_string(options.domain) + ": DDS Security covers domains 0-" +
                   std::to_string(kMaxSecureDomain) + " (tools/security/governance.xml)");
  }
  if (!security_dir_.empty()) {
    for (const auto& [name, value] : SecurityProperties(security_dir_, options.name)) {
      qos.properties().properties().emplace_back(name, value);
    }
  }
  participant_ = factory->create_participant(static_cast<eprosima::fastdds::dds::DomainId_t>(options.domain), qos);
  if (!participant_) {
    throw DdsError("profile '" + profile + "' of " + file + ": cannot create a participant on domain " +
                   std::to_string(options.domain) +
                   (security_dir_.empty() ? std::string()
                                          : " with the DDS Security files of '" + options.name + "' in " +
                                                security_dir_ + " (Fast DDS's log above says what it rejected)"));
  }
  publisher_ = participant_->create_publisher(eprosima::fastdds::dds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(eprosima::fastdds::dds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    participant_->delete_contained_entities();
    factory->delete_participant(participant_);
    throw DdsError("domain " + std::to_string(options.domain) + ": cannot create a publisher or subscriber");
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

eprosima::fastdds::dds::Topic* Participant::CreateTopic(const std::string& name,
                                                        eprosima::fastdds::dds::TypeSupport type) {
  // the names on the wire (TopicNaming); the map keeps topics.h's names
  const std::string type_name = DdsTypeName(type.get_type_name(), ros2_names_);
  const std::string topic_name = DdsTopicName(name, ros2_names_);
  if (type.register_type(participant_, type_name) != ReturnCode_t::RETCODE_OK) {
    throw DdsError("topic " + topic_name + ": cannot register type " + type_name);
  }
  auto* topic = participant_->create_topic(topic_name, type_name, eprosima::fastdds::dds::TOPIC_QOS_DEFAULT);
  if (!topic) throw DdsError("topic " + topic_name + ": cannot create it with type " + type_name);
  topics_[name] = topic;
  return topic;
}

}  // namespace mimic::nodes
