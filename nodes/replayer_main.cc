// mimic-replayer: plays a recorded trial through the OPTOTRAK timing model in real time, on
// absolute deadlines, as mimic/markers; publishes the performer model on mimic/model. With
// --joints FILE it plays a joint trajectory CSV (mimic-convert, mimic-concat) as mimic/body_pose
// instead, for the limiter and the plant without the ik (nodes/joint_playback.h).
#include <memory>

#include "nodes/node_runner.h"
#include "nodes/replayer_node.h"
#include "sim/plant/tick_clock.h"

int main(int argc, char** argv) {
  using namespace mimic::nodes;
  const std::string name = "mimic-replayer";
  ReplayerNodeConfig config;
  config.node.status_period = 2.0;
  config.spin_us = static_cast<double>(mimic::MonotonicTickClock::kDefaultSpinNs) * 1e-3;
  ReplayerConfig& t = config.trial;
  Flags flags(name, "Plays a C3D/TRC trial as an OPTOTRAK would deliver it (marker strobes, frame rate from the marker "
                    "count), in real time, on mimic/markers; publishes the performer model on mimic/model.");
  AddNodeFlags(flags, config.node, name);
  flags.String("trial", &t.trial, "C3D or TRC file to play (e.g. build/data/synthetic/dance.c3d)");
  flags.String("model", &t.model, "performer model YAML (mimic-calibrate): marker names and order");
  flags.String("joints", &config.joints.joints,
               "instead of a trial: a joint trajectory CSV (mimic-convert, mimic-concat) played as mimic/body_pose "
               "to the limiter and plant (no ik); takes --speed --loop --start --seconds --lead-in");
  flags.Double("lead-in", &config.joints.lead_in,
               "with --joints: s the first frame is repeated before the clip, while the limiter moves the robot "
               "there (0 for a clip that starts at the robot's posture, e.g. mimic-concat --from-zero)", 0, 600);
  flags.String("system", &t.system, "OPTOTRAK system", {"certus", "3020"});
  flags.Double("marker-frequency", &t.marker_frequency, "marker frequency, Hz (0: the system's maximum)", 0, 4600);
  flags.Double("rate", &t.rate, "frame rate, Hz (0: f_marker / (N + 2))", 0, 4600);
  flags.Double("speed", &t.speed, "wall time per trial time", 0.01, 100);
  flags.Bool("loop", &t.loop, "restart the trial at its end");
  flags.Double("start", &t.start, "trial time to start from, s", 0, 1e6);
  flags.Double("seconds", &t.seconds, "stop after this long, s (0: at the trial's end; as --duration)", 0, 1e7);
  flags.Double("noise-mm", &t.noise_mm, "Gaussian noise per coordinate, mm", 0, 100);
  flags.Double("occlusion", &t.occlusion, "fraction of marker samples dropped in bursts", 0, 0.49);
  flags.Double("burst-frames", &t.burst_frames, "mean occlusion burst, frames", 1, 1e4);
  flags.Double("latency-ms", &t.latency_ms, "collection latency from frame complete to publish, ms", 0, 1000);
  flags.Int("seed", &t.seed, "seed of noise and occlusions", 0, 1 << 30);
  flags.Bool("trc-y-up", &t.trc_y_up, "the TRC trial is Y up (rotate into z up)");
  flags.Double("wait", &config.wait_s, "wait this long for a subscriber before starting, s", 0, 600);
  flags.Int("rt-priority", &config.rt_priority, "SCHED_FIFO priority of the loop (0: normal scheduling)", 0, 99);
  flags.Double("spin-us", &config.spin_us,
               "us before each frame's deadline the loop polls the clock instead of sleeping (hides timer wake-up "
               "latency at that CPU cost per frame); 0: sleep only", 0, 5000);
  if (!ParseNodeFlags(flags, argc, argv, name)) return 0;
  config.joints.speed = t.speed;
  config.joints.loop = t.loop;
  config.joints.start = t.start;
  if (!ValidateNodeConfig(config, name)) return 2;
  return RunNode(name, [&] { return std::make_unique<ReplayerNode>(config); });
}
