// The dashboard's data logic without DDS: sequence tracking through losses, reordering and publisher
// restarts; rates; stage latencies and where they come from; node liveliness; what the screen shows.
#include <cmath>

#include <gtest/gtest.h>

#include "tools/dashboard_model.h"
#include "tools/dashboard_render.h"

namespace mimic::tools {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kS = 1'000'000'000;
constexpr double kRateTolerance = 1e-6;

TEST(SeqTracker, CountsGapsAsLostAndLateArrivalsAsOutOfOrder) {
  SeqTracker t;
  EXPECT_EQ(t.Observe(10), SeqTracker::Event::kFirst);  // joining a running publisher is not a loss
  EXPECT_EQ(t.Observe(11), SeqTracker::Event::kInOrder);
  EXPECT_EQ(t.Observe(15), SeqTracker::Event::kGap);
  EXPECT_EQ(t.dropped(), 3u);  // 12, 13, 14
  EXPECT_EQ(t.Observe(13), SeqTracker::Event::kOutOfOrder);
  EXPECT_EQ(t.dropped(), 2u);  // 13 came after all
  EXPECT_EQ(t.out_of_order(), 1u);
  EXPECT_EQ(t.Observe(15), SeqTracker::Event::kDuplicate);
  EXPECT_EQ(t.duplicates(), 1u);
  EXPECT_EQ(t.restarts(), 0u);
}

TEST(SeqTracker, RecognisesRestarts) {
  SeqTracker t;
  for (uint64_t s = 0; s < 500; ++s) t.Observe(s);
  EXPECT_EQ(t.Observe(0), SeqTracker::Event::kRestart);  // a new publisher starts at 0
  EXPECT_EQ(t.Observe(1), SeqTracker::Event::kInOrder);
  for (uint64_t s = 2; s < 300; ++s) t.Observe(s);
  // its first samples lost: far below the highest is a restart too
  EXPECT_EQ(t.Observe(3), SeqTracker::Event::kRestart);
  EXPECT_EQ(t.restarts(), 2u);
  EXPECT_EQ(t.dropped(), 0u);
  EXPECT_EQ(t.out_of_order(), 0u);
  // close below the highest, but the writer was lost in between: a restart, not reordering
  for (uint64_t s = 4; s < 20; ++s) t.Observe(s);
  t.WriterLost();
  EXPECT_EQ(t.Observe(5), SeqTracker::Event::kRestart);
  EXPECT_EQ(t.restarts(), 3u);
  EXPECT_EQ(t.out_of_order(), 0u);
}

msg::StageStamps Stamps(int64_t capture, int64_t step) {
  msg::StageStamps s;
  s.capture_ns(capture);
  s.publish_ns(capture + step);
  s.ik_start_ns(capture + 2 * step);
  s.ik_done_ns(capture + 3 * step);
  s.limiter_done_ns(capture + 4 * step);
  s.plant_receive_ns(capture + 5 * step);
  s.plant_apply_ns(capture + 6 * step);
  return s;
}

TEST(StageDurations, EveryStageFromItsTwoStampsAndNoneForUnsetStamps) {
  const auto d = StageDurations(Stamps(1000 * kMs, kMs));
  for (int st = 0; st < 6; ++st) {
    ASSERT_TRUE(d[st].has_value()) << kStageNames[st];
    EXPECT_EQ(*d[st], kMs) << kStageNames[st];
  }
  EXPECT_EQ(*d[static_cast<int>(Stage::kEndToEnd)], 6 * kMs);
  msg::StageStamps partial = Stamps(1000 * kMs, kMs);
  partial.plant_receive_ns(0);
  partial.plant_apply_ns(0);
  const auto p = StageDurations(partial);
  EXPECT_TRUE(p[static_cast<int>(Stage::kIkToLimiter)].has_value());
  EXPECT_FALSE(p[static_cast<int>(Stage::kLimiterToPlant)].has_value());
  EXPECT_FALSE(p[static_cast<int>(Stage::kReceiveToApply)].has_value());
  EXPECT_FALSE(p[static_cast<int>(Stage::kEndToEnd)].has_value());
}

TEST(Summarise, NearestRankPercentiles) {
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  const Summary s = Summarise(v);
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.p50, 50);
  EXPECT_EQ(s.p99, 99);
  EXPECT_EQ(s.max, 100);
  EXPECT_EQ(s.count, 100u);
  std::vector<double> empty;
  EXPECT_FALSE(Summarise(empty).valid);
}

