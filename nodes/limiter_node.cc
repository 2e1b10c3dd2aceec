#include "nodes/limiter_node.h"

#include <algorithm>
#include <cstdio>
#include <string>

namespace mimic::nodes {

LimiterNode::LimiterNode(const KinematicModel& db, const LimiterNodeConfig& config)
    : db_(db),
      config_(config),
      limiter_(db, config.limiter),
      participant_(config.node.dds),
      writer_(participant_),
      pose_reader_(participant_, [this](const msg::BodyPose& p, int64_t) { poses_.Put(p); }),
      plant_reader_(participant_, [this](const msg::PlantState& s, int64_t) {
        if (!limiter_started_.load(std::memory_order_relaxed)) plant_states_.Put(s);
      }),
      status_(config.node.dds.name, config.node.status_period, "capture->limited"),
      angles_(static_cast<size_t>(db.num_joints()), 0.0) {
  if (db.num_joints() > static_cast<int>(msg::MAX_JOINTS)) {
    throw std::invalid_argument("LimiterNode: the model has more joints than JointCommand holds");
  }
}

void LimiterNode::Run() {
  const int64_t start_ns = MonotonicNs();
  const int64_t stop_ns = config_.node.duration > 0 ? start_ns + SecondsToNs(config_.node.duration) : INT64_MAX;
  status_.MaybePrint(start_ns);
  while (!StopRequested()) {
    int64_t now = MonotonicNs();
    if (now >= stop_ns) break;
    poses_.WaitUntil(std::min(now + 10'000'000, stop_ns));
    now = MonotonicNs();
    // before the first pose: start from where the plant is
    if (!limiter_.started() && config_.start_from_plant) {
      if (const msg::PlantState* s = plant_states_.TakeNewest();
          s && s->num_joints() == static_cast<uint32_t>(db_.num_joints())) {
        limiter_.Reset(std::span<const double>(s->reference().data(), angles_.size()));
      }
    }
    if (const msg::BodyPose* pose = poses_.TakeNewest()) {
      HandlePose(*pose, now);
    } else if (limiter_.OnIdle(now)) {
      PublishHeld(now);
    }
    if (limiter_.started()) limiter_started_.store(true, std::memory_order_relaxed);
    // the status line
    char extra[256];
    std::snprintf(extra, sizeof extra,
                  "%s | sat %llu (+%llu) | rejected %llu | upstream deadline misses %llu, liveliness lost %llu",
                  limiter_.holding() ? "holding" : (limiter_.started() ? "tracking" : "waiting"),
                  static_cast<unsigned long long>(limiter_.total_saturations()),
                  static_cast<unsigned long long>(limiter_.total_saturations() - saturations_reported_),
                  static_cast<unsigned long long>(rejected_),
                  static_cast<unsigned long long>(pose_reader_.deadlines_missed()),
                  static_cast<unsigned long long>(pose_reader_.liveliness_lost()));
    if (status_.MaybePrint(now, extra)) saturations_reported_ = limiter_.total_saturations();
  }
}

void LimiterNode::HandlePose(const msg::BodyPose& pose, int64_t now_ns) {
  // poses lost on the way or overwritten in the slot
  if (have_pose_seq_ && pose.seq() > last_pose_seq_ + 1) {
    gaps_ += pose.seq() - last_pose_seq_ - 1;
    status_.CountDrop(pose.seq() - last_pose_seq_ - 1);
  }
  have_pose_seq_ = true;
  last_pose_seq_ = pose.seq();
  if (pose.num_joints() != static_cast<uint32_t>(db_.num_joints()) || pose.status() == msg::POSE_FAILED) {
    ++rejected_;
    return;
  }
  std::copy_n(pose.joint_angles().begin(), angles_.size(), angles_.begin());
  const int64_t sample_ns = pose.stamps().capture_ns() > 0 ? pose.stamps().capture_ns() : now_ns;
  if (!limiter_.OnTarget(angles_, sample_ns, now_ns)) {
    ++rejected_;
    return;
  }
  last_source_seq_ = pose.source_seq();
  Fill(command_);
  command_.source_seq(pose.source_seq());
  command_.pose_seq(pose.seq());
  command_.stamps(pose.stamps());
  command_.status(msg::COMMAND_TRACKING);
  const int64_t done_ns = MonotonicNs();
  command_.stamps().limiter_done_ns(done_ns);
  writer_.Write(command_);
  ++commands_;
  status_.CountEvent();
  if (pose.stamps().capture_ns() > 0) status_.AddLatency(done_ns - pose.stamps().capture_ns());
}

void LimiterNode::PublishHeld(int64_t now_ns) {
  (void)now_ns;
  Fill(command_);
  command_.source_seq(last_source_seq_);
  command_.pose_seq(last_pose_seq_);
  command_.stamps(msg::StageStamps());  // no upstream stage: nothing new was captured
  command_.status(msg::COMMAND_HOLDING);
  command_.stamps().limiter_done_ns(MonotonicNs());
  writer_.Write(command_);
  ++commands_;
  ++held_;
}

void LimiterNode::Fill(msg::JointCommand& c) const {
  c.seq(commands_);
  c.period_ns(SecondsToNs(limiter_.period()));
  c.num_joints(static_cast<uint32_t>(db_.num_joints()));
  std::copy(limiter_.position().begin(), limiter_.position().end(), c.position().begin());
  std::copy(limiter_.velocity().begin(), limiter_.velocity().end(), c.velocity().begin());
  c.saturated(limiter_.saturated_mask());
  c.saturations(limiter_.total_saturations());
}

std::string LimiterNode::Summary() const {
  std::string s = config_.node.dds.name + ": " + std::to_string(commands_) + " commands (" + std::to_string(held_) +
                  " held), " + std::to_string(dropped()) + " poses dropped, " + std::to_string(rejected_) +
                  " rejected, " + std::to_string(limiter_.total_saturations()) + " saturations";
  std::string per_joint;
  for (int j = 0; j < db_.num_joints(); ++j) {
    const SaturationCount& c = limiter_.saturations()[j];
    if (c.total() == 0) continue;
    per_joint += (per_joint.empty() ? "" : ", ") + db_.joint(j).name + " " + std::to_string(c.position) + "/" +
                 std::to_string(c.velocity) + "/" + std::to_string(c.acceleration);
  }
  if (!per_joint.empty()) s += " (position/velocity/acceleration: " + per_joint + ")";
  return s;
}

}  // namespace mimic::nodes
