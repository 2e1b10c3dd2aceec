#include "nodes/plant_node.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "core/fidelity/fidelity.h"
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
    : config_(config),
      clock_(config.spin_ns),
      core_(db, config.plant, clock_),
      scheduler_(clock_, kPlantRateHz),
      participant_(config.node.dds),
      clock_responder_(participant_),
      command_reader_(participant_,
                      [this](const msg::JointCommand& c, int64_t receive_ns,
                             const eprosima::fastdds::dds::SampleInfo& info) {
                        // the writer's GUID: the core follows one writer (plant_core.h)
                        PlantCommand in{c, receive_ns, {}};
                        const eprosima::fastrtps::rtps::octet* guid = info.publication_handle.value;
                        std::memcpy(in.writer.data(), guid, in.writer.size());
                        incoming_.Push(in);
                      }),
      state_writer_(participant_),
      latency_writer_(participant_) {
  config_.Validate(db.num_joints());
  if (config_.node.status_period > 0) {
    // the figures of the status period: a window of it, in buckets of a fifth
    LiveFidelityConfig c;
    c.window = config_.node.status_period;
    c.bucket = config_.node.status_period / 5;
    fidelity_ = std::make_unique<FidelityFeed>(MocapJoints(db), db.num_joints(), c);
    pose_reader_ = std::make_unique<ObserverReader<BodyPoseTopic>>(
        participant_, [this](const msg::BodyPose& p, int64_t) { poses_in_.Push(p); });
  }
  core_.set_exclusive_ownership(command_reader_.get()->get_qos().ownership().kind ==
                                eprosima::fastdds::dds::EXCLUSIVE_OWNERSHIP_QOS);
}

PlantNode::~PlantNode() {
  publishing_ = false;
  if (publisher_.joinable()) publisher_.join();
}

std::string PlantNode::Banner() const {
  const PlantNodeConfig& c = config_;
  char line[512];
  std::snprintf(line, sizeof line, "domain %d, transport %s%s, PD 420 Hz, %d substeps, self-collisions %s, state every %d ticks",
                c.node.dds.domain, c.node.dds.transport.c_str(),
                c.node.dds.transport != "shm" ? "" : c.node.dds.shared_memory ? " (shared memory)" : " (loopback UDP)",
                c.plant.pd.substeps, c.plant.pd.self_collisions ? "on" : "off", c.state_every);
  return line;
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
  // the commands that arrived since the last tick, in order (the queue holds no more than a batch)
  size_t count = 0;
  while (const PlantCommand* in = incoming_.Front()) {
    if (count == batch_.size()) break;
    batch_[count++] = *in;
    incoming_.Pop();
  }
  const PlantTickOutput out = core_.Step(tick, std::span<const PlantCommand>(batch_.data(), count));
  for (const msg::LatencyRecord& r : out.records) records_out_.Push(r);
  states_out_.Push(*out.state);
  const PlantCounters& c = core_.counters();
  ticks_.store(core_.controller().tick_count(), std::memory_order_relaxed);
  missed_.store(c.missed_deadlines, std::memory_order_relaxed);
  received_.store(c.received, std::memory_order_relaxed);
  lost_.store(c.lost, std::memory_order_relaxed);
  clamped_.store(c.clamped, std::memory_order_relaxed);
  rejected_.store(c.rejected, std::memory_order_relaxed);
  foreign_.store(c.foreign, std::memory_order_relaxed);
  invalid_.store(c.invalid, std::memory_order_relaxed);
  stale_.store(c.stale, std::memory_order_relaxed);
  last_seq_.store(core_.last_command_seq(), std::memory_order_relaxed);
  writers_.store(c.writers, std::memory_order_relaxed);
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
    while (const msg::BodyPose* p = poses_in_.Front()) {
      if (fidelity_) fidelity_->AddPose(*p);
      poses_in_.Pop();
    }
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
      if (fidelity_) fidelity_->AddPlantState(*s);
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
    if (!status.Due(now)) continue;
    const double seconds = static_cast<double>(now - window_start) * 1e-9;
    // the robot against the performer over the period (mimic-dashboard's figure)
    char fidelity[160] = "fidelity --";
    if (fidelity_) {
      const LiveFidelityView f = fidelity_->View();
      if (f.valid) {
        std::snprintf(fidelity, sizeof fidelity, "fidelity lag 0 RMS %.2f deg, best lag %.0f ms%s RMS %.2f deg",
                      f.rms_zero * 180.0 / M_PI, f.lag * 1e3, f.best_at_limit ? " (limit)" : "",
                      f.rms_best * 180.0 / M_PI);
      }
    }
    char extra[640];
    std::snprintf(extra, sizeof extra,
                  "cmds %.1f Hz | jitter p99 %.0f us | missed %lld | tracking rms %.3f deg | %s | torque sat %llu | "
                  "clamped %llu | rejected %llu (foreign %llu, invalid %llu) | %s | upstream deadline misses %llu, "
                  "liveliness lost %llu",
                  seconds > 0 ? static_cast<double>(received - received_reported) / seconds : 0.0,
                  static_cast<double>(jitter.Percentile(99)) * 1e-3, static_cast<long long>(missed_.load()),
                  error_ticks ? std::sqrt(error_sq / static_cast<double>(error_ticks)) * 180.0 / M_PI : 0.0, fidelity,
                  static_cast<unsigned long long>(torque_saturations),
                  static_cast<unsigned long long>(clamped_.load()), static_cast<unsigned long long>(rejected_.load()),
                  static_cast<unsigned long long>(foreign_.load()), static_cast<unsigned long long>(invalid_.load()),
                  holding ? "holding" : "tracking",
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
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s: %lld ticks, %lld missed deadlines, %llu commands (%llu lost, %llu clamped, %llu rejected: "
                "%llu foreign, %llu invalid), %llu writers followed, %llu latency records",
                config_.node.dds.name.c_str(), static_cast<long long>(ticks_.load()),
                static_cast<long long>(missed_.load()), static_cast<unsigned long long>(received_.load()),
                static_cast<unsigned long long>(lost_.load()),
                static_cast<unsigned long long>(clamped_.load()), static_cast<unsigned long long>(rejected_.load()),
                static_cast<unsigned long long>(foreign_.load()), static_cast<unsigned long long>(invalid_.load()),
                static_cast<unsigned long long>(writers_.load()), static_cast<unsigned long long>(records_.load()));
  return buf;
}

}  // namespace mimic::nodes
