#include "nodes/replayer_node.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "nodes/clock.h"
#include "nodes/realtime.h"
#include "nodes/stop_signal.h"
#include "sim/plant/tick_clock.h"

namespace mimic::nodes {
namespace msg = mimic_msgs::msg;

void ReplayerNodeConfig::Validate() const {
  if (plays_joints()) {
    if (!trial.trial.empty() || !trial.model.empty()) {
      throw std::invalid_argument("--joints: plays a joint trajectory instead of a trial; drop --trial and --model");
    }
    joints.Validate();
  } else {
    trial.Validate();
  }
}

ReplayerNode::ReplayerNode(const ReplayerNodeConfig& config)
    : config_(config),
      realtime_error_(EnterRealtime(config.rt_priority)),
      trial_(config.plays_joints() ? nullptr : std::make_unique<ReplayerCore>(config.trial)),
      playback_(config.plays_joints() ? std::make_unique<JointPlaybackCore>(KinematicModel::Db(), config.joints) : nullptr),
      participant_(config.node.dds),
      clock_responder_(participant_),
      status_(config.node.dds.name, config.node.status_period,
              config.plays_joints() ? "frame due->published" : "capture->published") {
  if (trial_) {
    model_writer_ = std::make_unique<Writer<ModelTopic>>(participant_);
    markers_ = std::make_unique<Writer<MarkersTopic>>(participant_);
  } else {
    poses_ = std::make_unique<Writer<BodyPoseTopic>>(participant_);
    noun_ = "poses";
  }
}

ReplayerNode::~ReplayerNode() = default;

std::string ReplayerNode::Banner() const {
  char line[768];
  if (trial_) {
    std::snprintf(line, sizeof line, "%s, %d markers at %.2f Hz (%s, marker frequency %.0f Hz), %lld frames per pass",
                  config_.trial.trial.c_str(), trial_->num_markers(), trial_->frame_rate() * config_.trial.speed,
                  config_.trial.system.c_str(), trial_->timing().marker_frequency,
                  static_cast<long long>(trial_->frames_per_pass()));
  } else {
    std::snprintf(line, sizeof line,
                  "%s, joint playback of %d frames at %.2f Hz (%.2f s) after a %.2f s lead-in, as mimic/body_pose",
                  config_.joints.joints.c_str(), playback_->clip().num_frames(), playback_->rate_hz(),
                  playback_->clip().duration(), config_.joints.lead_in);
  }
  std::string s = line;
  s += ", domain " + std::to_string(config_.node.dds.domain) + ", transport " + config_.node.dds.transport;
  if (!realtime_error_.empty()) s += ", normal scheduling (" + realtime_error_ + ")";
  return s;
}

void ReplayerNode::Run() {
  if (trial_) {
    PlayTrial();
  } else {
    PlayJoints();
  }
}

// Sample k is due at fill(k, start_ns) (-1: past the end); stamp(now) adds the publish stamps,
// extra(k, buf, size) writes the status line's detail. Ends at the last sample, after --seconds or
// --duration, or on a stop request.
template <class T, class Fill, class Stamp, class Extra>
void ReplayerNode::PublishOnDeadlines(Writer<T>& writer, typename T::Msg& msg, Fill fill, Stamp stamp, Extra extra) {
  MonotonicTickClock clock(static_cast<int64_t>(config_.spin_us * 1e3));
  const int64_t start_ns = MonotonicNs() + 20'000'000;
  double seconds = config_.trial.seconds;
  if (config_.node.duration > 0) seconds = seconds > 0 ? std::min(seconds, config_.node.duration) : config_.node.duration;
  const int64_t stop_ns = seconds > 0 ? start_ns + SecondsToNs(seconds) : INT64_MAX;
  for (int64_t k = 0; !StopRequested(); ++k) {
    const int64_t due = fill(k, start_ns);
    if (due < 0 || due >= stop_ns) break;
    clock.SleepUntilNs(due);
    const int64_t now = MonotonicNs();
    if (now - due > 1'000'000) ++late_;
    stamp(now);
    if (writer.Write(msg)) {
      status_.CountEvent();
    } else {
      status_.CountDrop();
    }
    status_.AddLatency(now - msg.stamps().capture_ns());
    char detail[96];
    extra(k, detail, sizeof detail);
    status_.MaybePrint(now, detail);
  }
}

void ReplayerNode::PlayTrial() {
  auto model_msg = std::make_unique<msg::PerformerModel>();
  trial_->FillModel(0, MonotonicNs(), *model_msg);
  model_writer_->Write(*model_msg);
  const int64_t wait_until_ns = MonotonicNs() + SecondsToNs(config_.wait_s);
  markers_->WaitForMatch(1, wait_until_ns);
  // and until the subscribers have the model (reliable): then they have discovered this participant's
  // writers too, and the first frames are not lost to discovery (which takes longer on a lossy network)
  if (markers_->matched() > 0) {
    const double left_s = std::max<double>(0.0, static_cast<double>(wait_until_ns - MonotonicNs()) * 1e-9);
    model_writer_->get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(left_s));
  }
  // frame k is due at its capture instant plus the collection latency
  auto frame = std::make_unique<msg::MarkerFrame>();
  const int64_t latency_ns = SecondsToNs(config_.trial.latency_ms * 1e-3);
  PublishOnDeadlines(
      *markers_, *frame,
      [&](int64_t k, int64_t start_ns) {
        return trial_->Fill(k, start_ns, *frame) ? frame->stamps().capture_ns() + latency_ns : -1;
      },
      [&](int64_t now) { frame->stamps().publish_ns(now); },
      [&](int64_t, char* buf, size_t size) {
        std::snprintf(buf, size, "frame %llu loop %u | late %llu | subscribers %d",
                      static_cast<unsigned long long>(frame->frame()), frame->loop(),
                      static_cast<unsigned long long>(late_), markers_->matched());
      });
}

void ReplayerNode::PlayJoints() {
  poses_->WaitForMatch(1, MonotonicNs() + SecondsToNs(config_.wait_s));
  auto pose = std::make_unique<msg::BodyPose>();
  PublishOnDeadlines(
      *poses_, *pose,
      [&](int64_t k, int64_t start_ns) { return playback_->Fill(k, start_ns, *pose) ? pose->stamps().capture_ns() : -1; },
      [&](int64_t now) {
        pose->stamps().publish_ns(now);
        pose->stamps().ik_start_ns(now);
        pose->stamps().ik_done_ns(now);
      },
      [&](int64_t k, char* buf, size_t size) {
        std::snprintf(buf, size, "%sframe %lld | late %llu | subscribers %d",
                      k < playback_->lead_in_frames() ? "lead-in, " : "",
                      static_cast<long long>(playback_->ClipFrame(k) + 1), static_cast<unsigned long long>(late_),
                      poses_->matched());
      });
}

std::string ReplayerNode::Summary() const {
  char line[256];
  std::snprintf(line, sizeof line, "%s: published %llu %s, %llu refused, %llu late by more than 1 ms",
                config_.node.dds.name.c_str(), static_cast<unsigned long long>(status_.total_events()), noun_,
                static_cast<unsigned long long>(status_.total_drops()), static_cast<unsigned long long>(late_));
  return line;
}

}  // namespace mimic::nodes
