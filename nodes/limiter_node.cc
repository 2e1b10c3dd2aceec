#include "nodes/limiter_node.h"

#include <algorithm>
#include <cmath>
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
  if (config_.transitions) {
    if (!(config_.transition_after > 0.0) || !(config_.jump_tolerance >= 0.0)) {
      throw std::invalid_argument("LimiterNode: transition_after must be > 0 and jump_tolerance >= 0");
    }
    planner_ = std::make_unique<TransitionPlanner>(db, config_.planner);
    const size_t n = angles_.size();
    for (const Joint& j : db.joints()) {
      const NonMocapRule rule = j.name.find("eye") != std::string::npos     ? config_.limiter.eyes
                                : j.name.find("wrist") != std::string::npos ? config_.limiter.wrists
                                                                            : NonMocapRule::kZero;
      from_pose_.push_back(j.mocap || rule == NonMocapRule::kFromPose);
    }
    start_ = goal_ = sample_q_ = sample_qd_ = sample_qdd_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
    zero_velocity_.assign(n, 0.0);
    transition_period_ns_ = SecondsToNs(config_.limiter.nominal_period);
  }
}

void LimiterNode::Run() {
  const int64_t start_ns = MonotonicNs();
  const int64_t stop_ns = config_.node.duration > 0 ? start_ns + SecondsToNs(config_.node.duration) : INT64_MAX;
  status_.MaybePrint(start_ns);
  while (!StopRequested()) {
    int64_t now = MonotonicNs();
    if (now >= stop_ns) break;
    poses_.WaitUntil(std::min(transitioning_ ? next_transition_ns_ : now + 10'000'000, stop_ns));
    now = MonotonicNs();
    // before the first pose: start from where the plant is
    if (!limiter_.started() && !had_pose_ && config_.start_from_plant) {
      if (const msg::PlantState* s = plant_states_.TakeNewest();
          s && s->num_joints() == static_cast<uint32_t>(db_.num_joints())) {
        limiter_.Reset(std::span<const double>(s->reference().data(), angles_.size()));
      }
    }
    if (const msg::BodyPose* pose = poses_.TakeNewest()) {
      HandlePose(*pose, now);
    } else if (!transitioning_ && limiter_.OnIdle(now)) {
      PublishHeld(now);
    }
    if (transitioning_ && MonotonicNs() >= next_transition_ns_) PlayTransition(MonotonicNs());
    if (limiter_.started() || had_pose_) limiter_started_.store(true, std::memory_order_relaxed);
    // the status line
    char extra[256];
    std::snprintf(extra, sizeof extra,
                  "%s | sat %llu (+%llu) | rejected %llu | upstream deadline misses %llu, liveliness lost %llu",
                  transitioning_ ? "transition" : limiter_.holding() ? "holding" : (limiter_.started() ? "tracking" : "waiting"),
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
  if (planner_) {
    if (transitioning_) {  // the transition plays on; this pose is not tracked
      last_pose_ns_ = now_ns;
      // but it is the stream's newest: the next jump test compares against it
      if (previous_goal_.size() == static_cast<Eigen::Index>(angles_.size())) {
        for (size_t j = 0; j < angles_.size(); ++j) {
          const Joint& jt = db_.joint(static_cast<int>(j));
          previous_goal_[static_cast<Eigen::Index>(j)] = std::clamp(from_pose_[j] ? angles_[j] : 0.0, jt.lower, jt.upper);
        }
      }
      return;
    }
    bool finite = true;
    for (size_t j = 0; j < angles_.size(); ++j) finite = finite && (!from_pose_[j] || std::isfinite(angles_[j]));
    if (!finite) {
      ++rejected_;
      return;
    }
    const bool needed = NeedsTransition(now_ns);
    last_pose_ns_ = now_ns;
    had_pose_ = true;
    if (needed && StartTransition(pose, now_ns)) return;  // the first sample, or the held posture, is published
  }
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

bool LimiterNode::NeedsTransition(int64_t now_ns) {
  const size_t n = angles_.size();
  const std::span<const double> q = limiter_.position();
  if (previous_goal_.size() != static_cast<Eigen::Index>(n)) previous_goal_ = Eigen::VectorXd::Zero(n);
  // a jump is in the retargeted stream itself (pose to pose), not the lag of the limited command
  // behind a stream that moves faster than DB: that lag the rate limits absorb
  double largest = 0.0;
  bool beyond_velocity = false;
  for (size_t j = 0; j < n; ++j) {
    const Joint& jt = db_.joint(static_cast<int>(j));
    const auto i = static_cast<Eigen::Index>(j);
    const double target = std::clamp(from_pose_[j] ? angles_[j] : 0.0, jt.lower, jt.upper);
    start_[i] = std::clamp(q[j], jt.lower, jt.upper);
    goal_[i] = target;
    const double step = std::abs(target - previous_goal_[i]);
    largest = std::max(largest, step);
    if (step > jt.velocity * config_.limiter.nominal_period) beyond_velocity = true;
  }
  const bool had_pose = had_pose_;
  previous_goal_ = goal_;
  if (!had_pose) return true;  // the first pose
  if (now_ns - last_pose_ns_ > SecondsToNs(config_.transition_after)) return true;  // after a hold
  // a step beyond what DB's velocity limits allow in one pose period: plan around it
  return largest > config_.jump_tolerance && beyond_velocity;
}

bool LimiterNode::StartTransition(const msg::BodyPose& pose, int64_t now_ns) {
  last_source_seq_ = pose.source_seq();
  PlanResult plan = planner_->Plan(start_, goal_);
  if (!plan.ok()) {
    ++transition_failures_;
    // No collision-free path can start or end in a posture that is itself in contact (the plant
    // simulates without self-collisions, and the performer's stream is not checked): there the
    // rate-limited ramp of the JointLimiter takes over, said in the log. A search that ran out of
    // time holds the posture and plans again at the next pose.
    const bool ends_in_contact = plan.status == PlanStatus::kStartInvalid || plan.status == PlanStatus::kGoalInvalid;
    if (last_failure_log_ns_ == INT64_MIN || now_ns - last_failure_log_ns_ >= kNsPerSecond) {
      last_failure_log_ns_ = now_ns;
      std::fprintf(stderr, "%s: no transition to pose %llu (%s): %s; %s\n", config_.node.dds.name.c_str(),
                   static_cast<unsigned long long>(pose.seq()), PlanStatusName(plan.status), plan.message.c_str(),
                   ends_in_contact ? "ramping within the rate limits instead" : "holding, planning again at the next pose");
    }
    if (ends_in_contact) return false;  // the caller tracks this pose through the JointLimiter
    // the current posture, at rest (start_ is it, clamped)
    PublishPosture(start_.data(), zero_velocity_.data(), msg::COMMAND_HOLDING);
    return true;
  }
  if (plan.trajectory.duration() <= config_.limiter.nominal_period) {
    // at hand: track it at once
    const int64_t sample_ns = pose.stamps().capture_ns() > 0 ? pose.stamps().capture_ns() : now_ns;
    if (limiter_.OnTarget(angles_, sample_ns, now_ns)) {
      Fill(command_);
      command_.source_seq(pose.source_seq());
      command_.pose_seq(pose.seq());
      command_.stamps(pose.stamps());
      command_.status(msg::COMMAND_TRACKING);
      command_.stamps().limiter_done_ns(MonotonicNs());
      writer_.Write(command_);
      ++commands_;
      status_.CountEvent();
    }
    return true;
  }
  trajectory_ = std::move(plan.trajectory);
  transitioning_ = true;
  ++transitions_;
  std::printf("%s: transition to pose %llu: %.3f s, %zu waypoints (%s), planned in %.1f ms\n",
              config_.node.dds.name.c_str(), static_cast<unsigned long long>(pose.seq()), trajectory_.duration(),
              trajectory_.waypoints().size(), plan.direct ? "straight line" : "searched", plan.total_seconds * 1e3);
  std::fflush(stdout);
  const int64_t t0 = MonotonicNs();
  transition_start_ns_ = t0 - transition_period_ns_;  // the first sample is one period in
  next_transition_ns_ = t0;
  PlayTransition(t0);
  return true;
}

void LimiterNode::PlayTransition(int64_t now_ns) {
  (void)now_ns;
  const double t = static_cast<double>(next_transition_ns_ - transition_start_ns_) * 1e-9;
  const bool last = t >= trajectory_.duration();
  trajectory_.Sample(std::min(t, trajectory_.duration()), sample_q_, sample_qd_, sample_qdd_);
  if (last) sample_qd_.setZero();
  PublishPosture(sample_q_.data(), sample_qd_.data(), msg::COMMAND_TRANSITION);
  ++transition_commands_;
  next_transition_ns_ += transition_period_ns_;
  if (last) {
    transitioning_ = false;
    limiter_.Reset(std::span<const double>(sample_q_.data(), angles_.size()));  // tracking resumes from here
    last_pose_ns_ = MonotonicNs();  // the next pose is tracked, not taken as a return after a hold
  }
}

void LimiterNode::PublishPosture(const double* q, const double* qd, uint8_t status) {
  const size_t n = angles_.size();
  command_.seq(commands_);
  command_.period_ns(transition_period_ns_);
  command_.num_joints(static_cast<uint32_t>(n));
  for (size_t j = 0; j < n; ++j) {
    const Joint& jt = db_.joint(static_cast<int>(j));
    command_.position()[j] = std::clamp(q[j], jt.lower, jt.upper);
    command_.velocity()[j] = std::clamp(qd[j], -jt.velocity, jt.velocity);
  }
  command_.saturated(0);
  command_.saturations(limiter_.total_saturations());
  command_.source_seq(last_source_seq_);
  command_.pose_seq(last_pose_seq_);
  command_.stamps(msg::StageStamps());
  command_.status(status);
  command_.stamps().limiter_done_ns(MonotonicNs());
  writer_.Write(command_);
  ++commands_;
  if (status == msg::COMMAND_HOLDING) ++held_;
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
  if (planner_) {
    s += ", " + std::to_string(transitions_) + " transitions (" + std::to_string(transition_commands_) +
         " commands, " + std::to_string(transition_failures_) + " failed plans)";
  }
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
