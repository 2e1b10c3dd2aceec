// mimic-plant's node class over real DDS: joint commands in; plant states and one latency record per
// tracking command applied out, every stage stamp in order, torques inside DB's effort limits.
#include "nodes/plant_node.h"

#include <algorithm>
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
  // both sides of each match (discovery is not symmetric: a writer sends nothing to a reader it
  // has not matched yet, and a volatile writer never sends it what it wrote before)
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(node.command_reader().WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(record_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(node.latency_writer().WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(state_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // the plant's first command (its numbering starts there: gaps after it are counted lost), sent
  // again only if best effort lost it; a late copy would be a duplicate (stale)
  msg::JointCommand c;
  c.num_joints(static_cast<uint32_t>(n));
  c.period_ns(kPeriodNs);
  int copies = 0;
  auto send = [&](uint64_t seq, bool tracking) {
    const int64_t now = MonotonicNs();
    c.seq(seq);
    c.source_seq(seq + 7);
    c.pose_seq(seq + 3);
    c.status(tracking ? msg::COMMAND_TRACKING : msg::COMMAND_HOLDING);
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
    return now;
  };
  for (const int64_t deadline = MonotonicNs() + kTimeoutNs; node.commands_received() < 1 && MonotonicNs() < deadline;) {
    const int64_t sent = send(0, false);
    ++copies;
    while (node.commands_received() < 1 && MonotonicNs() < std::min(deadline, sent + kNsPerSecond)) {
      SleepUntilNs(MonotonicNs() + 1'000'000);
    }
  }
  ASSERT_GE(node.commands_received(), 1u);

  // two seconds of a smooth motion of the arms and the waist, then held commands until the plant
  // has taken the last one written (a newer one follows when best effort lost it)
  const int shoulder = db.JointIndex("l_shoulder_abd"), elbow = db.JointIndex("r_elbow");
  const int waist = db.JointIndex("waist_yaw");
  constexpr uint64_t kTracking = 240, kHeld = 50;  // 0.4 s held: settled
  std::set<uint64_t> tracking_seqs;
  uint64_t seq = 1;
  for (uint64_t k = 0; k < kTracking + kHeld; ++k, ++seq) {
    const double t = static_cast<double>(k) * kPeriodNs * 1e-9;
    const bool tracking = k < kTracking;
    if (tracking) {
      c.position()[shoulder] = 0.6 * (1 - std::cos(2.0 * t));
      c.position()[elbow] = 0.5 * (1 - std::cos(3.0 * t));
      c.position()[waist] = 0.2 * std::sin(1.5 * t);
      tracking_seqs.insert(seq);
    }
    SleepUntilNs(send(seq, tracking) + kPeriodNs);
  }
  uint64_t last = seq - 1;
  for (const int64_t deadline = MonotonicNs() + kTimeoutNs; node.last_command_seq() != last && MonotonicNs() < deadline;) {
    const int64_t due = MonotonicNs() + 20 * kPeriodNs;
    while (node.last_command_seq() != last && MonotonicNs() < due) SleepUntilNs(MonotonicNs() + 1'000'000);
    if (node.last_command_seq() != last) send(last = seq++, false);
  }
  ASSERT_EQ(node.last_command_seq(), last);
  RequestStop();
  run.join();
  ClearStopRequest();
  // reliable: every record the plant wrote arrives (a lost one is repaired by the next heartbeat)
  const int64_t deadline = MonotonicNs() + kTimeoutNs;
  while (record_reader.received() < node.latency_records() && MonotonicNs() < deadline) {
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }

  // every command written reached the plant or is counted lost (a gap in its numbers); only the
  // first command's extra copies, if any came, are duplicates
  const uint64_t written = last + 1;
  EXPECT_EQ(node.commands_rejected(), node.commands_stale());
  EXPECT_LE(node.commands_stale(), static_cast<uint64_t>(copies - 1));
  EXPECT_EQ(node.commands_received() - node.commands_stale() + node.commands_lost(), written)
      << node.Summary();

  // one latency record per tracking command that reached the plant, none for the held ones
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
  EXPECT_EQ(node.latency_records(), count);
  // the tracking commands without a record are among those lost, and every command taken beyond
  // the recorded ones is a held one
  EXPECT_LE(tracking_seqs.size() - count, node.commands_lost()) << node.Summary();
  EXPECT_LE(node.commands_received() - node.commands_stale() - count, written - tracking_seqs.size())
      << node.Summary();
  EXPECT_GT(count, 0u);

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


// A second participant on the domain writes joint commands too (numbered from 10^9, with NaN and
// absurd targets), between the limiter's: the plant follows the limiter, the writer it heard first,
// rejects and counts every foreign command, and its counters stay sane.
TEST(PlantNode, RejectsAndCountsAForeignWritersCommands) {
  constexpr int kDomain = 77;
  const KinematicModel db = KinematicModel::Db();
  const int n = db.num_joints();
  PlantNodeConfig config;
  config.node.dds = {"shm", kDomain, "", "plant-under-test"};
  config.node.status_period = 0;
  config.node.duration = 30.0;
  config.rt_priority = 0;
  config.plant.hold_timeout = 5.0;  // a loaded machine's pause in the limiter never hands over
  PlantNode node(db, config);
  Participant limiter({"shm", kDomain, "", "limiter"});
  Participant outsider({"shm", kDomain, "", "outsider"});
  Writer<JointCommandTopic> commands(limiter);
  Writer<JointCommandTopic> foreign(outsider);
  auto states = std::make_unique<HandoverQueue<msg::PlantState, 4096>>();
  Reader<PlantStateTopic> state_reader(limiter, [&](const msg::PlantState& s, int64_t) { states->Push(s); });
  std::thread run([&] { node.Run(); });
  // both sides of each match (the first test)
  ASSERT_TRUE(commands.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(foreign.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(node.command_reader().WaitForMatch(2, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(state_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(node.state_writer().WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  const int elbow = db.JointIndex("r_elbow");
  auto command = [&](uint64_t seq, double q) {
    msg::JointCommand c;
    c.num_joints(static_cast<uint32_t>(n));
    c.period_ns(kPeriodNs);
    c.seq(seq);
    c.status(msg::COMMAND_TRACKING);
    c.position()[elbow] = q;
    c.stamps().capture_ns(MonotonicNs());
    return c;
  };
  // the limiter first, until the plant has its command (sent again only if best effort lost it;
  // a late copy would be a duplicate: stale)
  int copies = 0;
  for (const int64_t deadline = MonotonicNs() + kTimeoutNs; node.commands_received() < 1 && MonotonicNs() < deadline;) {
    commands.Write(command(0, 0.2));
    ++copies;
    const int64_t due = std::min(deadline, MonotonicNs() + kNsPerSecond);
    while (node.commands_received() < 1 && MonotonicNs() < due) SleepUntilNs(MonotonicNs() + 1'000'000);
  }
  ASSERT_EQ(node.commands_received(), 1u);
  // then both, until the plant has taken the limiter's last command (a newer one follows when best
  // effort lost it) and made its latency record
  constexpr uint64_t kCommands = 240;
  uint64_t seq = 1, foreign_written = 0;
  for (; seq < kCommands; ++seq) {
    commands.Write(command(seq, 0.2));
    msg::JointCommand f = command(1'000'000'000ull + seq, seq % 3 == 0 ? std::nan("") : seq % 3 == 1 ? 1e9 : 1.5);
    foreign.Write(f);
    ++foreign_written;
    SleepUntilNs(MonotonicNs() + kPeriodNs);
  }
  uint64_t last = seq - 1;
  for (const int64_t deadline = MonotonicNs() + kTimeoutNs; node.last_command_seq() != last && MonotonicNs() < deadline;) {
    const int64_t due = MonotonicNs() + 20 * kPeriodNs;
    while (node.last_command_seq() != last && MonotonicNs() < due) SleepUntilNs(MonotonicNs() + 1'000'000);
    if (node.last_command_seq() != last) commands.Write(command(last = seq++, 0.2));
  }
  ASSERT_EQ(node.last_command_seq(), last);
  auto taken = [&] { return node.commands_received() - node.commands_rejected(); };  // the limiter's applied
  for (const int64_t deadline = MonotonicNs() + kTimeoutNs; node.latency_records() < taken() && MonotonicNs() < deadline;) {
    SleepUntilNs(MonotonicNs() + 1'000'000);
  }
  RequestStop();
  run.join();
  ClearStopRequest();

  // every command that reached the plant is the limiter's and taken, or rejected: the outsider's as
  // foreign, only the first command's extra copies (if any came) as stale, none as invalid
  EXPECT_GT(node.commands_foreign(), 0u);
  EXPECT_LE(node.commands_foreign(), foreign_written);
  EXPECT_EQ(node.commands_invalid(), 0u);
  EXPECT_LE(node.commands_stale(), static_cast<uint64_t>(copies - 1));
  EXPECT_EQ(node.commands_rejected(), node.commands_foreign() + node.commands_stale());
  // every command of the limiter reached the plant or is counted lost (a gap in its numbers); the
  // foreign numbers (10^9 on) count for nothing
  EXPECT_EQ(taken() + node.commands_lost(), last + 1) << node.Summary();
  EXPECT_EQ(node.latency_records(), taken()) << node.Summary();  // all tracking
  const std::string summary = node.Summary();
  EXPECT_NE(summary.find(std::to_string(node.commands_foreign()) + " foreign"), std::string::npos) << summary;
  size_t n_states = 0;
  uint64_t last_rejected = 0;
  while (const msg::PlantState* s = states->Front()) {
    ASSERT_LE(s->command_seq(), last);
    ASSERT_TRUE(std::isfinite(s->reference()[elbow]));
    ASSERT_LE(s->reference()[elbow], 0.2 + 0.01);  // the playout's overshoot of a step (5 %), not 1.5
    last_rejected = s->commands_rejected();
    ++n_states;
    states->Pop();
  }
  EXPECT_GT(n_states, 100u);
  EXPECT_GT(last_rejected, 0u);
}

}  // namespace
}  // namespace mimic::nodes
