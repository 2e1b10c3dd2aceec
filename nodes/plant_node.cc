#include "nodes/plant_node.h"

#include <cmath>
#include <cstdio>

#include "nodes/realtime.h"

namespace mimic::nodes {

void PlantNodeConfig::Validate(int num_joints) const {
  plant.Validate(num_joints);
  if (state_every < 1 || state_every > 420) {
    throw std::invalid_argument("PlantNodeConfig.state_every: expected 1-420, got " + std::to_string(state_every));
  }
  if (spin_ns < 0 || spin_ns > 2'000'000) {
    throw std::invalid_argument("PlantNodeConfig.spin_ns: expected 0-2000000 ns, got " + std::to_string(spin_ns));
  }
  if (rt_priority < 0 || rt_priority > 99) {
    throw std::invalid_argument("PlantNodeConfig.rt_priority: expected 0-99, got " + std::to_string(rt_priority));
  }
}

PlantNode::PlantNode(const KinematicModel& db, const PlantNodeConfig& config)
    : db_(db),
      config_(config),
      controller_(db, config.plant),
      clock_(config.spin_ns),
      scheduler_(clock_, kPlantRateHz),
      participant_(config.node.dds),
      command_reader_(participant_,
                      [this](const msg::JointCommand& c, int64_t receive_ns) {
                        incoming_.Push(Incoming{c, receive_ns});
                      }),
      state_writer_(participant_),
      latency_writer_(participant_) {
  if (db.num_joints() > static_cast<int>(msg::MAX_JOINTS)) {
    throw std::invalid_argument("PlantNode: the model has more joints than PlantState holds");
  }
  config_.Validate(db.num_joints());
}

PlantNode::~PlantNode() {
  publishing_ = false;
  if (publisher_.joinable()) publisher_.join();
}

void PlantNode::Run() {
  publishing_ = true;
  publisher_ = std::thread([this] { Publish(); });
  if (const std::string failed = EnterRealtime(config_.rt_priority); !failed.empty()) {
    std::fprintf(stderr, "%s: the PD loop runs at normal priority (%s)\n", config_.node.dds.name.c_str(),
                 failed.c_str());
  }
  const int64_t start_ns = clock_.NowNs() + 10'000'000;
  const int64_t stop_ns = config_.node.duration > 0 ? start_ns + SecondsToNs(config_.node.duration) : INT64_MAX;
  scheduler_.Start(start_ns);
  while (!StopRequested()) {
    const Tick tick = scheduler_.Next();
    if (tick.deadline_ns >= stop_ns) break;
    RunTick(tick);
  }
  publishing_ = false;
  publisher_.join();
}

void PlantNode::RunTick(const Tick& tick) {
  const int n = db_.num_joints();
  // the commands that arrived since the last tick, in order
  while (const Incoming* in = incoming_.Front()) {
    const msg::JointCommand& c = in->command;
    received_.fetch_add(1, std::memory_order_relaxed);
    if (c.num_joints() != static_cast<uint32_t>(n)) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      incoming_.Pop();
      continue;
    }
    if (have_command_seq_ && c.seq() > last_command_seq_ + 1) {
      lost_.fetch_add(c.seq() - last_command_seq_ - 1, std::memory_order_relaxed);
    }
    have_command_seq_ = true;
    last_command_seq_ = c.seq();
    int clamped = 0;
    const int64_t vertex = controller_.AddTarget(std::span<const double>(c.position().data(), static_cast<size_t>(n)),
                                                 static_cast<double>(c.period_ns()) * 1e-9, &clamped,
                                                 c.status() != msg::COMMAND_HOLDING);
    vertex_status_[static_cast<size_t>(vertex) % vertex_status_.size()] = c.status();
    if (clamped > 0) clamped_.fetch_add(1, std::memory_order_relaxed);
    if (c.status() == msg::COMMAND_TRACKING) {
      if (pending_count_ == pending_.size()) {  // cannot happen with the playout's 32 vertices
        pending_head_ = (pending_head_ + 1) % pending_.size();
        --pending_count_;
        pending_overflows_.fetch_add(1, std::memory_order_relaxed);
      }
      Pending& p = pending_[(pending_head_ + pending_count_) % pending_.size()];
      ++pending_count_;
      p.vertex = vertex;
      p.record.source_seq(c.source_seq());
      p.record.pose_seq(c.pose_seq());
      p.record.command_seq(c.seq());
      p.record.stamps(c.stamps());
      p.record.stamps().plant_receive_ns(in->receive_ns);
    }
    incoming_.Pop();
  }

  // the PD tick (and the physics of any ticks missed just before it)
  controller_.Tick(1 + tick.skipped);
  const int64_t applied_ns = clock_.NowNs();
  ticks_.store(controller_.tick_count(), std::memory_order_relaxed);
  missed_.store(scheduler_.missed(), std::memory_order_relaxed);

  // latency records of the commands this tick applied for the first time
  const int64_t through = controller_.interpolator().applied_through();
  const int64_t current = controller_.interpolator().current_vertex();
  while (pending_count_ > 0 && pending_[pending_head_].vertex <= through) {
    Pending& p = pending_[pending_head_];
    p.record.seq(record_seq_++);
    p.record.pd_tick(static_cast<uint64_t>(tick.index));
    p.record.superseded(p.vertex < current);
    p.record.stamps().plant_apply_ns(applied_ns);
    records_out_.Push(p.record);
    state_.source_seq(p.record.source_seq());
    state_.stamps(p.record.stamps());
    pending_head_ = (pending_head_ + 1) % pending_.size();
    --pending_count_;
  }

