// mimic-plant's node class over real DDS: joint commands in; plant states and one latency record per
// tracking command applied out, every stage stamp in order, torques inside DB's effort limits.
#include "nodes/plant_node.h"

#include <cmath>
#include <memory>
#include <set>
#include <thread>

#include <gtest/gtest.h>

namespace mimic::nodes {
namespace {

constexpr int64_t kPeriodNs = 8'333'333;  // 120 Hz
constexpr int64_t kTimeoutNs = 10 * kNsPerSecond;
constexpr double kDeg = M_PI / 180.0;

TEST(PlantNode, AppliesCommandsAndRecordsTheirLatency) {
  constexpr int kDomain = 52;
  const KinematicModel db = KinematicModel::Db();
  const int n = db.num_joints();
  PlantNodeConfig config;
  config.node.dds = {"shm", kDomain, "", "plant-under-test"};
  config.node.status_period = 0;
  config.node.duration = 30.0;  // a bound; the test stops it
  config.rt_priority = 0;       // tests share the machine
  config.state_every = 4;
  PlantNode node(db, config);

  Participant test({"shm", kDomain, "", "test"});
  auto records = std::make_unique<HandoverQueue<msg::LatencyRecord, 1024>>();
  auto states = std::make_unique<HandoverQueue<msg::PlantState, 2048>>();
  Reader<LatencyTopic> record_reader(test, [&](const msg::LatencyRecord& r, int64_t) { records->Push(r); });
  Reader<PlantStateTopic> state_reader(test, [&](const msg::PlantState& s, int64_t) { states->Push(s); });
  Writer<JointCommandTopic> commands(test);
  std::thread run([&] { node.Run(); });
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(record_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(state_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // two seconds of a smooth motion of the arms and the waist, then held commands
  const int shoulder = db.JointIndex("l_shoulder_abd"), elbow = db.JointIndex("r_elbow");
  const int waist = db.JointIndex("waist_yaw");
  std::set<uint64_t> tracking_seqs, held_seqs;
  msg::JointCommand c;
  c.num_joints(static_cast<uint32_t>(n));
  c.period_ns(kPeriodNs);
  uint64_t seq = 0;
  for (int k = 0; k < 240 + 20; ++k, ++seq) {
    const double t = k * kPeriodNs * 1e-9;
    const bool tracking = k < 240;
    if (tracking) {
      c.position()[shoulder] = 0.6 * (1 - std::cos(2.0 * t));
      c.position()[elbow] = 0.5 * (1 - std::cos(3.0 * t));
      c.position()[waist] = 0.2 * std::sin(1.5 * t);
    }
    c.seq(seq);
    c.source_seq(seq + 7);
    c.pose_seq(seq + 3);
    c.status(tracking ? msg::COMMAND_TRACKING : msg::COMMAND_HOLDING);
    const int64_t now = MonotonicNs();
    msg::StageStamps s;
    if (tracking) {
      s.capture_ns(now - 1'000'000);
      s.publish_ns(now - 950'000);
      s.ik_start_ns(now - 900'000);
      s.ik_done_ns(now - 200'000);
    }
    s.limiter_done_ns(now);
    c.stamps(s);
    commands.Write(c);
    (tracking ? tracking_seqs : held_seqs).insert(seq);
    SleepUntilNs(now + kPeriodNs);
  }
  SleepUntilNs(MonotonicNs() + 200'000'000);
  RequestStop();
  run.join();
  ClearStopRequest();
  // reliable: every record the plant wrote arrives (a lost one is repaired by the next heartbeat)
  const int64_t deadline = MonotonicNs() + kTimeoutNs;
  while (record_reader.received() < node.latency_records() && MonotonicNs() < deadline) {
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }

  // a latency record for (nearly) every tracking command, none for the held ones
  size_t count = 0, superseded = 0;
  std::set<uint64_t> recorded;
  while (const msg::LatencyRecord* r = records->Front()) {
    const msg::StageStamps& s = r->stamps();
    EXPECT_TRUE(tracking_seqs.count(r->command_seq())) << "record for command " << r->command_seq();
    EXPECT_EQ(r->source_seq(), r->command_seq() + 7);
    EXPECT_EQ(r->pose_seq(), r->command_seq() + 3);
    EXPECT_LE(s.capture_ns(), s.publish_ns());
    EXPECT_LE(s.publish_ns(), s.ik_start_ns());
    EXPECT_LE(s.ik_start_ns(), s.ik_done_ns());
    EXPECT_LE(s.ik_done_ns(), s.limiter_done_ns());
    EXPECT_LE(s.limiter_done_ns(), s.plant_receive_ns());
    EXPECT_LE(s.plant_receive_ns(), s.plant_apply_ns());
    EXPECT_GT(s.capture_ns(), 0);
    recorded.insert(r->command_seq());
    superseded += r->superseded();
    ++count;
    records->Pop();
  }
  EXPECT_EQ(recorded.size(), count);  // one record per command
  EXPECT_GE(count, tracking_seqs.size() * 95 / 100);
  EXPECT_EQ(node.latency_records(), count);
  EXPECT_GE(node.commands_received(), (tracking_seqs.size() + held_seqs.size()) * 95 / 100);

  // the states: torques inside the effort limits, the reference followed
  size_t n_states = 0;
  double last_rms = 1.0;
  while (const msg::PlantState* s = states->Front()) {
    for (int j = 0; j < n; ++j) {
      ASSERT_LE(std::abs(s->torque()[j]), db.joint(j).effort) << db.joint(j).name;
      ASSERT_GE(s->reference()[j], db.joint(j).lower);
      ASSERT_LE(s->reference()[j], db.joint(j).upper);
    }
    EXPECT_EQ(s->seq() % 4, 0u);  // decimated
    last_rms = s->tracking_error_rms();
    ++n_states;
    states->Pop();
  }
  EXPECT_GT(n_states, 100u);
  EXPECT_LT(last_rms, 0.1 * kDeg);  // holding at the end: settled
  RecordProperty("latency_records", std::to_string(count));
  RecordProperty("superseded", std::to_string(superseded));
  RecordProperty("missed_deadlines", std::to_string(node.missed_deadlines()));
}

}  // namespace
}  // namespace mimic::nodes
