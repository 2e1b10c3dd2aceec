// nodes/qos/mimic_qos.xml: it loads, and every profile says what nodes/README.md promises.
#include <atomic>
#include <cstdio>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "nodes/endpoint.h"
#include "nodes/participant.h"
#include "nodes/topics.h"

namespace mimic::nodes {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

constexpr int kDomain = 40;
constexpr int64_t kDeadlineNs = 100'000'000;
constexpr int64_t kLeaseNs = 1'000'000'000;

int64_t Ns(const eprosima::fastrtps::Duration_t& d) {
  return static_cast<int64_t>(d.seconds) * 1'000'000'000 + d.nanosec;
}

dds::DataWriterQos WriterQos(Participant& p, const char* profile) {
  dds::DataWriterQos qos;
  EXPECT_EQ(p.publisher()->get_datawriter_qos_from_profile(profile, qos), ReturnCode_t::RETCODE_OK) << profile;
  return qos;
}
dds::DataReaderQos ReaderQos(Participant& p, const char* profile) {
  dds::DataReaderQos qos;
  EXPECT_EQ(p.subscriber()->get_datareader_qos_from_profile(profile, qos), ReturnCode_t::RETCODE_OK) << profile;
  return qos;
}

TEST(QosProfiles, ParticipantsUseLoopbackSharedMemoryOrUdpOnly) {
  LoadQosProfiles();
  auto* factory = dds::DomainParticipantFactory::get_instance();
  using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
  using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
  auto profile = [&](const std::string& name) {
    dds::DomainParticipantQos qos;
    EXPECT_EQ(factory->get_participant_qos_from_profile(name, qos), ReturnCode_t::RETCODE_OK) << name;
    EXPECT_FALSE(qos.transport().use_builtin_transports) << name;
    return qos;
  };
  auto loopback_only = [](const std::shared_ptr<eprosima::fastdds::rtps::TransportDescriptorInterface>& t) {
    const auto* udp = dynamic_cast<const UDPv4TransportDescriptor*>(t.get());
    return udp && udp->interfaceWhiteList.size() == 1 && udp->interfaceWhiteList[0] == "127.0.0.1";
  };
  // one host, the default: loopback UDP only (no shared segment another process writes)
  EXPECT_EQ(ParticipantProfile("shm"), "mimic.loopback");
  const dds::DomainParticipantQos loopback = profile(ParticipantProfile("shm", false));
  ASSERT_EQ(loopback.transport().user_transports.size(), 1u);
  EXPECT_TRUE(loopback_only(loopback.transport().user_transports[0]));
  // one host with shared memory: shared memory, and loopback UDP to the nodes without it
  const dds::DomainParticipantQos shm = profile(ParticipantProfile("shm", true));
  ASSERT_EQ(shm.transport().user_transports.size(), 2u);
  EXPECT_NE(dynamic_cast<SharedMemTransportDescriptor*>(shm.transport().user_transports[0].get()), nullptr);
  EXPECT_TRUE(loopback_only(shm.transport().user_transports[1]));
  // across hosts: UDP on every interface, whatever shared_memory says
  EXPECT_EQ(ParticipantProfile("udp", true), ParticipantProfile("udp", false));
  const dds::DomainParticipantQos udp = profile(ParticipantProfile("udp"));
  ASSERT_EQ(udp.transport().user_transports.size(), 1u);
  const auto* any = dynamic_cast<UDPv4TransportDescriptor*>(udp.transport().user_transports[0].get());
  ASSERT_NE(any, nullptr);
  EXPECT_TRUE(any->interfaceWhiteList.empty());
  EXPECT_THROW(ParticipantProfile("tcp"), DdsError);
}

TEST(QosProfiles, EndpointsUseDataSharingOnlyWithSharedMemory) {
  for (const bool shared : {false, true}) {
    ParticipantOptions o;
    o.domain = 231;
    o.shared_memory = shared;
    o.name = "qos-profiles-test";
    Participant p(o);
    EXPECT_EQ(p.shares_memory(), shared);
    Writer<PlantStateTopic> writer(p);
    Reader<PlantStateTopic> reader(p, [](const PlantStateTopic::Msg&, int64_t) {});
    const auto kind = shared ? dds::DataSharingKind::AUTO : dds::DataSharingKind::OFF;
    EXPECT_EQ(writer.get()->get_qos().data_sharing().kind(), kind) << "shared memory " << shared;
    EXPECT_EQ(reader.get()->get_qos().data_sharing().kind(), kind) << "shared memory " << shared;
  }
  ParticipantOptions udp;
  udp.domain = 231;
  udp.transport = "udp";
  udp.shared_memory = true;  // ignored across hosts
  Participant p(udp);
  EXPECT_FALSE(p.shares_memory());
}

TEST(QosProfiles, StreamsAreBestEffortKeepLastOneWithDeadlineAndLiveliness) {
  Participant p({"shm", kDomain, "", "qos-test"});
  for (const char* profile : {MarkersTopic::kWriterProfile, BodyPoseTopic::kWriterProfile,
                              JointCommandTopic::kWriterProfile, PlantStateTopic::kWriterProfile}) {
    const dds::DataWriterQos w = WriterQos(p, profile);
    EXPECT_EQ(w.reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS) << profile;
    EXPECT_EQ(w.durability().kind, dds::VOLATILE_DURABILITY_QOS);
    EXPECT_EQ(w.history().kind, dds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 1);
    EXPECT_EQ(Ns(w.deadline().period), kDeadlineNs);
    EXPECT_EQ(w.liveliness().kind, dds::AUTOMATIC_LIVELINESS_QOS);
    EXPECT_EQ(Ns(w.liveliness().lease_duration), kLeaseNs);
    EXPECT_LT(Ns(w.liveliness().announcement_period), kLeaseNs);
    EXPECT_EQ(w.data_sharing().kind(), dds::AUTO);
  }
  for (const char* profile : {MarkersTopic::kReaderProfile, BodyPoseTopic::kReaderProfile,
                              JointCommandTopic::kReaderProfile, PlantStateTopic::kReaderProfile}) {
    const dds::DataReaderQos r = ReaderQos(p, profile);
    EXPECT_EQ(r.reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS) << profile;
    EXPECT_EQ(r.history().kind, dds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(r.history().depth, 1);
    EXPECT_EQ(Ns(r.deadline().period), kDeadlineNs);  // = offered: compatible, and noticed within 100 ms
    EXPECT_EQ(r.liveliness().kind, dds::AUTOMATIC_LIVELINESS_QOS);
    EXPECT_EQ(Ns(r.liveliness().lease_duration), kLeaseNs);
    EXPECT_EQ(r.data_sharing().kind(), dds::AUTO);
  }
}

TEST(QosProfiles, AcrossHostsTheChainIsReliableKeepLastOneRepairedAtOnce) {
  Participant p({"udp", kDomain + 2, "", "qos-test"});
  // the hops: reliable over UDP, with the deadline and liveliness of the streams
  for (const char* profile : {WriterProfile<MarkersTopic>("udp"), WriterProfile<BodyPoseTopic>("udp"),
                              WriterProfile<JointCommandTopic>("udp")}) {
    const dds::DataWriterQos w = WriterQos(p, profile);
    EXPECT_EQ(w.reliability().kind, dds::RELIABLE_RELIABILITY_QOS) << profile;
    EXPECT_EQ(Ns(w.reliability().max_blocking_time), 0) << profile;  // a write never waits
    EXPECT_EQ(w.history().kind, dds::KEEP_LAST_HISTORY_QOS);          // newest wins, never a queue
    EXPECT_EQ(w.history().depth, 1);
    EXPECT_EQ(w.durability().kind, dds::VOLATILE_DURABILITY_QOS);
    EXPECT_EQ(Ns(w.deadline().period), kDeadlineNs);
    EXPECT_EQ(Ns(w.liveliness().lease_duration), kLeaseNs);
    // a lost sample is repaired well inside a frame period (10 ms at 96 Hz)
    const auto& times = w.reliable_writer_qos().times;
    EXPECT_LE(Ns(times.heartbeatPeriod), 1'000'000);
    EXPECT_LE(Ns(times.initialHeartbeatDelay), 1'000'000);
    EXPECT_EQ(Ns(times.nackResponseDelay), 0);
  }
  for (const char* profile : {ReaderProfile<MarkersTopic>("udp"), ReaderProfile<BodyPoseTopic>("udp"),
                              ReaderProfile<JointCommandTopic>("udp")}) {
    const dds::DataReaderQos r = ReaderQos(p, profile);
    EXPECT_EQ(r.reliability().kind, dds::RELIABLE_RELIABILITY_QOS) << profile;
    EXPECT_EQ(r.history().kind, dds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(r.history().depth, 1);
    EXPECT_EQ(Ns(r.deadline().period), kDeadlineNs);
    EXPECT_EQ(Ns(r.reliable_reader_qos().times.heartbeatResponseDelay), 0) << profile;
  }
  // the plant's state stays best effort (420 Hz, nobody waits for one), and one host keeps streams
  EXPECT_EQ(WriterQos(p, WriterProfile<PlantStateTopic>("udp")).reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(ReaderQos(p, ReaderProfile<PlantStateTopic>("udp")).reliability().kind, dds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_STREQ(WriterProfile<MarkersTopic>("shm"), MarkersTopic::kWriterProfile);
  EXPECT_STREQ(ReaderProfile<JointCommandTopic>("shm"), JointCommandTopic::kReaderProfile);
}

TEST(QosProfiles, LatencyIsReliableKeepLastNAndModelIsTransientLocal) {
  Participant p({"shm", kDomain + 1, "", "qos-test"});
  const dds::DataWriterQos lw = WriterQos(p, LatencyTopic::kWriterProfile);
  const dds::DataReaderQos lr = ReaderQos(p, LatencyTopic::kReaderProfile);
  EXPECT_EQ(lw.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(lr.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(lw.history().kind, dds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(lw.history().depth, 256);
  EXPECT_EQ(lr.history().depth, 256);
  EXPECT_EQ(Ns(lw.reliable_writer_qos().times.heartbeatPeriod), 100'000'000);  // losses repaired fast

  const dds::DataWriterQos mw = WriterQos(p, ModelTopic::kWriterProfile);
  const dds::DataReaderQos mr = ReaderQos(p, ModelTopic::kReaderProfile);
  EXPECT_EQ(mw.reliability().kind, dds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(mw.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(mr.durability().kind, dds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(mw.history().kind, dds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(mw.history().depth, 1);
}

// Intraprocess delivery is off (participant.h: LoadQosProfiles), whatever a profiles file says:
// a sample written in this process reaches a reader of another participant of it through the
// transport, on a receive thread, not inside the writer's call on the writing thread.
TEST(QosProfiles, ParticipantsOfOneProcessTalkThroughTheirTransport) {
  const std::string file = testing::TempDir() + "/intraprocess_qos.xml";
  std::ofstream(file) << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                      << "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">\n"
                      << "  <library_settings><intraprocess_delivery>FULL</intraprocess_delivery></library_settings>\n"
                      << "</dds>\n";
  LoadQosProfiles(file);
  std::remove(file.c_str());
  EXPECT_EQ(eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings().intraprocess_delivery,
            eprosima::fastrtps::INTRAPROCESS_OFF);

  Participant sender({"shm", kDomain + 3, "", "qos-test-sender"});
  Participant receiver({"shm", kDomain + 3, "", "qos-test-receiver"});
  std::atomic<bool> got{false}, on_writing_thread{false};
  const std::thread::id writing_thread = std::this_thread::get_id();
  Reader<PlantStateTopic> reader(receiver, [&](const msg::PlantState&, int64_t) {
    if (std::this_thread::get_id() == writing_thread) on_writing_thread = true;
    got = true;
  });
  Writer<PlantStateTopic> writer(sender);
  const int64_t deadline = MonotonicNs() + 10 * kNsPerSecond;
  ASSERT_TRUE(writer.WaitForMatch(1, deadline));
  // best effort: written until one arrives
  msg::PlantState state;
  while (!got && MonotonicNs() < deadline) {
    writer.Write(state);
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  ASSERT_TRUE(got);
  EXPECT_FALSE(on_writing_thread) << "delivered inside the write: intraprocess delivery is on";
}

TEST(QosProfiles, MissingOrBrokenFileIsAnErrorNamingIt) {
  try {
    LoadQosProfiles("/nonexistent/qos.xml");
    FAIL() << "no error";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/qos.xml"), std::string::npos) << e.what();
  }
  const std::string broken = testing::TempDir() + "/broken_qos.xml";
  std::ofstream(broken) << "<dds><profiles><participant profile_name=\"x\"><rtps><bogus>";
  try {
    LoadQosProfiles(broken);
    FAIL() << "no error";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find(broken), std::string::npos) << e.what();
  }
  std::remove(broken.c_str());
}

}  // namespace
}  // namespace mimic::nodes
