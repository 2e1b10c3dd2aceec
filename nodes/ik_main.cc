// mimic-ik: the per-frame motion estimator (paper Section 6) on every mimic/markers frame; publishes
// mimic/body_pose. Frames that arrive while it solves are dropped (newest wins) and counted.
#include <cstdio>
#include <iostream>
#include <memory>

#include "nodes/clock.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/flags.h"
#include "nodes/ik_node.h"
#include "nodes/newest_slot.h"
#include "nodes/participant.h"
#include "nodes/realtime.h"
#include "nodes/status.h"
#include "nodes/stop_signal.h"
#include "nodes/topics.h"

namespace mn = mimic::nodes;
namespace msg = mimic_msgs::msg;

int main(int argc, char** argv) {
  std::string model_path, bounds = "human", solver = "tiny";
  mimic::IkOptions options;
  mn::ParticipantOptions dds;
  dds.name = "mimic-ik";
  int rt_priority = 0, ownership_strength = 0;
  double status_period = 2.0;
  mn::Flags flags("mimic-ik", "Estimates the performer's root pose and joint angles from every marker frame "
                              "(warm-started bounded least squares, paper Eq. 9-10) and publishes mimic/body_pose.");
  flags.String("model", &model_path, "performer model YAML (mimic-calibrate)");
  flags.String("bounds", &bounds, "joint-angle bounds of Eq. 10", {"human", "db"});
  flags.String("solver", &solver, "per-frame solver", {"tiny", "ceres"});
  flags.Bool("strobe-correction", &options.strobe_correction, "correct each marker for its OPTOTRAK strobe instant");
  flags.Int("min-markers", &options.min_markers, "frames with fewer valid markers are held", 3, 128);
  flags.Int("max-iterations", &options.max_iterations, "solver iterations per frame", 2, 1000);
  flags.Double("singularity-damping", &options.singularity_damping,
               "gain of the continuity prior near a gimbal lock (0: off): of near-equivalent solutions "
               "the one nearest the previous frame", 0, 100);
  flags.Double("continuity-step", &options.continuity_step,
               "random-walk prior: a joint step of this (rad) costs one marker off by the RMS residual (0: off)", 0,
               10);
  flags.String("transport", &dds.transport, "DDS transport", {"shm", "udp"});
  flags.Int("domain", &dds.domain, "DDS domain id", 0, 232);
  flags.String("qos", &dds.qos_file, "QoS profiles file (default nodes/qos/mimic_qos.xml)");
  flags.Int("ownership-strength", &ownership_strength,
            "0: shared mimic/body_pose; N: exclusive, of strength N, for a hot standby (a second ik of lower "
            "strength; the limiter runs with --exclusive-poses and follows the strongest live one; poses are then "
            "numbered by the capture frame)",
            0, 1000000);
  flags.Int("rt-priority", &rt_priority, "SCHED_FIFO priority of the loop (0: normal scheduling)", 0, 99);
  flags.Double("status-period", &status_period, "seconds between status lines (0: none)", 0, 3600);
  try {
    if (flags.Parse(argc, argv) == mn::Flags::kHelp) return 0;
    if (model_path.empty()) throw mn::FlagError("--model: a performer model file is required");
    options.bounds = bounds == "db" ? mimic::IkBounds::kDb : mimic::IkBounds::kHuman;
    options.solver = solver == "ceres" ? mimic::IkSolver::kCeres : mimic::IkSolver::kTiny;
  } catch (const std::exception& e) {
    std::cerr << "mimic-ik: " << e.what() << "\n";
    return 2;
  }
  mn::InstallStopHandler();
  try {
    const mimic::PerformerModel model = mimic::LoadPerformerModel(model_path);
    mn::IkNodeCore core(model, options);
    auto frames = std::make_unique<mn::NewestSlot<msg::MarkerFrame>>();
    auto models = std::make_unique<mn::NewestSlot<msg::PerformerModel>>();
    // before the participant: its receive threads inherit the real-time policy
    if (const std::string rt = mn::EnterRealtime(rt_priority); !rt.empty()) {
      std::printf("mimic-ik: normal scheduling (%s)\n", rt.c_str());
    }
    mn::Participant participant(dds);
    mn::ClockResponder clock_responder(participant);  // the dashboard's clock round trips
    // a hot standby: the limiter (--exclusive-poses) follows the strongest ik whose liveliness holds
    mn::Writer<mn::BodyPoseTopic> poses(participant, mn::Ownership{ownership_strength > 0,
                                                                    static_cast<uint32_t>(ownership_strength)});
    mn::Reader<mn::ModelTopic> model_reader(participant, [&](const msg::PerformerModel& m, int64_t) { models->Put(m); });
    mn::Reader<mn::MarkersTopic> marker_reader(participant, [&](const msg::MarkerFrame& f, int64_t) { frames->Put(f); });
    std::printf("mimic-ik: model %s, %d markers, %s bounds, %s solver%s\n", model_path.c_str(), core.num_markers(),
                bounds.c_str(), solver.c_str(),
                ownership_strength > 0 ? (", exclusive poses of strength " + std::to_string(ownership_strength)).c_str()
                                       : "");
    std::fflush(stdout);

    auto pose = std::make_unique<msg::BodyPose>();
    mn::StatusReporter status("mimic-ik", status_period, "capture->ik done");
    uint64_t seq = 0, last_source = 0, first_source = 0;
    bool have_source = false;
    uint64_t lost = 0;
    while (!mn::StopRequested()) {
      frames->WaitUntil(mn::MonotonicNs() + 100'000'000);
      if (const msg::PerformerModel* m = models->TakeNewest()) {
        const int matched = core.SetStreamOrder(*m);
        std::printf("mimic-ik: marker order from mimic/model (%u markers, %d in the model)\n", m->num_markers(), matched);
        std::fflush(stdout);
      }
      const int64_t now = mn::MonotonicNs();
      if (const msg::MarkerFrame* f = frames->TakeNewest()) {
        // frames skipped between this one and the last solved (dropped here or lost on the way)
        if (have_source && f->seq() > last_source + 1) lost += f->seq() - last_source - 1;
        if (have_source && f->seq() < last_source) std::printf("mimic-ik: the marker stream restarted\n");
        if (!have_source) first_source = f->seq();
        have_source = true;
        last_source = f->seq();
        // a hot standby numbers its poses by the capture frame, as the primary does: the hand-over
        // is a gap in one stream, not a restart of another
        core.Solve(*f, now, ownership_strength > 0 ? f->seq() : seq, lost, mn::MonotonicNs, *pose);
        ++seq;
        poses.Write(*pose);
        status.CountEvent();
        status.AddLatency(pose->stamps().ik_done_ns() - pose->stamps().capture_ns());
      }
      const mimic::IkStats& s = core.stats();
      char extra[256];
      std::snprintf(extra, sizeof(extra),
                    "dropped %llu | residual rms %.2f mm | iterations %d | reinit %lld held %lld failed %lld | "
                    "flips %lld (%lld at reinit) | bad %llu",
                    static_cast<unsigned long long>(lost), core.last().rms_residual * 1e3, core.last().iterations,
                    static_cast<long long>(s.reinitialised), static_cast<long long>(s.held),
                    static_cast<long long>(s.failed), static_cast<long long>(s.flips),
                    static_cast<long long>(s.flips_reinitialised),
                    static_cast<unsigned long long>(core.bad_coordinates()));
      status.MaybePrint(mn::MonotonicNs(), extra);
    }
    const mimic::IkStats& s = core.stats();
    std::printf("mimic-ik: %llu poses, %llu frames dropped, first frame %llu, last frame %llu, %lld re-initialised, "
                "%lld flips (%lld at a re-initialisation)\n",
                static_cast<unsigned long long>(seq), static_cast<unsigned long long>(lost),
                static_cast<unsigned long long>(first_source), static_cast<unsigned long long>(last_source),
                static_cast<long long>(s.reinitialised), static_cast<long long>(s.flips),
                static_cast<long long>(s.flips_reinitialised));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "mimic-ik: " << e.what() << "\n";
    return 1;
  }
}
