// Interop with another DDS vendor: mimic-cyclone-subscriber (Eclipse Cyclone DDS, types from idlc over
// the same idl/ files) receives mimic's topics from Fast DDS processes over UDP on loopback, with
// every field equal to what Fast DDS sent. The subscriber prints one canonical line per sample
// (--format values); this test prints the same line from the Fast DDS side and compares them.
//
// Fast DDS uses the udp participant profile of nodes/qos/mimic_qos.xml, restricted to the loopback
// interface (an interfaceWhiteList added to a copy of the file): Cyclone, restricted to loopback by
// tools/cyclone_subscriber/cyclonedds-loopback.xml, only takes locators on its own interfaces.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cinttypes>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <map>
#include <mutex>
#include <sstream>
#include <string_view>

#include <gtest/gtest.h>

#include "nodes/clock.h"
#include "nodes/endpoint.h"
#include "nodes/participant.h"
#include "nodes/topics.h"
#include "tests/integration/process.h"
#include "tests/integration/security_files.h"

namespace mimic::nodes {
namespace {

#ifndef MIMIC_CYCLONE_SUBSCRIBER
#define MIMIC_CYCLONE_SUBSCRIBER ""
#endif

const std::string kSubscriber = MIMIC_CYCLONE_SUBSCRIBER;
const std::string kBin = std::string(MIMIC_BINARY_DIR) + "/bin/";
const std::string kData = std::string(MIMIC_BINARY_DIR) + "/data/synthetic/";
const std::string kCycloneConfig =
    "file://" + std::string(MIMIC_SOURCE_DIR) + "/tools/cyclone_subscriber/cyclonedds-loopback.xml";
constexpr double kWaitSeconds = 60;  // bound on waiting for discovery or samples (a loaded machine)
constexpr long kSamples = 40;        // samples per topic the subscriber must get

// ---- the canonical line of every field, as mimic-cyclone-subscriber --format values prints it

void Put(std::string& s, const char* format, ...) __attribute__((format(printf, 2, 3)));
void Put(std::string& s, const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  s += buf;
}
void PutDoubles(std::string& s, const char* name, const double* v, uint32_t n) {
  Put(s, " %s=", name);
  for (uint32_t i = 0; i < n; ++i) Put(s, i ? ",%.17g" : "%.17g", v[i]);
}
void PutStamps(std::string& s, const msg::StageStamps& t) {
  Put(s, " stamps=%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64 ",%" PRId64, t.capture_ns(),
      t.publish_ns(), t.ik_start_ns(), t.ik_done_ns(), t.limiter_done_ns(), t.plant_receive_ns(), t.plant_apply_ns());
}
uint32_t Joints(uint32_t n) { return std::min<uint32_t>(n, 32); }

std::string Values(const msg::MarkerFrame& m) {
  std::string s;
  Put(s, "markers seq=%" PRIu64 " frame=%" PRIu64 " loop=%" PRIu32 " model_seq=%" PRIu64 " rate_hz=%.17g", m.seq(),
      m.frame(), m.loop(), m.model_seq(), m.rate_hz());
  PutStamps(s, m.stamps());
  Put(s, " num_markers=%" PRIu32, m.num_markers());
  for (uint32_t i = 0; i < std::min<uint32_t>(m.num_markers(), 128); ++i) {
    const auto& k = m.markers()[i];
    Put(s, " m%u=%.17g,%.17g,%.17g,%d,%" PRId64, i, k.p_world()[0], k.p_world()[1], k.p_world()[2],
        k.visible() ? 1 : 0, k.strobe_offset_ns());
  }
  return s;
}
std::string Values(const msg::BodyPose& p) {
  std::string s;
  Put(s, "body_pose seq=%" PRIu64 " source_seq=%" PRIu64, p.seq(), p.source_seq());
  PutStamps(s, p.stamps());
  PutDoubles(s, "r_world_body", p.r_world_body().data(), 3);
  PutDoubles(s, "q_world_body", p.q_world_body().data(), 4);
  PutDoubles(s, "p_world_body", p.p_world_body().data(), 3);
  Put(s, " num_joints=%" PRIu32, p.num_joints());
  PutDoubles(s, "joint_angles", p.joint_angles().data(), Joints(p.num_joints()));
  Put(s, " residual=%.17g,%.17g,%.17g markers_used=%" PRIu32 " iterations=%" PRIu32 " solve_ns=%" PRId64
         " status=%u frames_dropped=%" PRIu64 " flipped=%" PRIu32 " flips=%" PRIu64,
      p.residual_median(), p.residual_rms(), p.residual_max(), p.markers_used(), p.iterations(), p.solve_ns(),
      static_cast<unsigned>(p.status()), p.frames_dropped(), p.flipped(), p.flips());
  return s;
}
std::string Values(const msg::JointCommand& c) {
  std::string s;
  Put(s, "joint_command seq=%" PRIu64 " source_seq=%" PRIu64 " pose_seq=%" PRIu64, c.seq(), c.source_seq(),
      c.pose_seq());
  PutStamps(s, c.stamps());
  Put(s, " period_ns=%" PRId64 " num_joints=%" PRIu32, c.period_ns(), c.num_joints());
  PutDoubles(s, "position", c.position().data(), Joints(c.num_joints()));
  PutDoubles(s, "velocity", c.velocity().data(), Joints(c.num_joints()));
  Put(s, " status=%u saturated=%" PRIu32 " saturations=%" PRIu64, static_cast<unsigned>(c.status()), c.saturated(),
      c.saturations());
  return s;
}
std::string Values(const msg::PlantState& p) {
  std::string s;
  Put(s, "plant_state seq=%" PRIu64 " tick_ns=%" PRId64 " wake_ns=%" PRId64 " sim_time=%.17g command_seq=%" PRIu64
         " source_seq=%" PRIu64,
      p.seq(), p.tick_ns(), p.wake_ns(), p.sim_time(), p.command_seq(), p.source_seq());
  PutStamps(s, p.stamps());
  Put(s, " holding=%d transition=%d transitions=%" PRIu64 " num_joints=%" PRIu32, p.holding() ? 1 : 0,
      p.transition() ? 1 : 0, p.transitions(), p.num_joints());
  const uint32_t n = Joints(p.num_joints());
  PutDoubles(s, "position", p.position().data(), n);
  PutDoubles(s, "velocity", p.velocity().data(), n);
  PutDoubles(s, "torque", p.torque().data(), n);
  PutDoubles(s, "reference", p.reference().data(), n);
  PutDoubles(s, "tracking_error", p.tracking_error().data(), n);
  Put(s, " tracking_error_rms=%.17g missed_deadlines=%" PRIu64 " torque_saturations=%" PRIu64
         " commands_received=%" PRIu64 " commands_clamped=%" PRIu64 " commands_rejected=%" PRIu64,
      p.tracking_error_rms(), p.missed_deadlines(), p.torque_saturations(), p.commands_received(),
      p.commands_clamped(), p.commands_rejected());
  return s;
}
std::string Values(const msg::LatencyRecord& r) {
  std::string s;
  Put(s, "latency seq=%" PRIu64 " source_seq=%" PRIu64 " pose_seq=%" PRIu64 " command_seq=%" PRIu64
         " pd_tick=%" PRIu64 " superseded=%d",
      r.seq(), r.source_seq(), r.pose_seq(), r.command_seq(), r.pd_tick(), r.superseded() ? 1 : 0);
  PutStamps(s, r.stamps());
  return s;
}
std::string Values(const msg::PerformerModel& m) {
  std::string s;
  Put(s, "model seq=%" PRIu64 " stamp_ns=%" PRId64 " name=%s source=%s rate_hz=%.17g num_markers=%" PRIu32 " markers=",
      m.seq(), m.stamp_ns(), m.name().c_str(), m.source().c_str(), m.rate_hz(), m.num_markers());
  for (uint32_t i = 0; i < std::min<uint32_t>(m.num_markers(), 128); ++i) {
    Put(s, i ? ",%s:%d" : "%s:%d", m.markers()[i].name().c_str(), m.markers()[i].part());
  }
  uint64_t hash = 1469598103934665603ull;
  const std::string_view yaml(m.model_yaml().c_str());
  for (unsigned char c : yaml) hash = (hash ^ c) * 1099511628211ull;
  Put(s, " model_yaml_bytes=%zu model_yaml_fnv1a=%016" PRIx64, yaml.size(), hash);
  return s;
}

// The topic ("joint_command") and seq of a values line.
bool Key(const std::string& line, std::string* topic, uint64_t* seq) {
  const size_t space = line.find(' ');
  if (space == std::string::npos || line.compare(space + 1, 4, "seq=") != 0) return false;
  *topic = line.substr(0, space);
  *seq = std::strtoull(line.c_str() + space + 5, nullptr, 10);
  return true;
}

// ---- processes

class CycloneInterop : public ::testing::Test {
 protected:
  // mimic's QoS file with the UDP transport on loopback only, written once per process (Fast DDS
  // keeps the profiles of the first file it loads under these names)
  static void SetUpTestSuite() {
    qos_dir_ = std::filesystem::path(::testing::TempDir()) / ("cyclone_interop_qos_" + std::to_string(getpid()));
    std::filesystem::create_directories(qos_dir_);
    std::ifstream in(DefaultQosFile());
    std::stringstream xml;
    xml << in.rdbuf();
    std::string text = xml.str();
    const std::string udp = "<transport_id>mimic_udp_transport</transport_id>";
    const size_t at = text.find(udp);
    if (at == std::string::npos) return;  // SetUp fails the tests
    text.insert(at + udp.size(), "<interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>");
    qos_ = (qos_dir_ / "mimic_qos_loopback.xml").string();
    std::ofstream(qos_) << text;
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(qos_dir_); }

