// The generated mimic_msgs types: every field survives CDR serialisation (fastddsgen 2.3.0 has bugs
// for some IDL constructs, see idl/performer_model.idl), type names follow DESIGN section 4, and the
// stream types are plain and bounded (data-sharing).
#include <cstdio>

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "nodes/topics.h"

namespace mimic::nodes {
namespace {

void Fill(msg::StageStamps& s, int64_t base) {
  s.capture_ns(base + 1);
  s.publish_ns(base + 2);
  s.ik_start_ns(base + 3);
  s.ik_done_ns(base + 4);
  s.limiter_done_ns(base + 5);
  s.plant_receive_ns(base + 6);
  s.plant_apply_ns(base + 7);
}

template <class PubSubType>
typename PubSubType::type RoundTrip(typename PubSubType::type& sent) {
  using T = typename PubSubType::type;
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.m_typeSize);
  EXPECT_TRUE(type.serialize(&sent, &payload));
  T got;
  EXPECT_TRUE(type.deserialize(&payload, &got));
  return got;
}

TEST(IdlTypes, MarkerFrameRoundTrips) {
  msg::MarkerFrame f;
  f.seq(11);
  f.frame(12);
  f.loop(2);
  f.model_seq(4);
  f.rate_hz(135.3);
  Fill(f.stamps(), 100);
  f.num_markers(128);
  for (uint32_t i = 0; i < 128; ++i) {
    f.markers()[i].p_world({1.0 * i, 2.0 * i, msg::BAD_FLOAT});
    f.markers()[i].visible(i % 2 == 0);
    f.markers()[i].strobe_offset_ns(1000 * i + 1);
  }
  EXPECT_FALSE(f == msg::MarkerFrame());
  EXPECT_TRUE(RoundTrip<msg::MarkerFramePubSubType>(f) == f);
}

TEST(IdlTypes, BodyPoseRoundTrips) {
  msg::BodyPose p;
  p.seq(1);
  p.source_seq(2);
  Fill(p.stamps(), 200);
  p.r_world_body({0.1, 0.2, 0.3});
  p.q_world_body({0.9, 0.1, 0.2, 0.3});
  p.p_world_body({1.0, 2.0, 3.0});
  p.num_joints(30);
  for (int j = 0; j < 32; ++j) p.joint_angles()[j] = 0.01 * (j + 1);
  p.residual_median(1e-3);
  p.residual_rms(2e-3);
  p.residual_max(5e-3);
  p.markers_used(38);
  p.iterations(7);
  p.solve_ns(65000);
  p.status(msg::POSE_REINITIALISED);
  p.frames_dropped(9);
  p.flipped(1u << 11);
  p.flips(4);
  EXPECT_TRUE(RoundTrip<msg::BodyPosePubSubType>(p) == p);
}

TEST(IdlTypes, JointCommandRoundTrips) {
  msg::JointCommand c;
  c.seq(1);
  c.source_seq(2);
  c.pose_seq(3);
  Fill(c.stamps(), 300);
  c.period_ns(8'333'333);
  c.num_joints(30);
  for (int j = 0; j < 32; ++j) {
    c.position()[j] = -0.01 * (j + 1);
    c.velocity()[j] = 0.1 * (j + 1);
  }
  c.status(msg::COMMAND_HOLDING);
  c.saturated(0x80000001u);
  c.saturations(77);
  EXPECT_TRUE(RoundTrip<msg::JointCommandPubSubType>(c) == c);
}

TEST(IdlTypes, PlantStateAndLatencyRecordRoundTrip) {
  msg::PlantState s;
  s.seq(420);
  s.tick_ns(5);
  s.wake_ns(6);
  s.sim_time(1.0);
  s.command_seq(7);
  s.source_seq(8);
  Fill(s.stamps(), 500);
  s.holding(true);
  s.transition(true);
  s.transitions(9);
  s.num_joints(30);
  for (int j = 0; j < 32; ++j) {
    s.position()[j] = 1.0 + j;
    s.velocity()[j] = 2.0 + j;
    s.torque()[j] = 3.0 + j;
    s.reference()[j] = 4.0 + j;
    s.tracking_error()[j] = 5.0 + j;
  }
  s.tracking_error_rms(0.01);
  s.missed_deadlines(1);
  s.torque_saturations(2);
  s.commands_received(3);
  s.commands_clamped(4);
  EXPECT_TRUE(RoundTrip<msg::PlantStatePubSubType>(s) == s);

  msg::LatencyRecord r;
  r.seq(1);
  r.source_seq(2);
  r.pose_seq(3);
  r.command_seq(4);
  r.pd_tick(5);
  r.superseded(true);
  Fill(r.stamps(), 400);
  EXPECT_TRUE(RoundTrip<msg::LatencyRecordPubSubType>(r) == r);
}

TEST(IdlTypes, PerformerModelRoundTripsWithEveryMarkerName) {
  msg::PerformerModel m;
  m.seq(2);
  m.stamp_ns(3);
  m.name("performer");
  m.source("/data/model.yaml");
  m.rate_hz(120.0);
  m.num_markers(128);
  for (int i = 0; i < 128; ++i) {
    char name[8];
    std::snprintf(name, sizeof name, "M%d", i);  // (GCC 12 warns falsely on "M" + std::to_string)
    m.markers()[i].name(name);
    m.markers()[i].part(static_cast<int16_t>(i % 16 - 1));
  }
  m.model_yaml("joints: {}\n");
  const msg::PerformerModel got = RoundTrip<msg::PerformerModelPubSubType>(m);
  EXPECT_EQ(got.markers()[127].name(), "M127");
  EXPECT_TRUE(got == m);
}

TEST(IdlTypes, NamesAndPlainness) {
  EXPECT_STREQ(msg::MarkerFramePubSubType().getName(), "mimic_msgs::msg::MarkerFrame");
  EXPECT_STREQ(msg::BodyPosePubSubType().getName(), "mimic_msgs::msg::BodyPose");
  EXPECT_STREQ(msg::JointCommandPubSubType().getName(), "mimic_msgs::msg::JointCommand");
  EXPECT_STREQ(msg::PlantStatePubSubType().getName(), "mimic_msgs::msg::PlantState");
  EXPECT_STREQ(msg::LatencyRecordPubSubType().getName(), "mimic_msgs::msg::LatencyRecord");
  EXPECT_STREQ(msg::PerformerModelPubSubType().getName(), "mimic_msgs::msg::PerformerModel");
  EXPECT_TRUE(msg::MarkerFramePubSubType().is_plain());
  EXPECT_TRUE(msg::BodyPosePubSubType().is_plain());
  EXPECT_TRUE(msg::JointCommandPubSubType().is_plain());
  EXPECT_TRUE(msg::PlantStatePubSubType().is_plain());
  EXPECT_TRUE(msg::LatencyRecordPubSubType().is_plain());
  EXPECT_TRUE(msg::PerformerModelPubSubType().is_bounded());
  EXPECT_EQ(msg::MAX_MARKERS, msg::MarkerFrame().markers().size());
  EXPECT_EQ(msg::MAX_JOINTS, msg::JointCommand().position().size());
}

}  // namespace
}  // namespace mimic::nodes
