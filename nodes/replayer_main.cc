// mimic-replayer: plays a recorded trial through the OPTOTRAK timing model in real time, on
// absolute deadlines, as mimic/markers; publishes the performer model on mimic/model. With
// --joints FILE it plays a joint trajectory CSV (mimic-convert, mimic-concat) as mimic/body_pose
// instead, for the limiter and the plant without the ik (nodes/joint_playback.h).
#include <algorithm>
#include <cstdio>
#include <iostream>

#include "nodes/clock.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/flags.h"
#include "nodes/joint_playback.h"
#include "nodes/participant.h"
#include "nodes/realtime.h"
#include "nodes/replayer.h"
#include "nodes/status.h"
#include "nodes/stop_signal.h"
#include "nodes/topics.h"
#include "sim/plant/tick_clock.h"

namespace mn = mimic::nodes;

namespace {

struct LoopOptions {
  double seconds = 0.0, wait_s = 10.0, status_period = 2.0;
  int rt_priority = 0;
  double spin_us = 0.0;
};

// Publishes sample k = 0, 1, ... on absolute deadlines from one start instant: fill(k, start_ns)
// fills `msg` with sample k and returns its due instant (-1: past the end); a late sample is published
// at once and counted, never skipped. stamp(now) adds the publish stamps, extra(k, late, buf, size)
// writes the status line's detail. Ends at the last sample, after o.seconds or on a stop request, and prints the totals
// of the `noun` (frames, poses) published.
template <class T, class Fill, class Stamp, class Extra>
void PublishOnDeadlines(mn::Writer<T>& writer, typename T::Msg& msg, mn::StatusReporter& status, const LoopOptions& o,
                        const char* noun, Fill fill, Stamp stamp, Extra extra) {
  mimic::MonotonicTickClock clock(static_cast<int64_t>(o.spin_us * 1e3));
  const int64_t start_ns = mn::MonotonicNs() + 20'000'000;
  const int64_t stop_ns = o.seconds > 0 ? start_ns + mn::SecondsToNs(o.seconds) : INT64_MAX;
  uint64_t late = 0;
  for (int64_t k = 0; !mn::StopRequested(); ++k) {
    const int64_t due = fill(k, start_ns);
    if (due < 0 || due >= stop_ns) break;
    clock.SleepUntilNs(due);
    const int64_t now = mn::MonotonicNs();
    if (now - due > 1'000'000) ++late;
    stamp(now);
    if (writer.Write(msg)) {
      status.CountEvent();
    } else {
      status.CountDrop();
    }
    status.AddLatency(now - msg.stamps().capture_ns());
    char detail[96];
    extra(k, late, detail, sizeof detail);
    status.MaybePrint(now, detail);
  }
  std::printf("mimic-replayer: published %llu %s, %llu refused, %llu late by more than 1 ms\n",
              static_cast<unsigned long long>(status.total_events()), noun,
              static_cast<unsigned long long>(status.total_drops()), static_cast<unsigned long long>(late));
}

// Joint playback: the clip's frames as mimic/body_pose on absolute deadlines.
int PlayJoints(const mn::JointPlaybackConfig& config, const mn::ParticipantOptions& dds, const LoopOptions& o) {
  const mimic::KinematicModel db = mimic::KinematicModel::Db();
  const mn::JointPlaybackCore core(db, config);
  if (const std::string rt = mn::EnterRealtime(o.rt_priority); !rt.empty()) {
    std::printf("mimic-replayer: normal scheduling (%s)\n", rt.c_str());
  }
  mn::Participant participant(dds);
  mn::ClockResponder clock_responder(participant);  // the dashboard's clock round trips
  mn::Writer<mn::BodyPoseTopic> poses(participant);
  std::printf("mimic-replayer: %s, joint playback of %d frames at %.2f Hz (%.2f s) after a %.2f s lead-in, as "
              "mimic/body_pose\n",
              config.joints.c_str(), core.clip().num_frames(), core.rate_hz(), core.clip().duration(), config.lead_in);
  std::fflush(stdout);
  poses.WaitForMatch(1, mn::MonotonicNs() + mn::SecondsToNs(o.wait_s));

  auto pose = std::make_unique<mimic_msgs::msg::BodyPose>();
  mn::StatusReporter status("mimic-replayer", o.status_period, "frame due->published");
  PublishOnDeadlines(
      poses, *pose, status, o, "poses",
      [&](int64_t k, int64_t start_ns) { return core.Fill(k, start_ns, *pose) ? pose->stamps().capture_ns() : -1; },
      [&](int64_t now) {
        pose->stamps().publish_ns(now);
        pose->stamps().ik_start_ns(now);
        pose->stamps().ik_done_ns(now);
      },
      [&](int64_t k, uint64_t late, char* buf, size_t size) {
        std::snprintf(buf, size, "%sframe %lld | late %llu | subscribers %d",
                      k < core.lead_in_frames() ? "lead-in, " : "", static_cast<long long>(core.ClipFrame(k) + 1),
                      static_cast<unsigned long long>(late), poses.matched());
      });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  mn::ReplayerConfig config;
  mn::ParticipantOptions dds;
  dds.name = "mimic-replayer";
  int rt_priority = 0;
  double status_period = 2.0, wait_s = 10.0;
  double spin_us = static_cast<double>(mimic::MonotonicTickClock::kDefaultSpinNs) * 1e-3;
  mn::Flags flags("mimic-replayer",
                  "Plays a C3D/TRC trial as an OPTOTRAK would deliver it (marker strobes, frame rate from the "
                  "marker count), in real time, on mimic/markers; publishes the performer model on mimic/model.");
  flags.String("trial", &config.trial, "C3D or TRC file to play (e.g. build/data/synthetic/dance.c3d)");
  flags.String("model", &config.model, "performer model YAML (mimic-calibrate): marker names and order");
  mn::JointPlaybackConfig joints;
  flags.String("joints", &joints.joints,
               "instead of a trial: a joint trajectory CSV (mimic-convert, mimic-concat) played as mimic/body_pose "
               "to the limiter and plant (no ik); takes --speed --loop --start --seconds --lead-in");
  flags.Double("lead-in", &joints.lead_in,
               "with --joints: s the first frame is repeated before the clip, while the limiter moves the robot "
               "there (0 for a clip that starts at the robot's posture, e.g. mimic-concat --from-zero)",
               0, 600);
  flags.String("system", &config.system, "OPTOTRAK system", {"certus", "3020"});
  flags.Double("marker-frequency", &config.marker_frequency, "marker frequency, Hz (0: the system's maximum)", 0, 4600);
  flags.Double("rate", &config.rate, "frame rate, Hz (0: f_marker / (N + 2))", 0, 4600);
  flags.Double("speed", &config.speed, "wall time per trial time", 0.01, 100);
  flags.Bool("loop", &config.loop, "restart the trial at its end");
  flags.Double("start", &config.start, "trial time to start from, s", 0, 1e6);
  flags.Double("seconds", &config.seconds, "stop after this long, s (0: at the trial's end)", 0, 1e7);
  flags.Double("noise-mm", &config.noise_mm, "Gaussian noise per coordinate, mm", 0, 100);
  flags.Double("occlusion", &config.occlusion, "fraction of marker samples dropped in bursts", 0, 0.49);
  flags.Double("burst-frames", &config.burst_frames, "mean occlusion burst, frames", 1, 1e4);
  flags.Double("latency-ms", &config.latency_ms, "collection latency from frame complete to publish, ms", 0, 1000);
  flags.Int("seed", &config.seed, "seed of noise and occlusions", 0, 1 << 30);
  flags.Bool("trc-y-up", &config.trc_y_up, "the TRC trial is Y up (rotate into z up)");
  flags.String("transport", &dds.transport, "DDS transport", {"shm", "udp"});
  flags.Int("domain", &dds.domain, "DDS domain id", 0, 232);
  flags.String("qos", &dds.qos_file, "QoS profiles file (default nodes/qos/mimic_qos.xml)");
  flags.Double("wait", &wait_s, "wait this long for a subscriber before starting, s", 0, 600);
  flags.Int("rt-priority", &rt_priority, "SCHED_FIFO priority of the loop (0: normal scheduling)", 0, 99);
  flags.Double("spin-us", &spin_us,
               "us before each frame's deadline the loop polls the clock instead of sleeping (hides timer wake-up "
               "latency at that CPU cost per frame); 0: sleep only",
               0, 5000);
  flags.Double("status-period", &status_period, "seconds between status lines (0: none)", 0, 3600);
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
    if (!joints.joints.empty()) {
      if (!config.trial.empty() || !config.model.empty()) {
        throw std::invalid_argument("--joints: plays a joint trajectory instead of a trial; drop --trial and --model");
      }
      joints.speed = config.speed;
      joints.loop = config.loop;
      joints.start = config.start;
      joints.Validate();
    } else {
      config.Validate();
    }
  } catch (const std::exception& e) {
    std::cerr << "mimic-replayer: " << e.what() << "\n";
    return 2;
  }
  mn::InstallStopHandler();
  const LoopOptions loop{config.seconds, wait_s, status_period, rt_priority, spin_us};
  if (!joints.joints.empty()) {
    try {
      return PlayJoints(joints, dds, loop);
    } catch (const std::exception& e) {
      std::cerr << "mimic-replayer: " << e.what() << "\n";
      return 1;
    }
  }
  try {
    // before loading the trial (a restarted replayer is back sooner on a busy host) and before the
    // participant (its threads inherit the real-time policy)
    if (const std::string rt = mn::EnterRealtime(rt_priority); !rt.empty()) {
      std::printf("mimic-replayer: normal scheduling (%s)\n", rt.c_str());
    }
    mn::ReplayerCore core(config);
    mn::Participant participant(dds);
    mn::ClockResponder clock_responder(participant);  // the dashboard's clock round trips
    mn::Writer<mn::ModelTopic> model_writer(participant);
    mn::Writer<mn::MarkersTopic> markers(participant);
    auto model_msg = std::make_unique<mimic_msgs::msg::PerformerModel>();
    core.FillModel(0, mn::MonotonicNs(), *model_msg);
    model_writer.Write(*model_msg);
    std::printf("mimic-replayer: %s, %d markers at %.2f Hz (%s, marker frequency %.0f Hz), %lld frames per pass\n",
                config.trial.c_str(), core.num_markers(), core.frame_rate() * config.speed, config.system.c_str(),
                core.timing().marker_frequency, static_cast<long long>(core.frames_per_pass()));
    std::fflush(stdout);
    const int64_t wait_until_ns = mn::MonotonicNs() + mn::SecondsToNs(wait_s);
    markers.WaitForMatch(1, wait_until_ns);
    // and until the subscribers have the model (reliable): then they have discovered this participant's
    // writers too, and the first frames are not lost to discovery (which takes longer on a lossy network)
    if (markers.matched() > 0) {
      const double left_s = std::max<double>(0.0, static_cast<double>(wait_until_ns - mn::MonotonicNs()) * 1e-9);
      model_writer.get()->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(left_s));
    }

    // frame k is due at its capture instant plus the collection latency
    auto frame = std::make_unique<mimic_msgs::msg::MarkerFrame>();
    mn::StatusReporter status("mimic-replayer", status_period, "capture->published");
    const int64_t latency_ns = mn::SecondsToNs(config.latency_ms * 1e-3);
    PublishOnDeadlines(
        markers, *frame, status, loop, "frames",
        [&](int64_t k, int64_t start_ns) {
          return core.Fill(k, start_ns, *frame) ? frame->stamps().capture_ns() + latency_ns : -1;
        },
        [&](int64_t now) { frame->stamps().publish_ns(now); },
        [&](int64_t, uint64_t late, char* buf, size_t size) {
          std::snprintf(buf, size, "frame %llu loop %u | late %llu | subscribers %d",
                        static_cast<unsigned long long>(frame->frame()), frame->loop(),
                        static_cast<unsigned long long>(late), markers.matched());
        });
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-replayer: " << e.what() << "\n";
    return 1;
  }
}
