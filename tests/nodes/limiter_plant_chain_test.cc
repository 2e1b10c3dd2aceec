// The limiter and the plant node classes chained over DDS in one process, fed body poses of a smooth
// motion at an OPTOTRAK rate: every pose commanded or counted by the limiter as dropped, every latency
// record of the plant arriving with every stage in order, no command outside DB's limits, and the
// plant tracking well inside the integration test's 2 deg. The threads run as tools/launch.sh runs
// the nodes (SCHED_FIFO: the PD loop highest, then the limiter, then DDS and the pose source) where
// that is permitted, so that a loaded host delays them no more than it would delay the nodes.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <thread>

#include <gtest/gtest.h>

#include "nodes/limiter_node.h"
#include "nodes/plant_node.h"
#include "nodes/realtime.h"

namespace mimic::nodes {
namespace {

constexpr int kDomain = 53;
constexpr double kRate = 4600.0 / 34.0;  // 32 markers on a Certus
constexpr int64_t kTimeoutNs = 10 * kNsPerSecond;
constexpr double kDeg = M_PI / 180.0;

TEST(LimiterPlantChain, PosesToLatencyRecords) {
  // before any participant: the DDS threads inherit the policy (as the nodes' --rt-priority does)
  const std::string realtime = EnterRealtime(50);
  if (!realtime.empty()) std::printf("normal scheduling (%s)\n", realtime.c_str());
  const KinematicModel db = KinematicModel::Db();
  const int n = db.num_joints();
  LimiterNodeConfig lc;
  lc.node.dds = {"shm", kDomain, "", "limiter"};
  lc.node.status_period = 0;
  lc.node.duration = 60;
  PlantNodeConfig pc;
  pc.node.dds = {"shm", kDomain, "", "plant"};
  pc.node.status_period = 0;
  pc.node.duration = 60;
  pc.rt_priority = realtime.empty() ? 80 : 0;
  LimiterNode limiter(db, lc);
  PlantNode plant(db, pc);

  Participant test({"shm", kDomain, "", "test"});
  auto records = std::make_unique<HandoverQueue<msg::LatencyRecord, 1024>>();
  auto states = std::make_unique<HandoverQueue<msg::PlantState, 4096>>();
  auto commands = std::make_unique<HandoverQueue<msg::JointCommand, 2048>>();
  Reader<LatencyTopic> record_reader(test, [&](const msg::LatencyRecord& r, int64_t) { records->Push(r); });
  Reader<PlantStateTopic> state_reader(test, [&](const msg::PlantState& s, int64_t) { states->Push(s); });
  Reader<JointCommandTopic> command_reader(test, [&](const msg::JointCommand& c, int64_t) { commands->Push(c); });
  Writer<BodyPoseTopic> poses(test);
  std::thread limiter_thread([&] {
    if (realtime.empty()) EnterRealtime(60);
    limiter.Run();
  });
  std::thread plant_thread([&] { plant.Run(); });
  ASSERT_TRUE(poses.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(plant.command_reader().WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  ASSERT_TRUE(record_reader.WaitForMatch(1, MonotonicNs() + kTimeoutNs));
  // and the plant's side: a volatile writer never sends a reader what it wrote before matching it
  ASSERT_TRUE(plant.latency_writer().WaitForMatch(1, MonotonicNs() + kTimeoutNs));

  // 3 s of a smooth motion of every mocap joint, on absolute deadlines
  const int64_t period_ns = static_cast<int64_t>(1e9 / kRate);
  const int frames = static_cast<int>(3.0 * kRate);
  std::vector<double> q(n);
  const int64_t start = MonotonicNs();
  for (int k = 0; k < frames; ++k) {
    const int64_t capture = start + k * period_ns;
    SleepUntilNs(capture);
    const double t = k / kRate;
    for (int j = 0; j < n; ++j) {
      const Joint& jt = db.joint(j);
      const double mid = 0.5 * (jt.lower + jt.upper), amp = 0.2 * (jt.upper - jt.lower);
      q[j] = jt.mocap ? mid + amp * std::sin(2 * M_PI * (0.3 + 0.02 * j) * t) : 0.0;
    }
    msg::BodyPose p;
    p.seq(static_cast<uint64_t>(k));
    p.source_seq(static_cast<uint64_t>(k));
    p.stamps().capture_ns(capture);
    p.stamps().publish_ns(capture);
    p.stamps().ik_start_ns(MonotonicNs());
    p.stamps().ik_done_ns(MonotonicNs());
    p.num_joints(static_cast<uint32_t>(n));
    std::copy(q.begin(), q.end(), p.joint_angles().begin());
    poses.Write(p);
  }
  SleepUntilNs(MonotonicNs() + 300'000'000);
  RequestStop();
  limiter_thread.join();
  plant_thread.join();
  ClearStopRequest();
  // reliable: every record the plant wrote arrives (a lost one is repaired by the next heartbeat)
  const int64_t deadline = MonotonicNs() + kTimeoutNs;
  while (record_reader.received() < plant.latency_records() && MonotonicNs() < deadline) {
    SleepUntilNs(MonotonicNs() + 10'000'000);
  }

  // every command inside DB's limits
  size_t n_commands = 0;
  while (const msg::JointCommand* c = commands->Front()) {
    for (int j = 0; j < n; ++j) {
      ASSERT_GE(c->position()[j], db.joint(j).lower);
      ASSERT_LE(c->position()[j], db.joint(j).upper);
    }
    ++n_commands;
    commands->Pop();
  }
  // every pose was tracked, or counted: dropped (overwritten in the limiter's newest-pose slot or
  // lost on the way), rejected, out of order, or after its last
  const LimiterCore& lim = limiter.core();
  const uint64_t tracked = lim.commands() - lim.held_commands();
  const uint64_t after_last = static_cast<uint64_t>(frames) - 1 - lim.last_pose_seq();
  EXPECT_EQ(lim.first_pose_seq(), 0u);
  EXPECT_EQ(tracked + lim.dropped() + lim.rejected() + lim.out_of_order() + after_last, static_cast<uint64_t>(frames))
      << lim.Summary("limiter");
  EXPECT_GT(tracked, 0u);
  EXPECT_LE(n_commands, lim.commands());

  // a record per pose, stages in order
  std::set<uint64_t> frames_recorded;
  std::vector<int64_t> end_to_end, transport;
  while (const msg::LatencyRecord* r = records->Front()) {
    const msg::StageStamps& s = r->stamps();
    EXPECT_LE(s.capture_ns(), s.publish_ns());
    EXPECT_LE(s.publish_ns(), s.ik_start_ns());
    EXPECT_LE(s.ik_start_ns(), s.ik_done_ns());
    EXPECT_LE(s.ik_done_ns(), s.limiter_done_ns());
    EXPECT_LE(s.limiter_done_ns(), s.plant_receive_ns());
    EXPECT_LE(s.plant_receive_ns(), s.plant_apply_ns());
    frames_recorded.insert(r->source_seq());
    end_to_end.push_back(s.plant_apply_ns() - s.capture_ns());
    transport.push_back(s.plant_receive_ns() - s.ik_done_ns());
    records->Pop();
  }
  // a record for every command the plant applied (reliable: all arrive), each of a tracked pose
  EXPECT_EQ(record_reader.received(), plant.latency_records());
  EXPECT_LE(frames_recorded.size(), tracked);
  EXPECT_GT(frames_recorded.size(), 0u);
  std::printf("%d poses: %llu tracked, %llu dropped by the limiter, %zu recorded at the plant; plant missed %lld of "
              "%lld deadlines\n",
              frames, static_cast<unsigned long long>(tracked), static_cast<unsigned long long>(lim.dropped()),
              frames_recorded.size(), static_cast<long long>(plant.missed_deadlines()),
              static_cast<long long>(plant.ticks()));

  // tracking after the first second
  double sum = 0.0;
  long count = 0;
  while (const msg::PlantState* s = states->Front()) {
    if (s->sim_time() > 1.0 && !s->holding()) {
      sum += s->tracking_error_rms() * s->tracking_error_rms();
      ++count;
    }
    states->Pop();
  }
  ASSERT_GT(count, 0);
  const double rms = std::sqrt(sum / count);
  EXPECT_LT(rms, 1.0 * kDeg);
  std::sort(end_to_end.begin(), end_to_end.end());
  std::sort(transport.begin(), transport.end());
  if (!end_to_end.empty()) {
    RecordProperty("end_to_end_median_ms", std::to_string(end_to_end[end_to_end.size() / 2] * 1e-6));
    RecordProperty("ik_done_to_plant_receive_median_ms", std::to_string(transport[transport.size() / 2] * 1e-6));
  }
  RecordProperty("tracking_rms_deg", std::to_string(rms / kDeg));
  RecordProperty("records", std::to_string(frames_recorded.size()) + " of " + std::to_string(frames));
}

}  // namespace
}  // namespace mimic::nodes
