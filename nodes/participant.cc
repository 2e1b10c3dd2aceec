#include "nodes/participant.h"
#include "core/resources/resource_path.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <thread>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "nodes/clock.h"
#include "nodes/peer_watch.h"

namespace mimic::nodes {

/// PeerWatchCore on a participant: its discoveries from Fast DDS's listener thread, its check on a
/// thread of its own that sleeps until the check is due; the findings go to stderr.
class PeerWatcher : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  PeerWatcher(std::string name, PeerWatchCore core) : name_(std::move(name)), core_(std::move(core)) {
    for (const std::string& m : core_.StartMessages()) Say(m);
    thread_ = std::thread([this] { Run(); });
  }
  ~PeerWatcher() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    using eprosima::fastrtps::rtps::IPLocator;
    if (info.status != ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    std::vector<PeerAddress> locators;
    for (const auto& l : info.info.metatraffic_locators.unicast) {
      if (l.kind == LOCATOR_KIND_UDPv4) locators.push_back({IPLocator::toIPv4string(l), l.port});
    }
    std::lock_guard<std::mutex> lock(mutex_);
    for (const std::string& m : core_.OnDiscovered(info.info.m_participantName.to_string(), locators, MonotonicNs())) {
      Say(m);
    }
  }

 private:
  void Run() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stop_) {
      const int64_t due = core_.next_check_ns();
      if (due == INT64_MAX) {
        wake_.wait(lock, [this] { return stop_; });
        break;
      }
      const int64_t now = MonotonicNs();
      if (now < due) {
        wake_.wait_for(lock, std::chrono::nanoseconds(due - now));
        continue;
      }
      for (const std::string& m : core_.Check(now)) Say(m);
    }
  }
  void Say(const std::string& m) const {
    std::fprintf(stderr, "%s: %s\n", name_.c_str(), m.c_str());
    std::fflush(stderr);
  }

  std::string name_;
  PeerWatchCore core_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

namespace {

// this host's IPv4 addresses
std::vector<std::string> LocalIpv4Addresses() {
  std::vector<std::string> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    const auto* in = reinterpret_cast<const sockaddr_in*>(a->ifa_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, buf, sizeof buf)) out.emplace_back(buf);
  }
  freeifaddrs(list);
  return out;
}

}  // namespace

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
  auto* factory = DomainParticipantFactory::get_instance();
  factory->load_profiles();  // Fast DDS's default profiles first, so that they cannot undo the setting below
  if (factory->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw DdsError(file + ": Fast DDS rejected the QoS profiles file (its log above says where)");
  }
  // No intraprocess delivery (participant.h): after every file, which may set it
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  loaded.insert(file);
  return file;
}

std::string ParticipantProfile(const std::string& transport, bool shared_memory) {
  if (transport == "shm") return shared_memory ? "mimic.shm" : "mimic.loopback";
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
  const std::string profile = ParticipantProfile(options.transport, options.shared_memory);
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
  // initial peers (discovery without multicast): watched, so that silence is explained
  std::vector<PeerAddress> peers;
  for (const auto& l : qos.wire_protocol().builtin.initialPeersList) {
    if (l.kind == LOCATOR_KIND_UDPv4) peers.push_back({eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), l.port});
  }
  if (!peers.empty()) {
    peer_watcher_ = std::make_unique<PeerWatcher>(
        options.name, PeerWatchCore(std::move(peers), options.domain, LocalIpv4Addresses(), MonotonicNs()));
  }
  participant_ = factory->create_participant(static_cast<eprosima::fastdds::dds::DomainId_t>(options.domain), qos,
                                             peer_watcher_.get(), eprosima::fastdds::dds::StatusMask::none());
  if (!participant_) {
    peer_watcher_.reset();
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
