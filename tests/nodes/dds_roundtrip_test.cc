// Real Fast DDS participants in one process, over shared memory and over UDP loopback: samples arrive
// intact, a late joiner gets the model, and a reader notices a writer that went silent.
#include <thread>

#include <gtest/gtest.h>

#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/newest_slot.h"
#include "nodes/topics.h"

namespace mimic::nodes {
namespace {

constexpr int64_t kMatchTimeoutNs = 10 * kNsPerSecond;
constexpr int64_t kReceiveTimeoutNs = 5 * kNsPerSecond;

msg::MarkerFrame MakeFrame(uint64_t seq) {
  msg::MarkerFrame f;
  f.seq(seq);
  f.frame(seq * 2);
  f.rate_hz(135.0);
  f.stamps().capture_ns(MonotonicNs());
  f.num_markers(40);
  for (uint32_t i = 0; i < 40; ++i) {
    msg::Marker& m = f.markers()[i];
    m.p_world({0.001 * i, -0.002 * i, 1.0 + 1e-6 * static_cast<double>(seq)});
    m.visible(i % 7 != 0);
    m.strobe_offset_ns(static_cast<int64_t>(i) * 217'391);
  }
  return f;
}

// Publishes frames one at a time and checks each arrives whole.
void RoundTrip(const std::string& transport, int domain) {
  Participant a({transport, domain, "", "writer"});
  Participant b({transport, domain, "", "reader"});
  NewestSlot<msg::MarkerFrame> slot;
  Reader<MarkersTopic> reader(b, [&](const msg::MarkerFrame& f, int64_t) { slot.Put(f); });
  Writer<MarkersTopic> writer(a);
  ASSERT_TRUE(writer.WaitForMatch(1, MonotonicNs() + kMatchTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kMatchTimeoutNs));
  for (uint64_t seq = 1; seq <= 20; ++seq) {
    const msg::MarkerFrame sent = MakeFrame(seq);
    const msg::MarkerFrame* got = nullptr;
    const int64_t deadline = MonotonicNs() + kReceiveTimeoutNs;
    // best effort: resend until it arrives (a sample sent before the match settles may be lost)
    while (!got && MonotonicNs() < deadline) {
      ASSERT_TRUE(writer.Write(sent));
      slot.WaitUntil(MonotonicNs() + 20'000'000);
      got = slot.TakeNewest();
    }
    ASSERT_NE(got, nullptr) << transport << " frame " << seq;
    EXPECT_TRUE(*got == sent) << transport << " frame " << seq << " arrived changed";
  }
  EXPECT_EQ(writer.failed(), 0u);
}

TEST(DdsRoundTrip, MarkerFramesOverSharedMemory) { RoundTrip("shm", 42); }
TEST(DdsRoundTrip, MarkerFramesOverUdp) { RoundTrip("udp", 43); }

TEST(DdsRoundTrip, LateJoinerGetsTheModel) {
  Participant a({"shm", 44, "", "replayer"});
  Writer<ModelTopic> writer(a);
  msg::PerformerModel model;
  model.seq(3);
  model.name("synthetic performer");
  model.num_markers(2);
  model.markers()[0].name("LSHO");
  model.markers()[1].name("RSHO");
  model.markers()[0].part(0);
  model.markers()[1].part(-1);
  model.model_yaml(std::string(200000, 'y'));  // a large model file: fragmented on the way
  ASSERT_TRUE(writer.Write(model));

  // the reader's participant starts after the model was published
  Participant b({"shm", 44, "", "late"});
  NewestSlot<msg::PerformerModel> slot;
  Reader<ModelTopic> reader(b, [&](const msg::PerformerModel& m, int64_t) { slot.Put(m); });
  const msg::PerformerModel* got = nullptr;
  const int64_t deadline = MonotonicNs() + kMatchTimeoutNs;
  while (!got && MonotonicNs() < deadline) {
    slot.WaitUntil(MonotonicNs() + 50'000'000);
    got = slot.TakeNewest();
  }
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->seq(), model.seq());
  EXPECT_EQ(got->name(), model.name());
  EXPECT_EQ(got->markers()[1].name(), "RSHO");
  EXPECT_EQ(got->markers()[1].part(), -1);
  EXPECT_EQ(got->model_yaml().size(), model.model_yaml().size());
  EXPECT_TRUE(*got == model);
}

TEST(DdsRoundTrip, ReaderNoticesAWriterThatWentSilent) {
  Participant a({"shm", 45, "", "writer"});
  Participant b({"shm", 45, "", "reader"});
  NewestSlot<msg::JointCommand> slot;
  Reader<JointCommandTopic> reader(b, [&](const msg::JointCommand& c, int64_t) { slot.Put(c); });
  Writer<JointCommandTopic> writer(a);
  ASSERT_TRUE(writer.WaitForMatch(1, MonotonicNs() + kMatchTimeoutNs));
  ASSERT_TRUE(reader.WaitForMatch(1, MonotonicNs() + kMatchTimeoutNs));
  msg::JointCommand c;
  // stream at 200 Hz for a while: far inside the 100 ms deadline
  for (int i = 0; i < 60; ++i) {
    c.seq(static_cast<uint64_t>(i));
    writer.Write(c);
    SleepUntilNs(MonotonicNs() + 5'000'000);
  }
  ASSERT_GT(reader.received(), 0u);
  const uint64_t missed_while_streaming = reader.deadlines_missed();
  // then silence: the reader's deadline fires, and the writer's (each on its own timer thread: wait
  // for both)
  const int64_t deadline = MonotonicNs() + kReceiveTimeoutNs;
  while ((reader.deadlines_missed() == missed_while_streaming || writer.deadlines_missed() == 0) &&
         MonotonicNs() < deadline) {
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  EXPECT_GT(reader.deadlines_missed(), missed_while_streaming);
  EXPECT_GT(writer.deadlines_missed(), 0u);  // and the writer knows it offered nothing
  RecordProperty("deadlines_missed_while_streaming", std::to_string(missed_while_streaming));
}

}  // namespace
}  // namespace mimic::nodes
