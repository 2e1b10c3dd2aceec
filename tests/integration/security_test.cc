// DDS Security (tools/security, nodes/participant.h): a real mimic-plant process started with
// --secure, its commands from a participant holding the limiter's certificate, and three outsiders
// on the same domain at the same time:
// * unauthenticated Fast DDS participants (no certificate): one writes joint commands, one reads the
//   plant's state and the commands;
// * a participant with a valid certificate (the dashboard's) whose own permissions do not let it
//   write mimic/joint_command: Fast DDS refuses it the writer;
// * a participant with the dashboard's valid certificate and a permissions document granting
//   mimic/joint_command, signed by a CA of its own instead of the set's (a forged grant): it gets
//   its writer locally, but the plant, checking the grant against the set's CA, never matches it.
// The plant then holds as soon as the limiter's commands stop (nothing else reaches it), it received
// no more commands than the limiter wrote and rejected none, and no outsider matched or received
// anything, while an authorised reader (mimic-observer) got the plant's state all along.
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>

#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/participant.h"
#include "nodes/topics.h"
#include "tests/integration/process.h"
#include "tests/integration/security_files.h"

namespace mimic::nodes {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin/";
constexpr double kWaitSeconds = 60;  // bound on discovery and the handshakes on a loaded machine
constexpr int kCommands = 300;       // the limiter's commands, 200 Hz
constexpr int64_t kCommandPeriodNs = 5'000'000;

msg::JointCommand Command(uint64_t seq) {
  msg::JointCommand c;
  c.seq(seq);
  c.period_ns(kCommandPeriodNs);
  c.num_joints(30);
  for (int j = 0; j < 30; ++j) c.position()[j] = 0.05 * std::sin(0.02 * static_cast<double>(seq) + j);
  c.status(msg::COMMAND_TRACKING);
  return c;
}

// A joint command writer on a participant made with explicit security properties (a forger's: no
// mimic Participant takes a permissions CA other than its identity CA).
class RawCommandWriter {
 public:
  RawCommandWriter(int domain, const std::vector<std::pair<std::string, std::string>>& properties) {
    LoadQosProfiles();
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(ParticipantProfile("shm"), qos) != ReturnCode_t::RETCODE_OK) return;
    qos.name("forger");
    for (const auto& [name, value] : properties) qos.properties().properties().emplace_back(name, value);
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(domain), qos);
    if (!participant_) return;
    dds::TypeSupport type(new msg::JointCommandPubSubType());
    type.register_type(participant_);
    topic_ = participant_->create_topic(JointCommandTopic::kName, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    if (topic_ && publisher_) {
      writer_ = publisher_->create_datawriter_with_profile(topic_, JointCommandTopic::kWriterProfile);
    }
  }
  ~RawCommandWriter() {
    if (!participant_) return;
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  bool ok() const { return writer_ != nullptr; }
  void Write(const msg::JointCommand& c) { writer_->write(const_cast<msg::JointCommand*>(&c)); }
  int matched() const {
    dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

 private:
  dds::DomainParticipant* participant_ = nullptr;
  dds::Topic* topic_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::DataWriter* writer_ = nullptr;
};

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    unsetenv("MIMIC_SECURITY_DIR");  // the outsiders run without
    dir_ = std::filesystem::path(::testing::TempDir()) / ("security_" + std::to_string(getpid()));
    std::filesystem::remove_all(dir_);
    made_ = MakeSecurityFiles(dir_.string()) && MakeSecurityFiles((dir_ / "forger").string(), {"mimic-limiter"});
    if (!made_) return;
    // the forged grant: the limiter's permissions, for the dashboard's subject, signed by the forger's CA
    const std::filesystem::path forger = dir_ / "forger";
    std::ifstream in(forger / "mimic-limiter" / "permissions.xml");
    std::stringstream xml;
    xml << in.rdbuf();
    std::string text = xml.str();
    const std::string subject = "CN=mimic-limiter,O=mimic";
    const size_t at = text.find(subject);
    if (at == std::string::npos) {
      made_ = false;
      return;
    }
    text.replace(at, subject.size(), "CN=mimic-dashboard,O=mimic");
    std::ofstream(forger / "forged_permissions.xml") << text;
    const std::string sign = "openssl smime -sign -text -in '" + (forger / "forged_permissions.xml").string() +
                             "' -out '" + (forger / "forged_permissions.p7s").string() + "' -signer '" +
                             (forger / "ca.cert.pem").string() + "' -inkey '" + (forger / "ca.key.pem").string() +
                             "'";
    made_ = std::system(sign.c_str()) == 0;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  void SetUp() override { ASSERT_TRUE(made_) << "tools/security/make_certs.sh failed: see " << dir_ << ".log"; }

  ParticipantOptions Secure(int domain, const std::string& identity) const {
    ParticipantOptions o{"shm", domain, "", identity};
    o.security_dir = dir_.string();
    return o;
  }

  static inline std::filesystem::path dir_;
  static inline bool made_ = false;
};

TEST_F(Security, OnlyTheLimitersCertificateCommandsThePlantAndOutsidersGetNothing) {
  constexpr int kDomain = 85;
  const std::filesystem::path log = dir_ / "plant.log";
  Process plant({kBin + "mimic-plant", "--domain", std::to_string(kDomain), "--secure", dir_.string(),
                 "--rt-priority", "0", "--status-period", "0", "--duration", "120"},
                {}, log.string());

  // the authorised reader of the plant's state
  std::mutex mutex;
  msg::PlantState last;
  uint64_t states = 0;
  Participant observer(Secure(kDomain, "mimic-observer"));
  Reader<PlantStateTopic> state_reader(observer, [&](const msg::PlantState& s, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    last = s;
    ++states;
  });

  // outsiders: no certificate; a valid certificate without the grant; a forged grant
  // (the intruder's writer and readers in two participants: a participant's reader matches its own writer)
  Participant intruder({"shm", kDomain, "", "intruder"});
  Participant eavesdropper({"shm", kDomain, "", "eavesdropper"});
  ASSERT_TRUE(intruder.security_dir().empty());
  Writer<JointCommandTopic> intruder_commands(intruder);
  Reader<PlantStateTopic> intruder_states(eavesdropper, [](const msg::PlantState&, int64_t) {});
  std::atomic<uint64_t> overheard{0};  // the limiter's commands (numbers below 10^9) the eavesdropper got
  Reader<JointCommandTopic> intruder_reads(eavesdropper, [&](const msg::JointCommand& c, int64_t) {
    if (c.seq() < 1'000'000'000ull) overheard.fetch_add(1);
  });
  Participant insider(Secure(kDomain, "mimic-dashboard"));
  EXPECT_THROW(Writer<JointCommandTopic> denied(insider), DdsError)
      << "the dashboard's permissions do not grant publishing mimic/joint_command";
  Reader<PlantStateTopic> insider_states(insider, [](const msg::PlantState&, int64_t) {});  // granted
  const std::string real = dir_.string(), forged = (dir_ / "forger").string();
  const std::string pki = "dds.sec.auth.builtin.PKI-DH.", ac = "dds.sec.access.builtin.Access-Permissions.";
  RawCommandWriter forger(kDomain, {{"dds.sec.auth.plugin", "builtin.PKI-DH"},
                                    {pki + "identity_ca", "file://" + real + "/ca.cert.pem"},
                                    {pki + "identity_certificate", "file://" + real + "/mimic-dashboard/cert.pem"},
                                    {pki + "private_key", "file://" + real + "/mimic-dashboard/key.pem"},
                                    {"dds.sec.access.plugin", "builtin.Access-Permissions"},
                                    {ac + "permissions_ca", "file://" + forged + "/ca.cert.pem"},
                                    {ac + "governance", "file://" + forged + "/governance.p7s"},
                                    {ac + "permissions", "file://" + forged + "/forged_permissions.p7s"},
                                    {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"}});
  ASSERT_TRUE(forger.ok()) << "the forger's local checks pass (its grant is signed by its own CA)";

  // the outsiders write all along, numbered from 10^9
  std::atomic<bool> outsiders_write{true};
  std::atomic<uint64_t> outsider_writes{0};
  std::thread outsiders([&] {
    for (uint64_t k = 0; outsiders_write.load(); ++k) {
      const msg::JointCommand c = Command(1'000'000'000ull + k);
      intruder_commands.Write(c);
      forger.Write(c);
      outsider_writes.fetch_add(1);
      SleepUntilNs(MonotonicNs() + 2'000'000);
    }
  });
  struct Join {
    std::atomic<bool>& flag;
    std::thread& thread;
    ~Join() {
      flag = false;
      thread.join();
    }
  } join{outsiders_write, outsiders};

  // the limiter's commands, once the plant's reader matched it
  Participant limiter(Secure(kDomain, "mimic-limiter"));
  Writer<JointCommandTopic> commands(limiter);
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds))) << plant.Output();
  ASSERT_TRUE(state_reader.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds))) << plant.Output();
  for (int k = 0; k < kCommands; ++k) {
    commands.Write(Command(static_cast<uint64_t>(k)));
    SleepUntilNs(MonotonicNs() + kCommandPeriodNs);
  }
  const int64_t last_write_ns = MonotonicNs();

  // the plant holds once the limiter stops: no other command reaches it
  bool held = false;
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  while (!held && MonotonicNs() < deadline && !plant.Exited()) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      held = states > 0 && last.holding() && last.wake_ns() > last_write_ns + 200'000'000;
    }
    if (!held) SleepUntilNs(MonotonicNs() + 20'000'000);
  }
  ASSERT_TRUE(held) << "the plant did not hold after the limiter's last command:\n" << plant.Output();
  EXPECT_GT(outsider_writes.load(), 100u);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_LE(last.commands_received(), static_cast<uint64_t>(kCommands)) << "commands reached the plant from outside";
    EXPECT_GE(last.commands_received(), static_cast<uint64_t>(kCommands / 2)) << "the limiter's commands got lost";
    EXPECT_LT(last.command_seq(), static_cast<uint64_t>(kCommands));
    EXPECT_EQ(last.commands_rejected(), 0u) << "a foreign command reached the plant";
  }
  // the intruder's writer matched the eavesdropper only (two outsiders talk), not the plant
  EXPECT_EQ(intruder_commands.matched(), 1);
  EXPECT_EQ(intruder_reads.matched(), 1);
  EXPECT_EQ(intruder_states.matched(), 0);
  EXPECT_EQ(intruder_states.received(), 0u);
  EXPECT_EQ(overheard.load(), 0u);
  EXPECT_EQ(forger.matched(), 0);
  EXPECT_GT(insider_states.received(), 0u) << "the dashboard's certificate may read the plant's state";
  EXPECT_EQ(plant.Stop(), 0) << plant.Output();
}