  // a planned transition is under way while the play-head moves towards (or, waiting for the next
  // sample, stands at) a transition command, until fresh commands stop
  const bool transition = !controller_.holding() && current > 0 &&
                          vertex_status_[static_cast<size_t>(current) % vertex_status_.size()] ==
                              msg::COMMAND_TRANSITION;
  if (transition && !in_transition_) ++transitions_;
  in_transition_ = transition;

  FillState(tick);
  states_out_.Push(state_);
}

void PlantNode::FillState(const Tick& tick) {
  const size_t n = static_cast<size_t>(db_.num_joints());
  state_.seq(static_cast<uint64_t>(tick.index));
  state_.tick_ns(tick.deadline_ns);
  state_.wake_ns(tick.wake_ns);
  state_.sim_time(controller_.plant().time());
  state_.command_seq(last_command_seq_);
  state_.holding(controller_.holding());
  state_.transition(in_transition_);
  state_.transitions(transitions_);
  state_.num_joints(static_cast<uint32_t>(n));
  std::copy_n(controller_.position().begin(), n, state_.position().begin());
  std::copy_n(controller_.velocity().begin(), n, state_.velocity().begin());
  std::copy_n(controller_.torque().begin(), n, state_.torque().begin());
  std::copy_n(controller_.reference().begin(), n, state_.reference().begin());
  std::copy_n(controller_.tracking_error().begin(), n, state_.tracking_error().begin());
  state_.tracking_error_rms(controller_.tracking_error_rms());
  state_.missed_deadlines(static_cast<uint64_t>(scheduler_.missed()));
  state_.torque_saturations(controller_.plant().total_torque_saturations());
  state_.commands_received(received_.load(std::memory_order_relaxed));
  state_.commands_clamped(clamped_.load(std::memory_order_relaxed));
}

void PlantNode::Publish() {
  StatusReporter status(config_.node.dds.name, config_.node.status_period, "capture->applied");
  LatencyWindow jitter(8192);
  double error_sq = 0.0;
  uint64_t error_ticks = 0, lost_reported = 0, received_reported = 0;
  uint64_t torque_saturations = 0;  // from the newest state: the PD loop's own counters
  bool holding = true;
  int64_t window_start = MonotonicNs();
  status.MaybePrint(window_start);
  auto drain = [&] {
    while (const msg::LatencyRecord* r = records_out_.Front()) {
      latency_writer_.Write(*r);
      records_.fetch_add(1, std::memory_order_relaxed);
      if (r->stamps().capture_ns() > 0) status.AddLatency(r->stamps().plant_apply_ns() - r->stamps().capture_ns());
      records_out_.Pop();
    }
    while (const msg::PlantState* s = states_out_.Front()) {
      status.CountEvent();
      jitter.Add(s->wake_ns() - s->tick_ns());
      error_sq += s->tracking_error_rms() * s->tracking_error_rms();
      ++error_ticks;
      torque_saturations = s->torque_saturations();
      holding = s->holding();
      if (s->seq() % static_cast<uint64_t>(config_.state_every) == 0) state_writer_.Write(*s);
      states_out_.Pop();
    }
  };
  while (publishing_.load()) {
    states_out_.WaitUntil(MonotonicNs() + 50'000'000);
    drain();
    const int64_t now = MonotonicNs();
    const uint64_t lost = lost_.load();  // seq gaps: lost on the way or in a full queue
    status.CountDrop(lost - lost_reported);
    lost_reported = lost;
    const uint64_t received = received_.load();
    const double seconds = static_cast<double>(now - window_start) * 1e-9;
    char extra[400];
    std::snprintf(extra, sizeof extra,
                  "cmds %.1f Hz | jitter p99 %.0f us | missed %lld | tracking rms %.3f deg | torque sat %llu | "
                  "clamped %llu | %s | upstream deadline misses %llu, liveliness lost %llu",
                  seconds > 0 ? static_cast<double>(received - received_reported) / seconds : 0.0,
                  static_cast<double>(jitter.Percentile(99)) * 1e-3, static_cast<long long>(missed_.load()),
                  error_ticks ? std::sqrt(error_sq / static_cast<double>(error_ticks)) * 180.0 / M_PI : 0.0,
                  static_cast<unsigned long long>(torque_saturations),
                  static_cast<unsigned long long>(clamped_.load()), holding ? "holding" : "tracking",
                  static_cast<unsigned long long>(command_reader_.deadlines_missed()),
                  static_cast<unsigned long long>(command_reader_.liveliness_lost()));
    if (status.MaybePrint(now, extra)) {
      jitter.Reset();
      error_sq = 0.0;
      error_ticks = 0;
      received_reported = received;
      window_start = now;
    }
  }
  drain();  // what the last ticks queued
}

std::string PlantNode::Summary() const {
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "%s: %lld ticks, %lld missed deadlines, %llu commands (%llu lost, %llu clamped, %llu rejected), "
                "%llu latency records",
                config_.node.dds.name.c_str(), static_cast<long long>(ticks_.load()),
                static_cast<long long>(missed_.load()), static_cast<unsigned long long>(received_.load()),
                static_cast<unsigned long long>(lost_.load()),
                static_cast<unsigned long long>(clamped_.load()), static_cast<unsigned long long>(rejected_.load()),
                static_cast<unsigned long long>(records_.load()));
  return buf;
}

}  // namespace mimic::nodes