// A steady pipeline fed into the model: 100 Hz frames through every stage, plant at 400 Hz.
class DashboardModelTest : public ::testing::Test {
 protected:
  static constexpr int64_t kStart = 100 * kS;
  DashboardModel model{10.0, {"waist_pitch", "waist_roll", "waist_yaw"}, kStart};

  void Feed(uint64_t first_seq, int frames, int64_t t0, bool with_latency = true) {
    for (int k = 0; k < frames; ++k) {
      const int64_t t = t0 + k * 10 * kMs;
      const uint64_t seq = first_seq + static_cast<uint64_t>(k);
      msg::MarkerFrame f;
      f.seq(seq);
      f.num_markers(4);
      f.markers()[0].visible(true);
      f.markers()[1].visible(true);
      f.markers()[2].visible(true);
      f.stamps(Stamps(t, kMs));
      f.stamps().ik_start_ns(0);
      f.stamps().ik_done_ns(0);
      f.stamps().limiter_done_ns(0);
      f.stamps().plant_receive_ns(0);
      f.stamps().plant_apply_ns(0);
      model.OnMarkers(f, t + 1 * kMs);
      msg::BodyPose p;
      p.seq(seq);
      p.iterations(7);
      p.residual_median(0.002);
      p.solve_ns(kMs);
      p.status(seq == first_seq ? msg::POSE_REINITIALISED : msg::POSE_OK);
      p.flips(seq / 100);  // the ik's cumulative count: one flip every 100 poses
      p.markers_used(3);
      p.stamps(Stamps(t, kMs));
      p.stamps().limiter_done_ns(0);
      p.stamps().plant_receive_ns(0);
      p.stamps().plant_apply_ns(0);
      model.OnBodyPose(p, t + 3 * kMs);
      msg::JointCommand c;
      c.seq(seq);
      c.status(msg::COMMAND_TRACKING);
      c.saturated(0b101);
      c.saturations(40 + seq);
      c.stamps(Stamps(t, kMs));
      c.stamps().plant_receive_ns(0);
      c.stamps().plant_apply_ns(0);
      model.OnJointCommand(c, t + 4 * kMs);
      for (int i = 0; i < 4; ++i) {
        msg::PlantState s;
        s.seq(seq * 4 + static_cast<uint64_t>(i));
        s.tracking_error_rms(0.01);
        s.missed_deadlines(2);
        s.commands_rejected(7);
        model.OnPlantState(s, t + 5 * kMs + i * 2500000);
      }
      if (with_latency) {
        msg::LatencyRecord r;
        r.seq(seq);
        r.stamps(Stamps(t, kMs));
        model.OnLatency(r, t + 6 * kMs);
      }
    }
  }
  void AllAlive(int n) {
    for (int i = 0; i < kNumStreams; ++i) model.SetWriters(static_cast<Stream>(i), n, n);
  }
};

