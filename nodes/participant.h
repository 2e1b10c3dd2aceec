#pragma once
/// A Fast DDS domain participant made from a named profile of nodes/qos/mimic_qos.xml, with one
/// publisher, one subscriber and the topics of topics.h; with DDS Security when given a security
/// directory (SecurityProperties).

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

namespace mimic::nodes {

/// A DDS set-up failure; the message names the file, profile, topic or domain and the problem.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// nodes/qos/mimic_qos.xml of this source tree.
std::string DefaultQosFile();

/// Loads the QoS profiles file into Fast DDS (each path once per process) and returns the path
/// loaded. An empty `path` means $MIMIC_QOS_FILE if set, else DefaultQosFile(). Throws DdsError
/// naming the file when it is missing or Fast DDS rejects it.
///
/// It also turns Fast DDS's intraprocess delivery off for the process, whatever a file says:
/// participants of one process then talk through their transport, as those of different processes
/// do. With it on, Fast DDS 2.9 deadlocks in a process with several participants (only tests have
/// more than one; a node loses nothing by it): each participant's event thread asserts its
/// writers' liveliness holding its own discovery (PDP) mutex and hands the message straight to the
/// other participant's liveliness reader, which waits for that participant's PDP mutex; two such
/// threads wait for each other for ever, and the test hangs when it next deletes a writer or a
/// reader (deleting its timers waits for the event thread to be idle: ~DataReaderImpl,
/// ~DataWriterImpl -> ResourceEvent::unregister_timer). eProsima/Fast-DDS issue 6193.
std::string LoadQosProfiles(const std::string& path = "");

/// The participant profile of a transport: "shm" (one host) -> "mimic.loopback", or "mimic.shm"
/// with `shared_memory` (see ParticipantOptions); "udp" -> "mimic.udp" (across hosts). Throws
/// DdsError for another name.
std::string ParticipantProfile(const std::string& transport, bool shared_memory = false);

/// How the topics of topics.h are named on the wire.
enum class TopicNaming {
  kFromEnvironment,  ///< kRos2 if $MIMIC_ROS2_NAMES is 1 (or true, yes, on), else kMimic
  kMimic,            ///< "mimic/joint_command", type "mimic_msgs::msg::JointCommand"
  kRos2,             ///< ROS 2's mangling, so a ROS 2 node subscribes without a bridge:
                     ///< "rt/mimic/joint_command", type "mimic_msgs::msg::dds_::JointCommand_"
};

/// $MIMIC_ROS2_NAMES: true for 1, true, yes, on; false when unset, empty, 0, false, no, off. Throws
/// DdsError naming the variable for another value.
bool Ros2NamesFromEnvironment();
/// The DDS topic name of a topic of topics.h: `name`, or "rt/" + `name` with ROS 2 names.
std::string DdsTopicName(const std::string& name, bool ros2_names);
/// The DDS type name: `type` ("mimic_msgs::msg::JointCommand"), or with ROS 2 names the type in
/// the module "dds_" with a trailing underscore ("mimic_msgs::msg::dds_::JointCommand_").
std::string DdsTypeName(const std::string& type, bool ros2_names);

/// The largest domain id the DDS Security governance and permissions cover (tools/security; Cyclone
/// DDS takes no larger one).
inline constexpr int kMaxSecureDomain = 230;

/// The security directory of a participant: `flag` if not empty, else $MIMIC_SECURITY_DIR; empty
/// means no DDS Security.
std::string SecurityDir(const std::string& flag);

/// The Fast DDS 2.9 participant properties that turn on DDS Security with the built-in plugins
/// (PKI-DH authentication, Access-Permissions, AES-GCM-GMAC), for `identity` (the participant name,
/// e.g. "mimic-plant") from the files tools/security/make_certs.sh makes in `dir`:
///   dir/ca.cert.pem (identity and permissions CA), dir/governance.p7s,
///   dir/<identity>/cert.pem, key.pem, permissions.p7s.
/// Name/value pairs, in the order set. Throws DdsError naming the first missing or unreadable file
/// and the command that makes it.
std::vector<std::pair<std::string, std::string>> SecurityProperties(const std::string& dir,
                                                                    const std::string& identity);

struct ParticipantOptions {
  std::string transport = "shm";  ///< "shm" (one host) or "udp" (ParticipantProfile)
  int domain = 0;                 ///< DDS domain id, 0-232; processes talk only within one domain
  std::string qos_file;           ///< QoS profiles file; empty: LoadQosProfiles' default
  std::string name = "mimic";     ///< participant name (shown by DDS tools)
  TopicNaming naming = TopicNaming::kFromEnvironment;  ///< topic and type names on the wire
  /// With transport "shm" (one host): true, samples go through shared memory (Fast DDS's
  /// shared-memory transport and data-sharing) to the nodes that also share it; false (the
  /// default), over loopback UDP, and the process maps no memory another process writes. Fast DDS
  /// 2.9 aborts a process whose peer was killed while holding a lock in a shared segment (its
  /// listener thread throws "Interprocess mutex timeout"), so a crashed ik could take the limiter
  /// or the plant with it; loopback UDP costs about 0.13 ms from capture to the plant
  /// (tests/bench/pipeline_latency.sh with and without --shared-memory).
  bool shared_memory = false;
  /// DDS Security files (SecurityProperties; the identity is `name`); empty: $MIMIC_SECURITY_DIR,
  /// and when that is unset or empty, no security
  std::string security_dir = "";
};

class PeerWatcher;

class Participant {
 public:
  /// Loads the QoS file, creates the participant from the transport's profile on `domain`, and its
  /// publisher and subscriber. Throws DdsError naming what failed. When the profile lists initial
  /// peers (discovery without multicast), their discovery is watched (peer_watch.h): a peer port of
  /// another domain is named at once on stderr, a peer at which no participant is discovered within
  /// 5 s is named then, and so is a discovered participant of another domain.
  explicit Participant(const ParticipantOptions& options);
  /// Deletes every entity it contains (writers and readers must already be gone, see endpoint.h).
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  eprosima::fastdds::dds::Publisher* publisher() const { return publisher_; }
  eprosima::fastdds::dds::Subscriber* subscriber() const { return subscriber_; }
  const ParticipantOptions& options() const { return options_; }
  /// Whether samples may go through shared memory (transport "shm" and options().shared_memory);
  /// when not, every endpoint turns data-sharing off (endpoint.h).
  bool shares_memory() const { return options_.transport == "shm" && options_.shared_memory; }
  /// Whether the topics carry ROS 2 names (options().naming resolved).
  bool ros2_names() const { return ros2_names_; }
  /// The security directory in use (options().security_dir resolved); empty without DDS Security.
  const std::string& security_dir() const { return security_dir_; }

  /// The topic `T` of topics.h, created (and its type registered) on first use.
  template <class T>
  eprosima::fastdds::dds::Topic* topic() {
    auto it = topics_.find(T::kName);
    if (it != topics_.end()) return it->second;
    return CreateTopic(T::kName, eprosima::fastdds::dds::TypeSupport(new typename T::PubSubType()));
  }

 private:
  eprosima::fastdds::dds::Topic* CreateTopic(const std::string& name, eprosima::fastdds::dds::TypeSupport type);

  ParticipantOptions options_;
  bool ros2_names_ = false;
  std::string security_dir_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::unique_ptr<PeerWatcher> peer_watcher_;  // outlives participant_ (its listener)
};

}  // namespace mimic::nodes
