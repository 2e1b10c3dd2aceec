#include "nodes/limiter_core.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "nodes/clock.h"

namespace mimic::nodes {
namespace msg = mimic_msgs::msg;

void LimiterCoreConfig::Validate() const {
  limiter.Validate();
  auto check = [](bool ok, const char* field, const std::string& what) {
    if (!ok) throw std::invalid_argument(std::string("LimiterCoreConfig.") + field + ": " + what);
  };
  check(std::isfinite(transition_after) && transition_after > 0.0, "transition_after", "expected > 0 s");
  check(std::isfinite(jump_tolerance) && jump_tolerance >= 0.0, "jump_tolerance", "expected >= 0 rad");
  check(std::isfinite(jump_distance) && jump_distance >= 0.0, "jump_distance", "expected >= 0 m");
  check(std::isfinite(collision_margin) && collision_margin >= 0.0 && collision_margin <= 0.05, "collision_margin",
        "expected [0, 0.05] m");
  if (transitions) planner.Validate();
}

LimiterCore::LimiterCore(const KinematicModel& db, const LimiterCoreConfig& config)
    : db_(db),
      config_(config),
      limiter_(db, config.limiter),
      angles_(static_cast<size_t>(db.num_joints()), 0.0),
      fk_from_(db),
      fk_to_(db),
      fk_now_(db) {
  config_.Validate();
  if (db.num_joints() > static_cast<int>(msg::MAX_JOINTS)) {
    throw std::invalid_argument("LimiterCore: the model has more joints than JointCommand holds");
  }
  const size_t n = angles_.size();
  for (const Joint& j : db.joints()) {
    const NonMocapRule rule = j.name.find("eye") != std::string::npos     ? config_.limiter.eyes
                              : j.name.find("wrist") != std::string::npos ? config_.limiter.wrists
                                                                          : NonMocapRule::kZero;
    from_pose_.push_back(j.mocap || rule == NonMocapRule::kFromPose);
  }
  infos_.resize(static_cast<size_t>(config_.limiter.max_buffered));
  stop_.assign(n, 0.0);
  candidate_.assign(n, 0.0);
  braked_.assign(n, 0.0);
  trial_.assign(n, 0.0);
  zero_velocity_.assign(n, 0.0);
  start_ = goal_ = sample_q_ = sample_qd_ = sample_qdd_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  previous_goal_ = stream_ = stream_step_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  previous_stream_ = earlier_stream_ = previous_stream_step_ = previous_goal_;
  transition_period_ns_ = SecondsToNs(config_.limiter.nominal_period);
  if (config_.transitions) planner_ = std::make_unique<TransitionPlanner>(db, config_.planner);
  if (config_.collision_guard) {
    checker_ = std::make_unique<CollisionChecker>(db);
    // each MuJoCo body's chain: the joints between the root and it
    const mjModel& m = checker_->model();
    body_chain_.assign(static_cast<size_t>(m.nbody), 0u);
    std::vector<uint32_t> own(static_cast<size_t>(m.nbody), 0u);
    for (int j = 0; j < db.num_joints(); ++j) {
      const int id = mj_name2id(&m, mjOBJ_JOINT, db.joint(j).name.c_str());
      if (id >= 0) own[static_cast<size_t>(m.jnt_bodyid[id])] |= 1u << j;
    }
    for (int b = 0; b < m.nbody; ++b) {  // parents come before their children in MuJoCo's order
      const int parent = m.body_parentid[b];
      body_chain_[static_cast<size_t>(b)] = own[static_cast<size_t>(b)] | (b > 0 ? body_chain_[static_cast<size_t>(parent)] : 0u);
    }
  }
}

LimiterCore::~LimiterCore() = default;

bool LimiterCore::OnPlantState(const msg::PlantState& state) {
  if (!wants_plant_state() || state.num_joints() != static_cast<uint32_t>(db_.num_joints())) return false;
  limiter_.Reset(std::span<const double>(state.reference().data(), angles_.size()));
  return true;
}

bool LimiterCore::Step(int64_t now_ns, const msg::BodyPose* pose, msg::JointCommand& out) {
  if (pose && HandlePose(*pose, now_ns, out)) return true;
  if (transitioning_) {
    if (now_ns < next_transition_ns_) return false;
    PlayTransition(now_ns, out);
    return true;
  }
  if (!pose && limiter_.OnIdle(now_ns)) {
    FillHeld(out);
    return true;
  }
  return false;
}

int64_t LimiterCore::next_step_ns(int64_t now_ns) const {
  return transitioning_ ? next_transition_ns_ : now_ns + 10'000'000;
}

const char* LimiterCore::state() const {
  return transitioning_ ? "transition" : limiter_.holding() ? "holding" : limiter_.started() ? "tracking" : "waiting";
}

bool LimiterCore::HandlePose(const msg::BodyPose& pose, int64_t now_ns, msg::JointCommand& out) {
  // poses lost on the way or overwritten before this step (SeqTracker: gaps); a pose numbered
  // before one already taken is stale (out of order); numbers from 0 again, or far below: a new upstream
  bool restarted = false;
  switch (poses_seen_.Observe(pose.seq(), kMaxPoseGap)) {
    case SeqTracker::Event::kFirst: first_pose_seq_ = pose.seq(); break;
    case SeqTracker::Event::kRestart: restarted = true; break;
    case SeqTracker::Event::kOutOfOrder:
    case SeqTracker::Event::kDuplicate: ++out_of_order_; return false;
    default: break;
  }
  if (pose.num_joints() != static_cast<uint32_t>(db_.num_joints()) || pose.status() == msg::POSE_FAILED) {
    ++rejected_;
    return false;
  }
  std::copy_n(pose.joint_angles().begin(), angles_.size(), angles_.begin());
  for (size_t j = 0; j < angles_.size(); ++j) {
    if (from_pose_[j] && !std::isfinite(angles_[j])) {
      ++rejected_;
      return false;
    }
  }
  // the pose's own instant: its capture stamp; a stamp not after the last one from the same
  // upstream is out of order
  const int64_t sample_ns = pose.stamps().capture_ns() > 0 ? pose.stamps().capture_ns() : now_ns;
  if (have_sample_ && !restarted && sample_ns <= last_sample_ns_) {
    ++out_of_order_;
    return false;
  }
  const bool gap = have_sample_ && sample_ns - last_sample_ns_ > SecondsToNs(config_.limiter.timeout);
  have_sample_ = true;
  last_sample_ns_ = sample_ns;

  if (planner_) {
    if (transitioning_) {  // the transition plays on; this pose is not tracked
      ++poses_during_transitions_;
      last_pose_ns_ = now_ns;
      // but it is the stream's newest: the next jump test compares against it
      for (size_t j = 0; j < angles_.size(); ++j) {
        const Joint& jt = db_.joint(static_cast<int>(j));
        const auto i = static_cast<Eigen::Index>(j);
        stream_[i] = from_pose_[j] ? angles_[j] : 0.0;
        stream_step_[i] = stream_[i] - previous_stream_[i];
        previous_goal_[i] = std::clamp(stream_[i], jt.lower, jt.upper);
      }
      ShiftStream(true);
      return false;
    }
    const bool discontinuous = restarted || gap || pose.status() == msg::POSE_REINITIALISED;
    const bool needed = NeedsTransition(pose, now_ns, discontinuous);
    last_pose_ns_ = now_ns;
    had_pose_ = true;
    if (needed) {
      const Started s = StartTransition(pose, now_ns, out);
      if (s == Started::kPublished) return true;
      if (s == Started::kNo) return false;
    }
  }
  had_pose_ = true;
  if (!limiter_.OnTarget(angles_, sample_ns, now_ns)) {
    ++rejected_;  // out of order within the limiter's run (counted there too)
    return false;
  }
  PoseInfo& info = infos_[taken_ % infos_.size()];
  info.seq = pose.seq();
  info.source_seq = pose.source_seq();
  info.stamps = pose.stamps();
  ++taken_;
  if (!limiter_.command_ready()) return false;  // a preview run is filling
  Guard();
  const uint64_t lag = static_cast<uint64_t>(limiter_.command_lag_targets());
  FillTracking(infos_[(taken_ - 1 - lag) % infos_.size()], out);
  return true;
}

bool LimiterCore::NeedsTransition(const msg::BodyPose& pose, int64_t now_ns, bool discontinuous) {
  (void)pose;
  const size_t n = angles_.size();
  const std::span<const double> q = limiter_.position();
  // a jump is in the retargeted stream itself (pose to pose), not the lag of the limited command
  // behind a stream that moves faster than DB: that lag the rate limits absorb
  bool jump = false;
  for (size_t j = 0; j < n; ++j) {
    const Joint& jt = db_.joint(static_cast<int>(j));
    const auto i = static_cast<Eigen::Index>(j);
    const double stream = from_pose_[j] ? angles_[j] : 0.0;
    const double target = std::clamp(stream, jt.lower, jt.upper);
    start_[i] = std::clamp(q[j], jt.lower, jt.upper);
    goal_[i] = target;
    stream_[i] = stream;
    // DB's target moves far in one pose...
    const double step = target - previous_goal_[i];
    const bool large = std::abs(step) > config_.jump_tolerance &&
                       std::abs(step) > jt.velocity * config_.limiter.nominal_period;
    // ...and the performer's own angle did not build that speed over the frames before (judged on
    // the stream as it comes: DB's limits would flatten its steps and make a swing out of a limit
    // look sudden)
    const double stream_step = stream - previous_stream_[i];
    const bool sudden = std::abs(stream_step - previous_stream_step_[i]) > config_.jump_tolerance;
    if (large && (discontinuous || sudden)) jump = true;
    stream_step_[i] = had_pose_ ? stream_step : 0.0;
  }
  // and the posture jumps: some link of DB moves more than jump_distance (in B, the torso's frame);
  // unless the stream says it is discontinuous, out of nowhere too: the link's displacement differs
  // from its displacement at the previous pose by more than jump_distance (a link of the performer
  // keeps its velocity from frame to frame; near the shoulder's lock a fast arm swing turns into
  // sudden angle steps, its links do not)
  if (jump && had_pose_) {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    UpdateKinematics(db_, zero, zero, previous_goal_, fk_from_);
    UpdateKinematics(db_, zero, zero, goal_, fk_to_);
    double moved = 0.0;
    for (int l = 0; l < db_.num_links(); ++l) {
      const Eigen::Vector3d o = db_.link(l).X_B_link0.translation();
      moved = std::max(moved, (fk_to_.E[l] * o - fk_from_.E[l] * o).norm());
    }
    if (moved <= config_.jump_distance) {
      jump = false;
      ++jumps_in_place_;
    } else if (!discontinuous) {
      UpdateKinematics(db_, zero, zero, earlier_stream_, fk_from_);
      UpdateKinematics(db_, zero, zero, previous_stream_, fk_to_);
      UpdateKinematics(db_, zero, zero, stream_, fk_now_);
      double change = 0.0;
      for (int l = 0; l < db_.num_links(); ++l) {
        const Eigen::Vector3d o = db_.link(l).X_B_link0.translation();
        const Eigen::Vector3d p0 = fk_from_.E[l] * o, p1 = fk_to_.E[l] * o, p2 = fk_now_.E[l] * o;
        change = std::max(change, ((p2 - p1) - (p1 - p0)).norm());
      }
      if (change <= config_.jump_distance) {
        jump = false;
        ++fast_steps_;
      }
    }
  }
  const bool had_pose = had_pose_;
  previous_goal_ = goal_;
  ShiftStream(had_pose);
  if (!had_pose) return true;  // the first pose
  if (now_ns - last_pose_ns_ > SecondsToNs(config_.transition_after)) return true;  // after a hold
  return jump;
}

void LimiterCore::ShiftStream(bool had_pose) {
  earlier_stream_ = had_pose ? previous_stream_ : stream_;
  previous_stream_ = stream_;
  previous_stream_step_ = stream_step_;
}

LimiterCore::Started LimiterCore::StartTransition(const msg::BodyPose& pose, int64_t now_ns, msg::JointCommand& out) {
  last_source_seq_ = pose.source_seq();
  last_command_pose_seq_ = pose.seq();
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
      std::fprintf(stderr, "limiter: no transition to pose %llu (%s): %s; %s\n",
                   static_cast<unsigned long long>(pose.seq()), PlanStatusName(plan.status), plan.message.c_str(),
                   ends_in_contact ? "ramping within the rate limits instead" : "holding, planning again at the next pose");
    }
    if (ends_in_contact) return Started::kTrackInstead;
    // the current posture, at rest (start_ is it, clamped)
    FillPosture(start_.data(), zero_velocity_.data(), msg::COMMAND_HOLDING, out);
    return Started::kPublished;
  }
  if (plan.trajectory.duration() <= config_.limiter.nominal_period) return Started::kTrackInstead;  // at hand
  trajectory_ = std::move(plan.trajectory);
  transitioning_ = true;
  ++transitions_;
  std::printf("limiter: transition to pose %llu: %.3f s, %zu waypoints (%s), planned in %.1f ms\n",
              static_cast<unsigned long long>(pose.seq()), trajectory_.duration(), trajectory_.waypoints().size(),
              plan.direct ? "straight line" : "searched", plan.total_seconds * 1e3);
  std::fflush(stdout);
  transition_start_ns_ = now_ns - transition_period_ns_;  // the first sample is one period in
  next_transition_ns_ = now_ns;
  PlayTransition(now_ns, out);
  return Started::kPublished;
}

