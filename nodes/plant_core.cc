#include "nodes/plant_core.h"

#include <algorithm>
#include <stdexcept>

namespace mimic::nodes {

PlantNodeCore::PlantNodeCore(const KinematicModel& db, const PlantConfig& config, TickClock& clock)
    : db_(db),
      controller_(db, config),
      clock_(clock),
      switch_after_ns_(static_cast<int64_t>(config.hold_timeout * 1e9)) {
  if (db.num_joints() > static_cast<int>(msg::MAX_JOINTS)) {
    throw std::invalid_argument("PlantNodeCore: the model has more joints than PlantState holds");
  }
}

bool PlantNodeCore::FromFollowedWriter(const PlantCommand& in) {
  // the writer followed, or a new one: the first heard, the DDS owner, or the next heard after the
  // followed one fell silent
  const bool same = have_writer_ && in.writer == writer_;
  if (!same && have_writer_ && !exclusive_ownership_ && in.receive_ns - writer_heard_ns_ <= switch_after_ns_) {
    return false;
  }
  if (!same) {
    have_writer_ = true;
    writer_ = in.writer;
    seq_.Reset();
    ++counters_.writers;
  }
  writer_heard_ns_ = in.receive_ns;
  return true;
}

bool PlantNodeCore::Valid(const msg::JointCommand& c) const {
  const int n = db_.num_joints();
  if (c.num_joints() != static_cast<uint32_t>(n)) return false;
  if (c.period_ns() <= 0 || c.period_ns() > kMaxPeriodNs) return false;
  if (c.status() != msg::COMMAND_TRACKING && c.status() != msg::COMMAND_HOLDING &&
      c.status() != msg::COMMAND_TRANSITION) {
    return false;
  }
  for (int j = 0; j < n; ++j) {
    const double q = c.position()[j];
    const Joint& joint = db_.joint(j);
    if (!std::isfinite(q) || !std::isfinite(c.velocity()[j])) return false;
    if (q < joint.lower - kMaxOutsideLimits || q > joint.upper + kMaxOutsideLimits) return false;
  }
  return true;
}

void PlantNodeCore::Take(const PlantCommand& in, int64_t now_ns) {
  const msg::JointCommand& c = in.command;
  const int n = db_.num_joints();
  ++counters_.received;
  if (!FromFollowedWriter(in)) {
    ++counters_.foreign;
    ++counters_.rejected;
    return;
  }
  if (!Valid(c)) {
    ++counters_.invalid;
    ++counters_.rejected;
    return;
  }
  // the followed writer's numbers: a gap is commands lost (as many as the time since its last
  // command can explain); their motion time (taken to be this command's period each) belongs
  // before this one on the playout's timeline
  const double since_s = static_cast<double>(std::max<int64_t>(in.receive_ns - seq_heard_ns_, 0)) * 1e-9;
  const uint64_t max_gap = kGapSlack + static_cast<uint64_t>(std::min(since_s, 1e6) * kMaxCommandRateHz);
  const uint64_t dropped_before = seq_.dropped();
  const SeqTracker::Event event = seq_.Observe(c.seq(), max_gap);
  seq_heard_ns_ = in.receive_ns;
  counters_.lost = seq_.dropped();  // over every writer followed (one that came late is no longer lost)
  if (event == SeqTracker::Event::kDuplicate || event == SeqTracker::Event::kOutOfOrder) {
    ++counters_.stale;
    ++counters_.rejected;
    return;
  }
  if (event == SeqTracker::Event::kRestart) ++counters_.seq_restarts;
  const uint64_t gap = event == SeqTracker::Event::kGap ? seq_.dropped() - dropped_before : 0;
  last_command_seq_ = c.seq();
  double period = static_cast<double>(c.period_ns()) * 1e-9;
  if (gap <= kMaxGapRepaired) period *= static_cast<double>(gap + 1);
  int clamped = 0;
  const int64_t vertex = controller_.AddTarget(std::span<const double>(c.position().data(), static_cast<size_t>(n)),
                                               period, &clamped, c.status() != msg::COMMAND_HOLDING,
                                               static_cast<double>(std::max<int64_t>(now_ns - in.receive_ns, 0)) * 1e-9);
  vertex_status_[static_cast<size_t>(vertex) % vertex_status_.size()] = c.status();
  if (clamped > 0) ++counters_.clamped;
  if (c.status() != msg::COMMAND_TRACKING) return;
  if (pending_count_ == pending_.size()) {
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_count_;
    ++counters_.pending_overflows;
  }
  Pending& p = pending_[(pending_head_ + pending_count_) % pending_.size()];
  ++pending_count_;
  p.vertex = vertex;
  p.record.source_seq(c.source_seq());
  p.record.pose_seq(c.pose_seq());
  p.record.command_seq(c.seq());
  p.record.stamps(c.stamps());
  p.record.stamps().plant_receive_ns(in.receive_ns);
}

PlantTickOutput PlantNodeCore::Step(const Tick& tick, std::span<const PlantCommand> commands) {
  // the commands that arrived since the last tick, in order
  for (const PlantCommand& c : commands) Take(c, tick.wake_ns);

  // the PD tick (and the physics of any ticks missed just before it)
  controller_.Tick(1 + tick.skipped);
  const int64_t applied_ns = clock_.NowNs();
  counters_.missed_deadlines += tick.skipped;

  // latency records of the commands this tick applied for the first time
  const int64_t through = controller_.interpolator().applied_through();
  const int64_t current = controller_.interpolator().current_vertex();
  num_records_ = 0;
  while (pending_count_ > 0 && pending_[pending_head_].vertex <= through) {
    Pending& p = pending_[pending_head_];
    p.record.seq(record_seq_++);
    p.record.pd_tick(static_cast<uint64_t>(tick.index));
    p.record.superseded(p.vertex < current);
    p.record.stamps().plant_apply_ns(applied_ns);
    records_[num_records_++] = p.record;
    state_.source_seq(p.record.source_seq());
    state_.stamps(p.record.stamps());
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_count_;
  }
  counters_.records += num_records_;

  // a planned transition is under way while the reference heads for (or, waiting for the next
  // sample, stands at) a transition command, until fresh commands stop
  const bool transition = !controller_.holding() && current > 0 &&
                          vertex_status_[static_cast<size_t>(current) % vertex_status_.size()] ==
                              msg::COMMAND_TRANSITION;
  if (transition && !in_transition_) ++counters_.transitions;
  in_transition_ = transition;

  FillState(tick);
  return {std::span<const msg::LatencyRecord>(records_.data(), num_records_), &state_};
}

void PlantNodeCore::FillState(const Tick& tick) {
  const size_t n = static_cast<size_t>(db_.num_joints());
  state_.seq(static_cast<uint64_t>(tick.index));
  state_.tick_ns(tick.deadline_ns);
  state_.wake_ns(tick.wake_ns);
  state_.sim_time(controller_.plant().time());
  state_.command_seq(last_command_seq_);
  state_.holding(controller_.holding());
  state_.transition(in_transition_);
  state_.transitions(counters_.transitions);
  state_.num_joints(static_cast<uint32_t>(n));
  std::copy_n(controller_.position().begin(), n, state_.position().begin());
  std::copy_n(controller_.velocity().begin(), n, state_.velocity().begin());
  std::copy_n(controller_.torque().begin(), n, state_.torque().begin());
  std::copy_n(controller_.reference().begin(), n, state_.reference().begin());
  std::copy_n(controller_.tracking_error().begin(), n, state_.tracking_error().begin());
  state_.tracking_error_rms(controller_.tracking_error_rms());
  state_.missed_deadlines(static_cast<uint64_t>(counters_.missed_deadlines));
  state_.torque_saturations(controller_.plant().total_torque_saturations());
  state_.commands_received(counters_.received);
  state_.commands_clamped(counters_.clamped);
  state_.commands_rejected(counters_.rejected);
}

}  // namespace mimic::nodes