TEST_F(DashboardModelTest, RatesLatenciesAndCountersOfASteadyPipeline) {
  AllAlive(1);
  Feed(0, 300, kStart);  // 3 s
  const int64_t now = kStart + 300 * 10 * kMs;
  const DashboardView v = model.Snapshot(now);
  EXPECT_NEAR(v.streams[static_cast<int>(Stream::kMarkers)].rate_hz, 100.0, kRateTolerance);
  EXPECT_NEAR(v.streams[static_cast<int>(Stream::kPlantState)].rate_hz, 400.0, kRateTolerance);
  for (const auto& s : v.streams) {
    EXPECT_EQ(s.dropped, 0u) << s.topic;
    EXPECT_EQ(s.restarts, 0u) << s.topic;
  }
  for (int st = 0; st < kNumStages; ++st) {
    const auto& stage = v.stages[st];
    ASSERT_TRUE(stage.ns.valid) << kStageNames[st];
    EXPECT_STREQ(stage.source, "mimic/latency") << kStageNames[st];
    const double expected = st == static_cast<int>(Stage::kEndToEnd) ? 6 * kMs : kMs;
    EXPECT_EQ(stage.ns.p50, expected);
    EXPECT_EQ(stage.ns.max, expected);
    EXPECT_EQ(stage.history.size(), 3u);  // the seconds 100, 101, 102 are closed
  }
  EXPECT_EQ(v.ik.reinitialisations, 1u);
  EXPECT_EQ(v.ik.flips, 2u);  // of the newest pose, seq 299
  EXPECT_EQ(v.ik.iterations.p50, 7);
  EXPECT_DOUBLE_EQ(v.ik.residual_median_m.p50, 0.002);
  EXPECT_EQ(v.limiter.saturations, 40u + 299u);
  EXPECT_EQ(v.limiter.saturated_now, 2);
  EXPECT_EQ(v.limiter.saturated_names, "waist_pitch,waist_yaw");
  EXPECT_EQ(v.limiter.status, msg::COMMAND_TRACKING);
  EXPECT_EQ(v.plant.missed_deadlines, 2u);
  EXPECT_EQ(v.plant.commands_rejected, 7u);  // commands the plant did not apply (foreign, invalid)
  bool shown = false;
  std::string plant_line;
  RenderOptions wide;
  wide.cols = 300;
  wide.rows = 60;
  for (const auto& l : RenderScreen(v, wide)) {
    if (l.rfind("plant ", 0) == 0) plant_line = l;
    shown = shown || l.find("| rejected 7 |") != std::string::npos;
  }
  EXPECT_TRUE(shown) << plant_line;
  EXPECT_EQ(v.markers_visible, 3u);
  for (const auto& n : v.nodes) EXPECT_EQ(n.state, NodeState::kAlive) << n.name;
}