void LimiterCore::PlayTransition(int64_t now_ns, msg::JointCommand& out) {
  const double t = static_cast<double>(next_transition_ns_ - transition_start_ns_) * 1e-9;
  const bool last = t >= trajectory_.duration();
  trajectory_.Sample(std::min(t, trajectory_.duration()), sample_q_, sample_qd_, sample_qdd_);
  if (last) sample_qd_.setZero();
  FillPosture(sample_q_.data(), sample_qd_.data(), msg::COMMAND_TRANSITION, out);
  ++transition_commands_;
  next_transition_ns_ += transition_period_ns_;
  if (last) {
    transitioning_ = false;
    limiter_.Reset(std::span<const double>(sample_q_.data(), angles_.size()));  // tracking resumes from here
    last_free_ = true;
    last_pose_ns_ = now_ns;  // the next pose is tracked, not taken as a return after a hold
  }
}

uint32_t LimiterCore::ChainMask(int body) const {
  return body >= 0 && body < static_cast<int>(body_chain_.size()) ? body_chain_[static_cast<size_t>(body)] : 0u;
}

void LimiterCore::Guard() {
  if (!checker_) return;
  const double margin = config_.collision_margin;
  const int n = db_.num_joints();
  const uint32_t all = n >= 32 ? 0xFFFFFFFFu : (1u << n) - 1u;
  int b1 = -1, b2 = -1;
  // a posture is safe when it is clear and so is where it comes to rest if DB brakes from it at once
  auto safe = [&]() {
    if (!checker_->IsFree(limiter_.position().data(), margin, &b1, &b2)) return false;
    limiter_.StopPosture(stop_);
    return checker_->IsFree(stop_.data(), margin, &b1, &b2);
  };
  if (safe()) {
    last_free_ = true;
    return;
  }
  if (!last_free_) return;  // already in contact: nothing clear to keep
  ++guard_interventions_;
  // the chains that move the two shapes against each other: their joints brake, then each of them
  // that can take its step without contact (posture alone) takes it back, one at a time
  const uint32_t chains = (ChainMask(b1) ^ ChainMask(b2)) != 0 ? ChainMask(b1) ^ ChainMask(b2) : all;
  std::copy(limiter_.position().begin(), limiter_.position().end(), candidate_.begin());
  limiter_.BrakedPosture(braked_);
  std::copy(candidate_.begin(), candidate_.end(), trial_.begin());
  for (int j = 0; j < n; ++j)
    if (chains & (1u << j)) trial_[j] = braked_[j];
  uint32_t brake = chains;
  if (checker_->IsFree(trial_.data(), margin, &b1, &b2)) {
    for (int j = 0; j < n; ++j) {
      if (!(chains & (1u << j)) || candidate_[j] == braked_[j]) continue;
      trial_[j] = candidate_[j];
      if (checker_->IsFree(trial_.data(), margin, &b1, &b2)) {
        brake &= ~(1u << j);
      } else {
        trial_[j] = braked_[j];
      }
    }
  }
  limiter_.BrakeJoints(brake);
  if (safe()) return;
  limiter_.BrakeJoints(all);
  if (safe()) return;
  ++guard_unresolved_;
  last_free_ = false;
}

