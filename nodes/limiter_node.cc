#include "nodes/limiter_node.h"

#include <algorithm>
#include <cstdio>

namespace mimic::nodes {

LimiterNode::LimiterNode(const KinematicModel& db, const LimiterNodeConfig& config)
    : config_(config),
      core_(db, config),
      participant_(config.node.dds),
      clock_responder_(participant_),
      writer_(participant_),
      pose_reader_(participant_, [this](const msg::BodyPose& p, int64_t) { poses_.Put(p); },
                   Ownership{config.exclusive_poses, 0}),
      plant_reader_(participant_, [this](const msg::PlantState& s, int64_t) {
        if (wants_plant_state_.load(std::memory_order_relaxed)) plant_states_.Put(s);
      }),
      status_(config.node.dds.name, config.node.status_period, "capture->limited") {}

std::string LimiterNode::Banner() const {
  const LimiterNodeConfig& c = config_;
  char line[512];
  std::snprintf(line, sizeof line,
                "domain %d, transport %s, timeout %.3f s, wrists %s, eyes %s, transitions %s, preview %.3f s, "
                "horizon %.3f s, collision guard %s%s",
                c.node.dds.domain, c.node.dds.transport.c_str(), c.limiter.timeout,
                c.limiter.wrists == NonMocapRule::kFromPose ? "pose" : "zero",
                c.limiter.eyes == NonMocapRule::kFromPose ? "pose" : "zero", c.transitions ? "on" : "off",
                c.limiter.preview, c.limiter.horizon, c.collision_guard ? "on" : "off",
                c.exclusive_poses ? ", poses of the strongest ik (exclusive)" : "");
  return line;
}

void LimiterNode::Run() {
  const int64_t start_ns = MonotonicNs();
  const int64_t stop_ns = config_.node.duration > 0 ? start_ns + SecondsToNs(config_.node.duration) : INT64_MAX;
  status_.MaybePrint(start_ns);
  while (!StopRequested()) {
    int64_t now = MonotonicNs();
    if (now >= stop_ns) break;
    poses_.WaitUntil(std::min(core_.next_step_ns(now), stop_ns));
    now = MonotonicNs();
    if (core_.wants_plant_state()) {
      if (const msg::PlantState* s = plant_states_.TakeNewest()) core_.OnPlantState(*s);
    }
    const msg::BodyPose* pose = poses_.TakeNewest();
    if (core_.Step(now, pose, command_)) Publish();
    // a transition sample due as well
    if (pose && core_.transitioning() && MonotonicNs() >= core_.next_step_ns(now) &&
        core_.Step(MonotonicNs(), nullptr, command_)) {
      Publish();
    }
    wants_plant_state_.store(core_.wants_plant_state(), std::memory_order_relaxed);
    // the status line
    if (core_.dropped() > drops_reported_) {
      status_.CountDrop(core_.dropped() - drops_reported_);
      drops_reported_ = core_.dropped();
    }
    const JointLimiter& lim = core_.limiter();
    char extra[320];
    std::snprintf(extra, sizeof extra,
                  "%s | sat %llu (+%llu) | rejected %llu, out of order %llu | guard %llu | upstream deadline misses "
                  "%llu, liveliness lost %llu",
                  core_.state(), static_cast<unsigned long long>(lim.total_saturations()),
                  static_cast<unsigned long long>(lim.total_saturations() - saturations_reported_),
                  static_cast<unsigned long long>(core_.rejected()), static_cast<unsigned long long>(core_.out_of_order()),
                  static_cast<unsigned long long>(core_.guard_interventions()),
                  static_cast<unsigned long long>(pose_reader_.deadlines_missed()),
                  static_cast<unsigned long long>(pose_reader_.liveliness_lost()));
    if (status_.MaybePrint(now, extra)) saturations_reported_ = lim.total_saturations();
  }
}

void LimiterNode::Publish() {
  const int64_t done_ns = MonotonicNs();
  command_.stamps().limiter_done_ns(done_ns);
  writer_.Write(command_);
  if (command_.status() == msg::COMMAND_TRACKING) {
    status_.CountEvent();
    if (command_.stamps().capture_ns() > 0) status_.AddLatency(done_ns - command_.stamps().capture_ns());
  }
}

}  // namespace mimic::nodes
