#include "nodes/ik_node.h"

#include <cstdio>
#include <stdexcept>

#include "nodes/clock.h"
#include "nodes/realtime.h"
#include "nodes/stop_signal.h"

namespace mimic::nodes {
namespace msg = mimic_msgs::msg;

namespace {
// a jump of the marker stream's numbers beyond this is a new stream, not a loss (3 h at 95.8 Hz)
constexpr uint64_t kMaxFrameGap = 1'000'000;
}  // namespace

void IkNodeConfig::Validate() const {
  if (model.empty()) throw std::invalid_argument("--model: a performer model file is required");
  if (ownership_strength < 0) throw std::invalid_argument("--ownership-strength: must be >= 0");
}

IkNode::IkNode(const IkNodeConfig& config)
    : config_(config),
      core_(LoadPerformerModel(config.model), config.ik),
      realtime_error_(EnterRealtime(config.rt_priority)),
      frames_(std::make_unique<NewestSlot<msg::MarkerFrame>>()),
      models_(std::make_unique<NewestSlot<msg::PerformerModel>>()),
      participant_(config.node.dds),
      clock_responder_(participant_),
      // a hot standby: the limiter (--exclusive-poses) follows the strongest ik whose liveliness holds
      poses_(participant_, Ownership{config.ownership_strength > 0, static_cast<uint32_t>(config.ownership_strength)}),
      model_reader_(participant_, [this](const msg::PerformerModel& m, int64_t) { models_->Put(m); }),
      marker_reader_(participant_, [this](const msg::MarkerFrame& f, int64_t) { frames_->Put(f); }),
      pose_(std::make_unique<msg::BodyPose>()),
      status_(config.node.dds.name, config.node.status_period, "capture->ik done") {}

std::string IkNode::Banner() const {
  char line[512];
  std::snprintf(line, sizeof line, "model %s, %d markers, %s bounds, %s solver%s, domain %d, transport %s%s%s",
                config_.model.c_str(),
                core_.num_markers(), config_.ik.bounds == IkBounds::kDb ? "db" : "human",
                config_.ik.solver == IkSolver::kCeres ? "ceres" : "tiny",
                config_.ownership_strength > 0
                    ? (", exclusive poses of strength " + std::to_string(config_.ownership_strength)).c_str()
                    : "",
                config_.node.dds.domain, config_.node.dds.transport.c_str(),
                realtime_error_.empty() ? "" : ", normal scheduling: ", realtime_error_.c_str());
  return line;
}

void IkNode::Run() {
  const int64_t start_ns = MonotonicNs();
  const int64_t stop_ns = config_.node.duration > 0 ? start_ns + SecondsToNs(config_.node.duration) : INT64_MAX;
  while (!StopRequested() && MonotonicNs() < stop_ns) {
    frames_->WaitUntil(std::min(MonotonicNs() + 100'000'000, stop_ns));
    if (const msg::PerformerModel* m = models_->TakeNewest()) {
      const int matched = core_.SetStreamOrder(*m);
      std::printf("%s: marker order from mimic/model (%u markers, %d in the model)\n", config_.node.dds.name.c_str(),
                  m->num_markers(), matched);
      std::fflush(stdout);
    }
    if (const msg::MarkerFrame* f = frames_->TakeNewest()) SolveFrame(*f);
    const IkStats& s = core_.stats();
    char extra[256];
    std::snprintf(extra, sizeof(extra),
                  "dropped %llu | residual rms %.2f mm | iterations %d | reinit %lld held %lld failed %lld | "
                  "flips %lld (%lld at reinit) | bad %llu",
                  static_cast<unsigned long long>(frames_seen_.dropped()), core_.last().rms_residual * 1e3,
                  core_.last().iterations, static_cast<long long>(s.reinitialised), static_cast<long long>(s.held),
                  static_cast<long long>(s.failed), static_cast<long long>(s.flips),
                  static_cast<long long>(s.flips_reinitialised),
                  static_cast<unsigned long long>(core_.bad_coordinates()));
    status_.MaybePrint(MonotonicNs(), extra);
  }
}

void IkNode::SolveFrame(const msg::MarkerFrame& frame) {
  const int64_t ik_start_ns = MonotonicNs();
  // frames skipped between this one and the last solved (dropped here or lost on the way)
  switch (frames_seen_.Observe(frame.seq(), kMaxFrameGap)) {
    case SeqTracker::Event::kOutOfOrder:
    case SeqTracker::Event::kDuplicate:
      ++skipped_out_of_order_;  // older than a frame already solved: its pose would go back in time
      return;
    case SeqTracker::Event::kRestart:
      std::printf("%s: the marker stream restarted (frame %llu)\n", config_.node.dds.name.c_str(),
                  static_cast<unsigned long long>(frame.seq()));
      std::fflush(stdout);
      break;
    case SeqTracker::Event::kFirst: first_frame_ = frame.seq(); break;
    default: break;
  }
  have_frame_ = true;
  last_frame_ = frame.seq();
  // a hot standby numbers its poses by the capture frame, as the primary does: the hand-over is a
  // gap in one stream, not a restart of another
  const uint64_t pose_seq = config_.ownership_strength > 0 ? frame.seq() : poses_published_;
  core_.Solve(frame, ik_start_ns, pose_seq, frames_seen_.dropped(), MonotonicNs, *pose_);
  ++poses_published_;
  poses_.Write(*pose_);
  status_.CountEvent();
  status_.AddLatency(pose_->stamps().ik_done_ns() - pose_->stamps().capture_ns());
}

std::string IkNode::Summary() const {
  const IkStats& s = core_.stats();
  char line[512];
  std::snprintf(line, sizeof line,
                "%s: %llu poses, %llu frames dropped, %llu out of order, %llu restarts, first frame %llu, last frame "
                "%llu, %lld re-initialised, %lld flips (%lld at a re-initialisation)",
                config_.node.dds.name.c_str(), static_cast<unsigned long long>(poses_published_),
                static_cast<unsigned long long>(frames_seen_.dropped()),
                static_cast<unsigned long long>(skipped_out_of_order_),
                static_cast<unsigned long long>(frames_seen_.restarts()), static_cast<unsigned long long>(first_frame_),
                static_cast<unsigned long long>(last_frame_), static_cast<long long>(s.reinitialised),
                static_cast<long long>(s.flips), static_cast<long long>(s.flips_reinitialised));
  return line;
}

}  // namespace mimic::nodes