  void SetUp() override {
    if (kSubscriber.empty()) GTEST_SKIP() << "mimic-cyclone-subscriber not built (Cyclone DDS not installed)";
    ASSERT_FALSE(qos_.empty()) << DefaultQosFile() << " has no mimic_udp_transport";
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("cyclone_interop_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure() && !dir_.empty()) std::filesystem::remove_all(dir_);
  }

  ParticipantOptions Udp(int domain, const std::string& name) const { return {"udp", domain, qos_, name}; }

  std::unique_ptr<Process> Subscriber(int domain, const std::string& topics, long count,
                                      const std::vector<std::string>& extra = {}, const std::string& tag = "cyclone") {
    std::vector<std::string> argv = {kSubscriber, "--domain", std::to_string(domain), "--topics", topics,
                                     "--format", "values", "--count", std::to_string(count), "--duration",
                                     std::to_string(kWaitSeconds)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, std::vector<std::string>{"CYCLONEDDS_URI=" + kCycloneConfig},
                                     (dir_ / (tag + ".log")).string());
  }

  // Waits until the subscriber's output has "# matched <topic> 1" for each topic.
  static bool WaitForMatches(Process& p, const std::vector<std::string>& topics) {
    const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
    while (MonotonicNs() < deadline && !p.Exited()) {
      const std::string out = p.Output();
      bool all = true;
      for (const auto& t : topics) all = all && out.find("# matched " + t + " 1") != std::string::npos;
      if (all) return true;
      SleepUntilNs(MonotonicNs() + 50'000'000);
    }
    return false;
  }

  static inline std::filesystem::path qos_dir_;
  static inline std::string qos_;
  std::filesystem::path dir_;
};

// Samples of every type, with every field set from the seq.
msg::MarkerFrame Markers(uint64_t k) {
  msg::MarkerFrame f;
  f.seq(k);
  f.frame(k % 500);
  f.loop(static_cast<uint32_t>(k / 500));
  f.model_seq(1);
  f.rate_hz(135.0);
  f.stamps().capture_ns(1'000'000'000 + static_cast<int64_t>(k) * 7'407'407);
  f.stamps().publish_ns(f.stamps().capture_ns() + 51'234);
  f.num_markers(41);
  for (uint32_t i = 0; i < 41; ++i) {
    auto& m = f.markers()[i];
    m.visible(i % 9 != 4);
    if (m.visible()) {
      m.p_world({0.01 * i + 1e-7 * static_cast<double>(k), -0.3 + 0.02 * i, 1.0 / (1.0 + i)});
    } else {
      m.p_world({msg::BAD_FLOAT, msg::BAD_FLOAT, msg::BAD_FLOAT});
    }
    m.strobe_offset_ns(-static_cast<int64_t>(40 - i) * 217'391);
  }
  return f;
}
msg::BodyPose Pose(uint64_t k) {
  msg::BodyPose p;
  p.seq(k);
  p.source_seq(k + 3);
  p.stamps(Markers(k + 3).stamps());
  p.stamps().ik_start_ns(p.stamps().publish_ns() + 90'000);
  p.stamps().ik_done_ns(p.stamps().ik_start_ns() + 310'000);
  p.r_world_body({0.1, -0.2, 0.3 + 1e-3 * static_cast<double>(k)});
  p.q_world_body({0.9, 0.1, -0.3, 0.29});
  p.p_world_body({0.01, -0.02, 1.51});
  p.num_joints(30);
  for (int j = 0; j < 30; ++j) p.joint_angles()[j] = std::sin(0.1 * static_cast<double>(k) + j) / 3.0;
  p.residual_median(0.0012);
  p.residual_rms(0.0015);
  p.residual_max(0.004 + 1e-6 * static_cast<double>(k));
  p.markers_used(40);
  p.iterations(static_cast<uint32_t>(3 + k % 11));
  p.solve_ns(300'000 + static_cast<int64_t>(k));
  p.status(k == 0 ? msg::POSE_REINITIALISED : msg::POSE_OK);
  p.frames_dropped(k / 10);
  p.flipped(static_cast<uint32_t>(k % 3) << 10);
  p.flips(k / 7);
  return p;
}
msg::JointCommand Command(uint64_t k) {
  msg::JointCommand c;
  c.seq(k);
  c.source_seq(k + 3);
  c.pose_seq(k);
  c.stamps(Pose(k).stamps());
  c.stamps().limiter_done_ns(c.stamps().ik_done_ns() + 40'000);
  c.period_ns(7'407'407);
  c.num_joints(30);
  for (int j = 0; j < 30; ++j) {
    c.position()[j] = std::cos(0.05 * static_cast<double>(k) - j) / 2.0;
    c.velocity()[j] = -0.5 + 1.0 / (j + 1.0);
  }
  c.status(k % 50 == 49 ? msg::COMMAND_HOLDING : msg::COMMAND_TRACKING);
  c.saturated(static_cast<uint32_t>((k * 2654435761u) & 0x3fffffffu));
  c.saturations(1000 + 3 * k);
  return c;
}
msg::PlantState State(uint64_t k) {
  msg::PlantState s;
  s.seq(k);
  s.tick_ns(2'000'000'000 + static_cast<int64_t>(k) * 2'380'952);
  s.wake_ns(s.tick_ns() + 12'345);
  s.sim_time(static_cast<double>(k) / 420.0);
  s.command_seq(k / 3);
  s.source_seq(k / 3 + 3);
  s.stamps(Command(k / 3).stamps());
  s.stamps().plant_receive_ns(s.stamps().limiter_done_ns() + 80'000);
  s.stamps().plant_apply_ns(s.stamps().plant_receive_ns() + 1'900'000);
  s.holding(k % 7 == 0);
  s.transition(k % 5 == 1);
  s.transitions(k / 5 + 11);
  s.num_joints(30);
  for (int j = 0; j < 30; ++j) {
    s.position()[j] = 0.01 * j - 1e-4 * static_cast<double>(k);
    s.velocity()[j] = 0.2 - 0.01 * j;
    s.torque()[j] = 30.0 * std::sin(j + 0.01 * static_cast<double>(k));
    s.reference()[j] = s.position()[j] + 1e-3;
    s.tracking_error()[j] = 1e-3;
  }
  s.tracking_error_rms(1e-3);
  s.missed_deadlines(k / 100);
  s.torque_saturations(k / 50);
  s.commands_received(k / 3);
  s.commands_clamped(0);
  s.commands_rejected(k / 11);
  return s;
}
msg::LatencyRecord Latency(uint64_t k) {
  msg::LatencyRecord r;
  r.seq(k);
  r.source_seq(k + 3);
  r.pose_seq(k);
  r.command_seq(k);
  r.pd_tick(3 * k + 1);
  r.superseded(k % 13 == 0);
  r.stamps(State(3 * k).stamps());
  return r;
}
msg::PerformerModel Model() {
  msg::PerformerModel m;
  m.seq(1);
  m.stamp_ns(123'456'789);
  m.name("interop performer");
  m.source("/data/performer.yaml");
  m.rate_hz(135.0);
  m.num_markers(41);
  for (uint32_t i = 0; i < 41; ++i) {
    m.markers()[i].name("MARKER_" + std::to_string(i));
    m.markers()[i].part(static_cast<int16_t>(i % 16) - 1);
  }
  std::string yaml;
  for (int i = 0; i < 5000; ++i) yaml += "line " + std::to_string(i) + ": value\n";  // ~80 kB: fragmented
  m.model_yaml(yaml);
  return m;
}

const std::vector<std::string> kAllTopics = {"markers", "body_pose", "joint_command", "plant_state", "latency",
                                             "model"};

// Every line the subscriber printed equals the line of the sample with its seq that Fast DDS sent;
// returns the number of samples per topic.
std::map<std::string, long> CheckLines(const Process& p, const std::map<std::string, std::map<uint64_t, std::string>>& sent) {
  std::map<std::string, long> counts;
  for (const std::string& line : p.Lines()) {
    if (line.empty() || line[0] == '#') continue;
    std::string topic;
    uint64_t seq = 0;
    if (!Key(line, &topic, &seq)) {
      ADD_FAILURE() << "not a values line: " << line.substr(0, 200);
      continue;
    }
    const auto t = sent.find(topic);
    if (t == sent.end()) {
      ADD_FAILURE() << "a topic not subscribed: " << topic;
      continue;
    }
    const auto s = t->second.find(seq);
    if (s == t->second.end()) {
      ADD_FAILURE() << topic << " seq " << seq << " was never sent";
      continue;
    }
    EXPECT_EQ(line, s->second) << topic << " seq " << seq;
    ++counts[topic];
  }
  return counts;
}

TEST_F(CycloneInterop, EveryTopicFromAFastDdsWriterArrivesWithEveryFieldEqual) {
  constexpr int kDomain = 80;
  Participant participant(Udp(kDomain, "interop-writer"));
  Writer<MarkersTopic> markers(participant);
  Writer<BodyPoseTopic> poses(participant);
  Writer<JointCommandTopic> commands(participant);
  Writer<PlantStateTopic> states(participant);
  Writer<LatencyTopic> latency(participant);
  Writer<ModelTopic> model(participant);
  std::map<std::string, std::map<uint64_t, std::string>> sent;
  // the model before the subscriber exists: transient local brings it to the late joiner
  const msg::PerformerModel m = Model();
  ASSERT_TRUE(model.Write(m));
  sent["model"][m.seq()] = Values(m);

  auto sub = Subscriber(kDomain, "markers,body_pose,joint_command,plant_state,latency,model", kSamples);
  ASSERT_TRUE(WaitForMatches(*sub, kAllTopics)) << sub->Output();
  // best-effort streams: keep publishing until the subscriber has its samples of every topic
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  for (uint64_t k = 0; !sub->Exited() && MonotonicNs() < deadline; ++k) {
    const auto f = Markers(k);
    const auto p = Pose(k);
    const auto c = Command(k);
    const auto s = State(k);
    const auto r = Latency(k);
    sent["markers"][k] = Values(f);
    sent["body_pose"][k] = Values(p);
    sent["joint_command"][k] = Values(c);
    sent["plant_state"][k] = Values(s);
    sent["latency"][k] = Values(r);
    markers.Write(f);
    poses.Write(p);
    commands.Write(c);
    states.Write(s);
    latency.Write(r);
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  ASSERT_TRUE(sub->Exited()) << "no " << kSamples << " samples of every topic within " << kWaitSeconds << " s:\n"
                             << sub->Output().substr(0, 4000);
  EXPECT_EQ(sub->status(), 0);
  const auto counts = CheckLines(*sub, sent);
  for (const auto& t : kAllTopics) {
    EXPECT_GE(counts.count(t) ? counts.at(t) : 0, t == "model" ? 1 : kSamples) << t;
  }
}

TEST_F(CycloneInterop, TheRunningPipelineOverUdpArrivesAsFastDdsDeliversIt) {
  constexpr int kDomain = 81;
  ASSERT_EQ(access((kData + "performer.yaml").c_str(), R_OK), 0) << "the build generates " << kData;
  // a Fast DDS subscriber in this process: what it receives is what Cyclone must print
  Participant participant(Udp(kDomain, "interop-reader"));
  std::mutex mutex;
  std::map<std::string, std::map<uint64_t, std::string>> fast;
  auto keep = [&](const std::string& topic, uint64_t seq, std::string line) {
    std::lock_guard<std::mutex> lock(mutex);
    fast[topic][seq] = std::move(line);
  };
  Reader<MarkersTopic> markers(participant, [&](const msg::MarkerFrame& f, int64_t) { keep("markers", f.seq(), Values(f)); });
  Reader<JointCommandTopic> commands(participant,
                                     [&](const msg::JointCommand& c, int64_t) { keep("joint_command", c.seq(), Values(c)); });
  Reader<LatencyTopic> latency(participant, [&](const msg::LatencyRecord& r, int64_t) { keep("latency", r.seq(), Values(r)); });
  Reader<ModelTopic> model(participant, [&](const msg::PerformerModel& m, int64_t) { keep("model", m.seq(), Values(m)); });

  // the pipeline's processes over UDP, the subscriber first (the replayer waits for a subscriber)
  const std::vector<std::string> env = {"MIMIC_QOS_FILE=" + qos_};
  const std::vector<std::string> dds = {"--domain", std::to_string(kDomain), "--transport", "udp"};
  auto node = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), kBin + "mimic-" + name);
    args.insert(args.end(), dds.begin(), dds.end());
    return std::make_unique<Process>(args, env, (dir_ / (name + ".log")).string());
  };
  auto sub = Subscriber(kDomain, "markers,joint_command,latency,model", 4 * kSamples);
  auto plant = node("plant", {"--rt-priority", "0", "--status-period", "0"});
  auto limiter = node("limiter", {"--status-period", "0"});
  auto ik = node("ik", {"--model", kData + "performer.yaml", "--strobe-correction", "--rt-priority", "0",
                        "--status-period", "0"});
  auto replayer = node("replayer", {"--trial", kData + "dance.c3d", "--model", kData + "performer.yaml", "--loop",
                                    "--wait", "20", "--noise-mm", "0.2", "--occlusion", "0.02", "--rt-priority", "0",
                                    "--status-period", "0"});
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds + 10);
  while (!sub->Exited() && MonotonicNs() < deadline) SleepUntilNs(MonotonicNs() + 100'000'000);
  ASSERT_TRUE(sub->Exited()) << "Cyclone did not get " << 4 * kSamples << " samples of every topic:\n"
                             << sub->Output().substr(0, 4000) << "\nreplayer: " << replayer->Output();
  EXPECT_EQ(sub->status(), 0);
  SleepUntilNs(MonotonicNs() + 200'000'000);  // the Fast DDS reader gets the last ones too
  for (auto* p : {replayer.get(), ik.get(), limiter.get(), plant.get()}) p->Stop();

  // for every sample both received, every field equal; both best effort on the streams, so each may
  // miss a few the other got
  std::lock_guard<std::mutex> lock(mutex);
  std::map<std::string, long> common;
  for (const std::string& line : sub->Lines()) {
    std::string topic;
    uint64_t seq = 0;
    if (line.empty() || line[0] == '#' || !Key(line, &topic, &seq)) continue;
    const auto it = fast[topic].find(seq);
    if (it == fast[topic].end()) continue;
    EXPECT_EQ(line, it->second) << topic << " seq " << seq;
    ++common[topic];
  }
  EXPECT_GE(common["markers"], 3 * kSamples);
  EXPECT_GE(common["joint_command"], 3 * kSamples);
  EXPECT_GE(common["latency"], 3 * kSamples);
  EXPECT_EQ(common["model"], 1);
}

// DDS Security (tools/security): a Cyclone DDS subscriber without a certificate, on the domain of a
// secure set, matches nothing and receives nothing, while a Fast DDS reader with a certificate of the
// set gets the same writers' samples all along.
TEST_F(CycloneInterop, AnUnauthenticatedCycloneSubscriberGetsNothingFromASecureSet) {
  constexpr int kDomain = 83;
  const std::string security = (dir_ / "security").string();
  ASSERT_TRUE(MakeSecurityFiles(security)) << "tools/security/make_certs.sh failed: see " << security << ".log";
  auto secure = [&](const std::string& identity) {
    ParticipantOptions o = Udp(kDomain, identity);
    o.security_dir = security;
    return o;
  };
  Participant limiter(secure("mimic-limiter"));
  Participant replayer(secure("mimic-replayer"));
  Participant observer(secure("mimic-observer"));
  Writer<JointCommandTopic> commands(limiter);
  Writer<MarkersTopic> markers(replayer);
  std::atomic<long> observed{0};
  Reader<JointCommandTopic> reader(observer, [&](const msg::JointCommand&, int64_t) { observed.fetch_add(1); });
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + SecondsToNs(kWaitSeconds)));

  // the subscriber runs for a fixed time (nothing to wait for when nothing may come); the writers
  // publish all along, and the authorised reader must get plenty meanwhile
  auto sub = Subscriber(kDomain, "markers,joint_command", 1, {"--duration", "8"});
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  for (uint64_t k = 0; !sub->Exited() && MonotonicNs() < deadline; ++k) {
    commands.Write(Command(k));
    markers.Write(Markers(k));
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  ASSERT_TRUE(sub->Exited()) << sub->Output().substr(0, 4000);
  const std::string out = sub->Output();
  EXPECT_NE(out.find("# subscribed mimic/joint_command"), std::string::npos) << out;
  EXPECT_EQ(out.find("# matched"), std::string::npos) << out;
  EXPECT_NE(out.find("# received joint_command 0"), std::string::npos) << out;
  EXPECT_NE(out.find("# received markers 0"), std::string::npos) << out;
  EXPECT_GE(observed.load(), kSamples) << "the secure set itself did not talk";
}

// And a Cyclone DDS subscriber with a certificate of the set (mimic-observer: it may read every
// topic) and Cyclone's own DDS Security plugins gets the secure set's samples, every field equal.
TEST_F(CycloneInterop, AnAuthenticatedCycloneSubscriberGetsTheSecureSetsSamples) {
#ifndef MIMIC_CYCLONE_SECURITY_PLUGINS
  GTEST_SKIP() << "Cyclone DDS's security plugins (libdds_security_*.so) not found at configure time";
#else
  constexpr int kDomain = 84;
  const std::string security = (dir_ / "security").string();
  ASSERT_TRUE(MakeSecurityFiles(security)) << "tools/security/make_certs.sh failed: see " << security << ".log";
  // Cyclone's security configuration, beside the loopback one
  const std::string plugins = MIMIC_CYCLONE_SECURITY_PLUGINS;
  const std::string id = security + "/mimic-observer/";
  const std::filesystem::path config = dir_ / "cyclonedds-security.xml";
  std::ofstream(config) << "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><Security>"
                        << "<Authentication><Library path=\"" << plugins << "/libdds_security_auth.so\" "
                        << "initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\"/>"
                        << "<IdentityCA>file:" << security << "/ca.cert.pem</IdentityCA>"
                        << "<IdentityCertificate>file:" << id << "cert.pem</IdentityCertificate>"
                        << "<PrivateKey>file:" << id << "key.pem</PrivateKey></Authentication>"
                        << "<AccessControl><Library path=\"" << plugins << "/libdds_security_ac.so\" "
                        << "initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\"/>"
                        << "<PermissionsCA>file:" << security << "/ca.cert.pem</PermissionsCA>"
                        << "<Governance>file:" << security << "/governance.p7s</Governance>"
                        << "<Permissions>file:" << id << "permissions.p7s</Permissions></AccessControl>"
                        << "<Cryptographic><Library path=\"" << plugins << "/libdds_security_crypto.so\" "
                        << "initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\"/></Cryptographic>"
                        << "</Security></Domain></CycloneDDS>\n";
  auto secure = [&](const std::string& identity) {
    ParticipantOptions o = Udp(kDomain, identity);
    o.security_dir = security;
    return o;
  };
  Participant replayer(secure("mimic-replayer"));
  Writer<MarkersTopic> markers(replayer);
  std::vector<std::string> argv = {kSubscriber, "--domain", std::to_string(kDomain), "--topics", "markers",
                                   "--format", "values", "--count", std::to_string(kSamples), "--duration",
                                   std::to_string(kWaitSeconds)};
  Process sub(argv, {"CYCLONEDDS_URI=" + kCycloneConfig + ",file://" + config.string()},
              (dir_ / "cyclone_secure.log").string());
  ASSERT_TRUE(WaitForMatches(sub, {"markers"})) << sub.Output().substr(0, 4000);
  std::map<std::string, std::map<uint64_t, std::string>> sent;
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  for (uint64_t k = 0; !sub.Exited() && MonotonicNs() < deadline; ++k) {
    const auto f = Markers(k);
    sent["markers"][k] = Values(f);
    markers.Write(f);
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  ASSERT_TRUE(sub.Exited()) << "no " << kSamples << " samples of each topic within " << kWaitSeconds << " s:\n"
                            << sub.Output().substr(0, 4000);
  EXPECT_EQ(sub.status(), 0);
  const auto counts = CheckLines(sub, sent);
  EXPECT_GE(counts.count("markers") ? counts.at("markers") : 0, kSamples);
#endif
}

TEST(TopicNaming, Ros2NamesAreRos2sMangling) {
  EXPECT_EQ(DdsTopicName("mimic/joint_command", true), "rt/mimic/joint_command");
  EXPECT_EQ(DdsTopicName("mimic/joint_command", false), "mimic/joint_command");
  EXPECT_EQ(DdsTypeName("mimic_msgs::msg::JointCommand", true), "mimic_msgs::msg::dds_::JointCommand_");
  EXPECT_EQ(DdsTypeName("mimic_msgs::msg::JointCommand", false), "mimic_msgs::msg::JointCommand");
  const char* saved = std::getenv("MIMIC_ROS2_NAMES");
  const std::string keep = saved ? saved : "";
  setenv("MIMIC_ROS2_NAMES", "1", 1);
  EXPECT_TRUE(Ros2NamesFromEnvironment());
  setenv("MIMIC_ROS2_NAMES", "off", 1);
  EXPECT_FALSE(Ros2NamesFromEnvironment());
  setenv("MIMIC_ROS2_NAMES", "sometimes", 1);
  EXPECT_THROW(Ros2NamesFromEnvironment(), DdsError);
  if (saved) {
    setenv("MIMIC_ROS2_NAMES", keep.c_str(), 1);
  } else {
    unsetenv("MIMIC_ROS2_NAMES");
  }
}

TEST_F(CycloneInterop, Ros2NamesReachACycloneSubscriberUsingThemAndOnlyIt) {
  constexpr int kDomain = 82;
  ASSERT_EQ(access((kData + "performer.yaml").c_str(), R_OK), 0) << "the build generates " << kData;
  ParticipantOptions options = Udp(kDomain, "interop-ros2");
  options.naming = TopicNaming::kRos2;
  Participant participant(options);
  ASSERT_TRUE(participant.ros2_names());
  Writer<JointCommandTopic> commands(participant);
  Writer<LatencyTopic> latency(participant);
  EXPECT_EQ(std::string(participant.topic<JointCommandTopic>()->get_name()), "rt/mimic/joint_command");
  EXPECT_EQ(std::string(participant.topic<JointCommandTopic>()->get_type_name()),
            "mimic_msgs::msg::dds_::JointCommand_");
  // a Fast DDS reader with ROS 2 names, for the replayer's markers
  std::mutex mutex;
  std::map<std::string, std::map<uint64_t, std::string>> fast;
  Reader<MarkersTopic> markers(participant, [&](const msg::MarkerFrame& f, int64_t) {
    std::lock_guard<std::mutex> lock(mutex);
    fast["markers"][f.seq()] = Values(f);
  });

  // a real node with ROS 2 names from the environment, the subscribers with and without them
  auto ros2 = Subscriber(kDomain, "joint_command,latency,markers,model", kSamples, {"--ros2-names"}, "ros2");
  auto plain = Subscriber(kDomain, "joint_command,latency,markers,model", 1, {}, "plain");
  Process replayer({kBin + "mimic-replayer", "--trial", kData + "dance.c3d", "--model", kData + "performer.yaml",
                    "--loop", "--wait", "20", "--rt-priority", "0", "--status-period", "0", "--domain",
                    std::to_string(kDomain), "--transport", "udp"},
                   {"MIMIC_QOS_FILE=" + qos_, "MIMIC_ROS2_NAMES=1"}, (dir_ / "replayer.log").string());
  ASSERT_TRUE(WaitForMatches(*ros2, {"joint_command", "latency"})) << ros2->Output();
  std::map<std::string, std::map<uint64_t, std::string>> sent;
  const int64_t deadline = MonotonicNs() + SecondsToNs(kWaitSeconds);
  for (uint64_t k = 0; !ros2->Exited() && MonotonicNs() < deadline; ++k) {
    const auto c = Command(k);
    const auto r = Latency(k);
    sent["joint_command"][k] = Values(c);
    sent["latency"][k] = Values(r);
    commands.Write(c);
    latency.Write(r);
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }
  ASSERT_TRUE(ros2->Exited()) << "the ROS 2 named subscriber did not get its samples:\n"
                              << ros2->Output().substr(0, 4000);
  EXPECT_EQ(ros2->status(), 0);
  replayer.Stop();
  plain->Stop();

  const std::string out = ros2->Output();
  EXPECT_NE(out.find("# subscribed rt/mimic/joint_command type mimic_msgs::msg::dds_::JointCommand_"),
            std::string::npos);
  EXPECT_NE(out.find("# subscribed rt/mimic/markers type mimic_msgs::msg::dds_::MarkerFrame_"), std::string::npos);
  std::map<std::string, long> counts;
  {
    std::lock_guard<std::mutex> lock(mutex);
    for (const std::string& line : ros2->Lines()) {
      std::string topic;
      uint64_t seq = 0;
      if (line.empty() || line[0] == '#' || !Key(line, &topic, &seq)) continue;
      ++counts[topic];
      if (topic == "markers") {
        const auto it = fast["markers"].find(seq);
        if (it != fast["markers"].end()) {
          EXPECT_EQ(line, it->second) << "markers seq " << seq;
        }
      } else if (topic != "model") {
        ASSERT_TRUE(sent[topic].count(seq)) << topic << " seq " << seq << " never sent";
        EXPECT_EQ(line, sent[topic][seq]) << topic << " seq " << seq;
      }
    }
    EXPECT_FALSE(fast["markers"].empty()) << "the Fast DDS reader with ROS 2 names got no markers";
  }
  EXPECT_GE(counts["joint_command"], kSamples);
  EXPECT_GE(counts["latency"], kSamples);
  EXPECT_GE(counts["markers"], kSamples);
  EXPECT_EQ(counts["model"], 1);
  // mimic's own names are gone from the wire: the subscriber using them matched nothing
  const std::string plain_out = plain->Output();
  EXPECT_EQ(plain_out.find("# matched"), std::string::npos) << plain_out;
  EXPECT_NE(plain_out.find("# received joint_command 0"), std::string::npos) << plain_out;
}

}  // namespace
}  // namespace mimic::nodes