TEST_F(Security, ANodeWithoutItsFilesSaysWhichIsMissing) {
  ParticipantOptions o = Secure(86, "mimic-unknown");
  try {
    Participant p(o);
    FAIL() << "a participant without a certificate was created";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("mimic-unknown/cert.pem"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("make_certs.sh"), std::string::npos) << e.what();
  }
}


TEST_F(Security, DomainsAbove230AreRefusedWithSecurity) {
  try {
    Participant p(Secure(231, "mimic-observer"));
    FAIL() << "a secure participant on domain 231 was created";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("domains 0-230"), std::string::npos) << e.what();
  }
}

// Without security: a mimic-plant process, its limiter (the first writer it hears) and a foreign
// writer in another participant, writing commands numbered from 10^9 with NaN and absurd targets
// between the limiter's: the plant applies only the limiter's, rejects and counts the foreign ones
// (its state and its summary say so), and its lost count stays that of best effort.
TEST(Unsecured, APlantProcessFollowsItsLimiterAndCountsAForeignWritersCommands) {
  constexpr int kDomain = 87;
  unsetenv("MIMIC_SECURITY_DIR");
  const std::filesystem::path log =
      std::filesystem::path(::testing::TempDir()) / ("unsecured_plant_" + std::to_string(getpid()) + ".log");
  Process plant({kBin + "mimic-plant", "--domain", std::to_string(kDomain), "--rt-priority", "0", "--status-period",
                 "0", "--duration", "120", "--hold-timeout", "5"},
                {}, log.string());
  Participant limiter({"shm", kDomain, "", "limiter"});
  Participant outsider({"shm", kDomain, "", "outsider"});
  Writer<JointCommandTopic> commands(limiter);
  Writer<JointCommandTopic> foreign(outsider);
  std::mutex mutex;
  msg::PlantState last;
  bool seen_foreign_seq = false;
  Reader<PlantStateTopic> states(limiter, [&](const msg::PlantState& s, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    last = s;
    seen_foreign_seq = seen_foreign_seq || s.command_seq() >= 1'000'000'000ull || !std::isfinite(s.reference()[0]);
  });
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds))) << plant.Output();
  ASSERT_TRUE(foreign.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds))) << plant.Output();
  ASSERT_TRUE(states.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds))) << plant.Output();
  // the limiter first: the plant follows the writer it hears first
  auto received = [&] {
    std::lock_guard<std::mutex> lock(mutex);
    return last.commands_received();
  };
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  uint64_t seq = 0;
  while (received() == 0 && MonotonicNs() < deadline) {
    commands.Write(Command(seq++));
    SleepUntilNs(MonotonicNs() + kCommandPeriodNs);
  }
  ASSERT_GT(received(), 0u) << plant.Output();
  const uint64_t before = received();
  int foreign_writes = 0;
  for (int k = 0; k < kCommands; ++k, ++foreign_writes) {
    commands.Write(Command(seq++));
    msg::JointCommand f = Command(1'000'000'000ull + static_cast<uint64_t>(k));
    f.position()[k % 30] = k % 2 ? std::nan("") : 1e12;
    foreign.Write(f);
    SleepUntilNs(MonotonicNs() + kCommandPeriodNs);
  }
  // every command written has arrived or been lost once the counts stop growing past both writers'
  const int64_t settle = MonotonicNs() + SecondsToNs(kWaitSeconds);
  while (received() < before + 2 * kCommands * 9 / 10 && MonotonicNs() < settle) SleepUntilNs(MonotonicNs() + 20'000'000);
  SleepUntilNs(MonotonicNs() + 200'000'000);
  {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_FALSE(seen_foreign_seq) << "a foreign command was applied";
    EXPECT_GE(last.commands_rejected(), static_cast<uint64_t>(foreign_writes) * 9 / 10);
    EXPECT_LE(last.commands_rejected(), static_cast<uint64_t>(foreign_writes));
    EXPECT_LT(last.command_seq(), seq);
  }
  ASSERT_EQ(plant.Stop(), 0) << plant.Output();
  // the summary: "... N commands (L lost, C clamped, R rejected: F foreign, I invalid), W writers followed"
  const std::string out = plant.Output();
  const size_t at = out.find(" commands (");
  ASSERT_NE(at, std::string::npos) << out;
  const uint64_t lost = std::stoull(out.substr(at + 11));
  EXPECT_LT(lost, 20u) << out;
  EXPECT_NE(out.find(" foreign, 0 invalid), 1 writers followed"), std::string::npos) << out;
}

}  // namespace
}  // namespace mimic::nodes