void LimiterCore::FillFromLimiter(msg::JointCommand& c) {
  c.seq(commands_++);
  c.period_ns(SecondsToNs(limiter_.period()));
  c.num_joints(static_cast<uint32_t>(db_.num_joints()));
  std::copy(limiter_.position().begin(), limiter_.position().end(), c.position().begin());
  std::copy(limiter_.velocity().begin(), limiter_.velocity().end(), c.velocity().begin());
  c.saturated(limiter_.saturated_mask());
  c.saturations(limiter_.total_saturations());
}

void LimiterCore::FillTracking(const PoseInfo& info, msg::JointCommand& c) {
  last_source_seq_ = info.source_seq;
  last_command_pose_seq_ = info.seq;
  FillFromLimiter(c);
  c.source_seq(info.source_seq);
  c.pose_seq(info.seq);
  c.stamps(info.stamps);
  c.stamps().limiter_done_ns(0);
  c.status(msg::COMMAND_TRACKING);
}

void LimiterCore::FillHeld(msg::JointCommand& c) {
  FillFromLimiter(c);
  c.source_seq(last_source_seq_);
  c.pose_seq(last_command_pose_seq_);
  c.stamps(msg::StageStamps());  // no upstream stage: nothing new was captured
  c.status(msg::COMMAND_HOLDING);
  ++held_;
}

