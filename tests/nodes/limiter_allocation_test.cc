// The limiter's per-frame step allocates nothing (STYLE habit 4): LimiterCore::Step over a stream
// that takes every branch of a tracking or held step (exact landing, the planned tracker at DB's
// velocity, acceleration and position limits, preview, the collision guard braking a chain, a
// rejected and an out-of-order pose, a hold and the ramp back), counted with tests/allocation_counter.h.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "nodes/clock.h"
#include "nodes/limiter_core.h"
#include "tests/allocation_counter.h"

namespace mimic::nodes {
namespace {

namespace msg = mimic_msgs::msg;

constexpr int64_t kPeriodNs = 10'438'413;  // 95.8 Hz, the bundled clip's rate

TEST(LimiterAllocationTest, AStepAllocatesNothing) {
  if (!MIMIC_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocations are not counted under AddressSanitizer";
  const KinematicModel db = KinematicModel::Db();
  const int n = db.num_joints();
  const int flex = db.JointIndex("l_shoulder_flex"), abd = db.JointIndex("l_shoulder_abd");
  const int elbow = db.JointIndex("l_elbow"), hip = db.JointIndex("l_hip_flex");
  const int yaw = db.JointIndex("neck_yaw"), knee = db.JointIndex("r_knee");
  for (double preview : {0.0, 0.1}) {
    LimiterCoreConfig config;
    config.start_from_plant = false;
    config.limiter.preview = preview;
    config.collision_guard = true;
    config.collision_margin = 0.0;
    LimiterCore core(db, config);
    // the poses, made before counting: fast neck (beyond the velocity limit), a knee beyond its
    // limit, the left forearm swung into the thigh (the guard brakes), a NaN, a stale stamp, silence
    constexpr int kPoses = 1200;
    std::vector<msg::BodyPose> poses(kPoses);
    std::vector<int64_t> at(kPoses);
    int64_t t = 2'000'000'000;
    for (int k = 0; k < kPoses; ++k) {
      msg::BodyPose& p = poses[k];
      t += k == 700 ? 400'000'000 : kPeriodNs;  // silence: a hold, then the ramp back
      at[k] = t;
      p.seq(static_cast<uint64_t>(k));
      p.source_seq(static_cast<uint64_t>(k));
      p.stamps().capture_ns(k == 300 ? t - 3 * kPeriodNs : t);  // 300: out of order
      p.num_joints(static_cast<uint32_t>(n));
      const double time = k * kPeriodNs * 1e-9;
      const double s = 0.5 - 0.5 * std::cos(2 * M_PI * time / 3.0);
      p.joint_angles()[yaw] = 0.9 * std::sin(7.0 * time);
      p.joint_angles()[knee] = 1.0 + 1.5 * std::sin(1.3 * time);
      p.joint_angles()[flex] = 0.25 * s;
      p.joint_angles()[abd] = -0.30 * s;
      p.joint_angles()[elbow] = 0.9 * s;
      p.joint_angles()[hip] = 1.2 * s;
      if (k == 200) p.joint_angles()[knee] = NAN;
      p.status(msg::POSE_OK);
    }
    msg::JointCommand out;
    // warm-up: the first second
    int k = 0;
    for (; k < 100; ++k) core.Step(at[k], &poses[k], out);
    alloc_counter::StartCounting();
    for (; k < kPoses; ++k) {
      if (k == 700) {  // the idle steps of the silence: held commands
        for (int64_t idle = at[k - 1] + 10'000'000; idle < at[k]; idle += 10'000'000) core.Step(idle, nullptr, out);
      }
      core.Step(at[k], &poses[k], out);
    }
    const alloc_counter::Count c = alloc_counter::StopCounting();
    EXPECT_EQ(c.news, 0) << "preview " << preview;
    EXPECT_EQ(c.mallocs, 0) << "preview " << preview;
    // every branch was taken
    EXPECT_GT(core.guard_interventions(), 0u);
    EXPECT_GT(core.held_commands(), 0u);
    EXPECT_EQ(core.rejected(), 1u);
    EXPECT_EQ(core.out_of_order(), 1u);
    EXPECT_GT(core.limiter().planned_steps(), 0u);
    EXPECT_GT(core.limiter().saturations()[yaw].velocity, 0u);
    EXPECT_GT(core.limiter().saturations()[knee].position, 0u);
  }
}

}  // namespace
}  // namespace mimic::nodes