TEST_F(DashboardModelTest, ANodeWhoseClockIsOffIsFlaggedWithTheStagesItStamps) {
  AllAlive(1);
  Feed(0, 100, kStart);
  // round trips to each node (nodes/clock_probe.h), 0.2 ms each way; the plant's clock is 20 ms ahead
  const std::array<std::pair<const char*, int64_t>, 4> nodes = {
      {{"mimic-replayer", 0}, {"mimic-ik", 30'000}, {"mimic-limiter", -40'000}, {"mimic-plant", 20 * kMs}}};
  int64_t t1 = kStart + 2 * kS;
  for (int round = 0; round < 3; ++round, t1 += kS) {
    for (const auto& [name, offset] : nodes) {
      msg::ClockProbe ping;
      ping.requester(1);
      ping.seq(static_cast<uint64_t>(round));
      ping.t1_ns(t1);
      const int64_t arrive = t1 + 200'000;
      msg::ClockProbe pong;
      const int64_t responder_now = arrive + 10'000 + offset;  // the fake offset, injected
      ASSERT_TRUE(nodes::AnswerPing(ping, arrive + offset, name, [&] { return responder_now; }, pong));
      model.OnClockPong(pong, arrive + 10'000 + 200'000);
    }
  }
  const DashboardView v = model.Snapshot(kStart + 6 * kS);
  ASSERT_EQ(v.clocks.size(), 4u);
  for (const auto& c : v.clocks) {
    const bool plant = c.name == "mimic-plant";
    EXPECT_EQ(c.flagged, plant) << c.name;
    EXPECT_EQ(c.round_trip_ns, 400'000) << c.name;
    if (plant) {
      EXPECT_EQ(c.offset_ns, 20 * kMs);
    }
  }
  // the stages that end on the plant's clock and start on another's measure the clocks
  EXPECT_EQ(v.stages[static_cast<int>(Stage::kLimiterToPlant)].clock_skew_ns, 20 * kMs + 40'000);
  EXPECT_EQ(v.stages[static_cast<int>(Stage::kEndToEnd)].clock_skew_ns, 20 * kMs);
  EXPECT_EQ(v.stages[static_cast<int>(Stage::kReceiveToApply)].clock_skew_ns, 0);  // both on the plant
  EXPECT_EQ(v.stages[static_cast<int>(Stage::kIkToLimiter)].clock_skew_ns, 0);     // 70 us apart: within
  RenderOptions opts;
  opts.cols = 200;
  opts.rows = 60;
  std::string screen;
  for (const auto& line : RenderScreen(v, opts)) screen += line + "\n";
  EXPECT_NE(screen.find("plant +20.00 ms (rtt 0.40) OFFSET"), std::string::npos) << screen;
  EXPECT_NE(screen.find("CLOCKS +20.0 ms apart"), std::string::npos) << screen;
  EXPECT_NE(SummaryLine(v).find("CLOCK mimic-plant offset +20.0 ms"), std::string::npos) << SummaryLine(v);
}

TEST_F(DashboardModelTest, WithoutAPlantStagesComeFromUpstreamTopics) {
  AllAlive(1);
  Feed(0, 100, kStart, /*with_latency=*/false);
  const DashboardView v = model.Snapshot(kStart + kS);
  // joint commands carry the stamps up to the limiter; the plant's stages have no source
  EXPECT_STREQ(v.stages[static_cast<int>(Stage::kCapturePublish)].source, "mimic/joint_command");
  EXPECT_STREQ(v.stages[static_cast<int>(Stage::kIkToLimiter)].source, "mimic/joint_command");
  EXPECT_EQ(v.stages[static_cast<int>(Stage::kIkToLimiter)].ns.p50, kMs);
  EXPECT_FALSE(v.stages[static_cast<int>(Stage::kLimiterToPlant)].ns.valid);
  EXPECT_FALSE(v.stages[static_cast<int>(Stage::kEndToEnd)].ns.valid);
}

TEST_F(DashboardModelTest, ANodeWhoseSamplesArriveIsAliveBeforeItsLivelinessIsReported) {
  // samples of every stream, but no liveliness callback yet (it lags on a loaded host)
  Feed(0, 100, kStart);
  const int64_t last_rx = kStart + 99 * 10 * kMs;  // Feed: 100 Hz
  DashboardView v = model.Snapshot(last_rx + kS / 2);
  for (const auto& n : v.nodes) EXPECT_EQ(n.state, NodeState::kAlive) << n.name;
  // silent longer than kNodeSampleAliveNs, still no liveliness: gone, not "not seen"
  v = model.Snapshot(last_rx + DashboardModel::kNodeSampleAliveNs + 20 * kMs);
  for (const auto& n : v.nodes) EXPECT_EQ(n.state, NodeState::kGone) << n.name;
}

TEST_F(DashboardModelTest, ANodeThatDiesIsGoneAndCountedBackAfterARestart) {
  AllAlive(1);
  Feed(0, 200, kStart);
  model.Snapshot(kStart + 2 * kS);
  // the ik dies: its writer loses liveliness
  model.SetWriters(Stream::kBodyPose, 0, 1);
  DashboardView v = model.Snapshot(kStart + 4 * kS);
  EXPECT_EQ(v.nodes[1].state, NodeState::kGone);
  EXPECT_STREQ(v.nodes[1].name, "ik");
  EXPECT_EQ(v.nodes[0].state, NodeState::kAlive);
  EXPECT_EQ(v.streams[static_cast<int>(Stream::kBodyPose)].rate_hz, 0.0);  // silent for 2 s

  // it comes back and numbers its poses from 0 again
  model.SetWriters(Stream::kBodyPose, 1, 1);
  msg::BodyPose p;
  p.seq(0);
  model.OnBodyPose(p, kStart + 5 * kS);
  v = model.Snapshot(kStart + 5 * kS);
  EXPECT_EQ(v.nodes[1].state, NodeState::kAlive);
  EXPECT_EQ(v.nodes[1].restarts, 1u);
  EXPECT_EQ(v.streams[static_cast<int>(Stream::kBodyPose)].restarts, 1u);
  EXPECT_EQ(v.streams[static_cast<int>(Stream::kBodyPose)].dropped, 0u);
}

TEST_F(DashboardModelTest, HoldingCommandsShowTheHold) {
  AllAlive(1);
  Feed(0, 10, kStart);
  msg::JointCommand hold;
  hold.seq(10);
  hold.status(msg::COMMAND_HOLDING);
  model.OnJointCommand(hold, kStart + kS);
  const DashboardView v = model.Snapshot(kStart + kS);
  EXPECT_EQ(v.limiter.status, msg::COMMAND_HOLDING);
  EXPECT_EQ(v.limiter.hold_commands, 1u);
  const auto lines = RenderScreen(v, RenderOptions{});
  bool shown = false;
  for (const auto& l : lines) shown = shown || l.find("limiter  HOLDING") != std::string::npos;
  EXPECT_TRUE(shown);
}

TEST_F(DashboardModelTest, TransitionCommandsShowTheTransitionAndAddNoLatency) {
  AllAlive(1);
  msg::JointCommand c;
  c.seq(0);
  c.status(msg::COMMAND_TRANSITION);
  c.stamps(Stamps(kStart, kMs));  // whatever it carries, a planned sample is no frame's latency
  model.OnJointCommand(c, kStart + 10 * kMs);
  const DashboardView v = model.Snapshot(kStart + kS);
  EXPECT_EQ(v.limiter.status, msg::COMMAND_TRANSITION);
  EXPECT_EQ(v.limiter.transition_commands, 1u);
  EXPECT_FALSE(v.stages[static_cast<int>(Stage::kIkToLimiter)].ns.valid);
  bool shown = false;
  for (const auto& l : RenderScreen(v, RenderOptions{})) shown = shown || l.find("limiter  TRANSITION") != std::string::npos;
  EXPECT_TRUE(shown);
  // the plant's own flag: the robot is in the transition
  msg::PlantState s;
  s.transition(true);
  s.transitions(3);
  model.OnPlantState(s, kStart + 20 * kMs);
  const DashboardView w = model.Snapshot(kStart + kS);
  EXPECT_TRUE(w.plant.transition);
  bool plant_shown = false;
  for (const auto& l : RenderScreen(w, RenderOptions{})) {
    plant_shown = plant_shown || l.find("plant    TRANSITION | transitions 3") != std::string::npos;
  }
  EXPECT_TRUE(plant_shown);
}

TEST_F(DashboardModelTest, ScreenHasNoEmptyFieldOnceEverythingArrivedAndFitsTheTerminal) {
  model.SetWriters(Stream::kModel, 1, 1);
  msg::PerformerModel m;
  m.name("synthetic");
  m.num_markers(4);
  model.OnModel(m, kStart);
  AllAlive(1);
  Feed(0, 300, kStart);
  msg::ClockProbe pong;  // a node's answer to a clock ping
  pong.t1_ns(kStart + kS);
  pong.t2_ns(kStart + kS + 100'000);
  pong.t3_ns(kStart + kS + 110'000);
  pong.responder("mimic-plant");
  model.OnClockPong(pong, kStart + kS + 210'000);
  RenderOptions opts;
  opts.cols = 200;
  opts.rows = 60;
  const auto full = RenderScreen(model.Snapshot(kStart + 3 * kS), opts);
  for (const auto& l : full) EXPECT_EQ(l.find("--"), std::string::npos) << l;

  opts.cols = 70;
  opts.rows = 12;
  const auto small = RenderScreen(model.Snapshot(kStart + 3 * kS), opts);
  EXPECT_EQ(small.size(), 12u);
  for (const auto& l : small) EXPECT_LE(DisplayWidth(l), 70u) << l;

  // before anything arrived, values show as "--"
  DashboardModel empty(10.0, {}, kStart);
  const auto blank = RenderScreen(empty.Snapshot(kStart), RenderOptions{});
  bool dashes = false;
  for (const auto& l : blank) dashes = dashes || l.find("--") != std::string::npos;
  EXPECT_TRUE(dashes);
}

// Fidelity on the dashboard: DB's 30 joints, the robot following the performer 40 ms late; and the
// body poses the limiter rejects, counted.
class DashboardFidelityTest : public ::testing::Test {
 protected:
  static constexpr int64_t kStart = 100 * kS;
  static constexpr int kJoints = 30;
  static constexpr int64_t kDelay = 40 * kMs;
  std::vector<std::string> Names() const {
    std::vector<std::string> n;
    for (int j = 0; j < kJoints; ++j) n.push_back("joint" + std::to_string(j));
    return n;
  }
  std::vector<int> Compared() const { return {0, 1, 2, 5, 7}; }
  DashboardModel model{10.0, Names(), kStart, Compared()};
  // joint 5 stands still (its offset below then gives no cross term with the motion: the best lag
  // stays the delay), the others move
  static double Angle(int j, int64_t t_ns) {
    return j == 5 ? 0.2 : 0.5 * std::sin(2 * M_PI * (0.5 + 0.1 * j) * t_ns * 1e-9);
  }

  msg::BodyPose Pose(uint64_t seq, int64_t capture_ns) const {
    msg::BodyPose p;
    p.seq(seq);
    p.status(msg::POSE_OK);
    p.num_joints(kJoints);
    for (int j = 0; j < kJoints; ++j) p.joint_angles()[j] = Angle(j, capture_ns);
    p.stamps(Stamps(capture_ns, kMs));
    return p;
  }
  // `seconds` of 100 Hz poses and 400 Hz plant ticks, the plant's angles 40 ms behind
  void Feed(double seconds, int64_t t0 = kStart) {
    for (int k = 0; k < seconds * 100; ++k) {
      const int64_t t = t0 + k * 10 * kMs;
      model.OnBodyPose(Pose(pose_seq_++, t), t + 2 * kMs);
      for (int i = 0; i < 4; ++i) {
        const int64_t tick = t + i * 2500000;
        msg::PlantState s;
        s.seq(plant_seq_++);
        s.tick_ns(tick);
        s.num_joints(kJoints);
        s.stamps(Stamps(tick - 5 * kMs, kMs));  // a tracking command applied
        for (int j = 0; j < kJoints; ++j) s.position()[j] = Angle(j, tick - kDelay) + (j == 5 ? 0.1 : 0.0);
        model.OnPlantState(s, tick + kMs);
      }
    }
  }
  uint64_t pose_seq_ = 0, plant_seq_ = 0;
};

TEST_F(DashboardFidelityTest, TheFidelityLineShowsTheDelayAndTheWorstJoint) {
  Feed(5.0);
  const DashboardView v = model.Snapshot(kStart + 5 * kS);
  ASSERT_TRUE(v.fidelity.enabled);
  ASSERT_TRUE(v.fidelity.live.valid);
  EXPECT_NEAR(v.fidelity.live.lag, 0.040, 0.001);
  EXPECT_EQ(v.fidelity.worst_name, "joint5");  // the one with an offset
  EXPECT_NEAR(v.fidelity.live.worst_rms, 0.1, 0.005);
  EXPECT_GT(v.fidelity.live.rms_zero, v.fidelity.live.rms_best + 0.02);
  bool shown = false;
  RenderOptions opts;
  opts.cols = 200;
  opts.rows = 60;
  for (const auto& l : RenderScreen(v, opts)) {
    shown = shown || (l.find("fidelity robot vs performer") != std::string::npos &&
                      l.find("best lag 40 ms") != std::string::npos && l.find("worst joint5") != std::string::npos);
  }
  EXPECT_TRUE(shown);
  EXPECT_NE(SummaryLine(v).find("fidelity rms0"), std::string::npos) << SummaryLine(v);
}

TEST_F(DashboardFidelityTest, TheLeadInBeforeTheFirstTrackingTickIsNotCompared) {
  // 2 s of plant ticks in a planned transition (no upstream stamps) before any tracking
  for (int k = 0; k < 800; ++k) {
    msg::PlantState s;
    s.seq(plant_seq_++);
    s.tick_ns(kStart + k * int64_t{2500000});
    s.num_joints(kJoints);
    s.transition(true);
    model.OnPlantState(s, kStart + k * int64_t{2500000});
  }
  Feed(3.0, kStart + 2 * kS);
  const DashboardView v = model.Snapshot(kStart + 5 * kS);
  ASSERT_TRUE(v.fidelity.live.valid);
  EXPECT_NEAR(v.fidelity.live.lag, 0.040, 0.001);  // the zero postures of the lead-in did not count
  EXPECT_LE(v.fidelity.live.compared, 3 * 400 / 4);  // one plant state in 4
}

TEST_F(DashboardFidelityTest, BadPosesAreCountedByKind) {
  Feed(1.0);  // poses up to kStart + 990 ms
  const int64_t t = kStart + kS;
  msg::BodyPose nan = Pose(1000, t);
  nan.joint_angles()[3] = std::nan("");
  model.OnBodyPose(nan, t);
  model.OnBodyPose(Pose(1001, kStart), t);  // a capture stamp from the past
  msg::BodyPose jump = Pose(1002, t);
  jump.joint_angles()[7] += 0.6;  // a compared joint, 10 ms after the previous pose
  model.OnBodyPose(jump, t);
  msg::BodyPose wrist = Pose(1003, t + 20 * kMs);
  wrist.joint_angles()[7] += 0.6;
  wrist.joint_angles()[20] += 1.0;  // not compared: no jump
  model.OnBodyPose(wrist, t + 20 * kMs);
  const DashboardView v = model.Snapshot(t + kS);
  EXPECT_EQ(v.bad_poses.non_finite, 1u);
  EXPECT_EQ(v.bad_poses.out_of_order, 1u);
  EXPECT_EQ(v.bad_poses.jumps, 1u);
  bool shown = false;
  RenderOptions opts;
  opts.cols = 200;
  opts.rows = 60;
  for (const auto& l : RenderScreen(v, opts)) {
    shown = shown || l.find("non-finite 1 | out-of-order stamp 1 | jumps > 0.25 rad 1") != std::string::npos;
  }
  EXPECT_TRUE(shown);
}

TEST(Sparkline, ScalesToTheMaximumAndLeavesGapsBlank) {
  EXPECT_EQ(Sparkline({0, 1, 2, std::nan(""), 7}, 10, true), ".:; #");
  EXPECT_EQ(Sparkline({1, 2, 7}, 2, true), ";#");  // the newest that fit, scaled among themselves
  EXPECT_EQ(Sparkline({7}, 5, false), "█");
  EXPECT_EQ(DisplayWidth(Sparkline({1, 2, 3, 4}, 10, false)), 4u);
  EXPECT_EQ(FitWidth("▁▂▃▄", 2), "▁▂");
}

}  // namespace
}  // namespace mimic::tools