void LimiterCore::FillPosture(const double* q, const double* qd, uint8_t status, msg::JointCommand& c) {
  const size_t n = angles_.size();
  c.seq(commands_++);
  c.period_ns(transition_period_ns_);
  c.num_joints(static_cast<uint32_t>(n));
  for (size_t j = 0; j < n; ++j) {
    const Joint& jt = db_.joint(static_cast<int>(j));
    c.position()[j] = std::clamp(q[j], jt.lower, jt.upper);
    c.velocity()[j] = std::clamp(qd[j], -jt.velocity, jt.velocity);
  }
  c.saturated(0);
  c.saturations(limiter_.total_saturations());
  c.source_seq(last_source_seq_);
  c.pose_seq(poses_seen_.highest());
  c.stamps(msg::StageStamps());
  c.status(status);
  if (status == msg::COMMAND_HOLDING) ++held_;
}

std::string LimiterCore::Summary(const std::string& name) const {
  std::string s = name + ": " + std::to_string(commands_) + " commands (" + std::to_string(held_) + " held), " +
                  std::to_string(poses_seen_.dropped()) + " poses dropped, first pose " + std::to_string(first_pose_seq_) +
                  ", last pose " + std::to_string(poses_seen_.highest()) + ", " +
                  std::to_string(rejected_) + " rejected, " +
                  std::to_string(out_of_order_) + " out of order, " + std::to_string(limiter_.total_saturations()) +
                  " saturations";
  if (checker_) {
    s += ", collision guard " + std::to_string(guard_interventions_) + " (" + std::to_string(guard_unresolved_) +
         " unresolved)";
  }
  if (planner_) {
    s += ", " + std::to_string(transitions_) + " transitions (" + std::to_string(transition_commands_) +
         " commands, " + std::to_string(poses_during_transitions_) + " poses during them, " +
         std::to_string(transition_failures_) + " failed plans, " + std::to_string(jumps_in_place_) +
         " joint jumps with the posture in place, " + std::to_string(fast_steps_) +
         " with its speed built over the poses before)";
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
