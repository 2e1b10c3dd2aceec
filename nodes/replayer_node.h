#pragma once
/// mimic-replayer's application object. Two modes:
/// * a trial (ReplayerCore, nodes/replayer.h): the performer model once on mimic/model, then every
///   frame on mimic/markers at its capture instant plus the collection latency;
/// * a joint file (`--joints`, JointPlaybackCore, nodes/joint_playback.h): every frame of the clip on
///   mimic/body_pose, for the limiter and the plant without the ik.
/// Both publish sample k = 0, 1, ... on absolute deadlines from one start instant; a late sample is
/// published at once and counted, never skipped. The node waits (up to --wait) for a subscriber
/// first; in the trial mode also until the subscribers have the model, so the first frames are not
/// lost to discovery.

#include <cstdint>
#include <memory>
#include <string>

#include "core/kinematics/kinematic_model.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/joint_playback.h"
#include "nodes/node_options.h"
#include "nodes/participant.h"
#include "nodes/replayer.h"
#include "nodes/status.h"
#include "nodes/topics.h"

namespace mimic::nodes {

/// The replayer node's configuration; Validate() names the field of a bad value.
struct ReplayerNodeConfig {
  NodeOptions node;             ///< DDS, status, duration
  ReplayerConfig trial;         ///< the trial mode (trial.seconds: stop after this long, as --duration)
  JointPlaybackConfig joints;   ///< the joint-file mode when joints.joints is set (speed, loop, start from `trial`)
  double wait_s = 10.0;         ///< s to wait for a subscriber before starting
  int rt_priority = 0;          ///< SCHED_FIFO priority of the loop and the DDS threads; 0: normal scheduling
  double spin_us = 0.0;         ///< us before each deadline the loop polls the clock instead of sleeping

  bool plays_joints() const { return !joints.joints.empty(); }
  /// Throws std::invalid_argument naming the field (also --trial/--model given with --joints).
  void Validate() const;
};

class ReplayerNode {
 public:
  /// Enters the real-time policy (before loading: a restarted replayer is back sooner on a busy
  /// host; before the participant: its threads inherit it), reads the trial and model or the joint
  /// file (throws naming the file), creates the participant and the writers.
  explicit ReplayerNode(const ReplayerNodeConfig& config);
  ~ReplayerNode();

  /// The start-up line: what is played, how many markers or frames, at what rate.
  std::string Banner() const;
  /// Waits for subscribers, then publishes until the end, --seconds/--duration or a stop request.
  void Run();
  /// The totals: samples published, refused by the writer, late by more than 1 ms.
  std::string Summary() const;

 private:
  template <class T, class Fill, class Stamp, class Extra>
  void PublishOnDeadlines(Writer<T>& writer, typename T::Msg& msg, Fill fill, Stamp stamp, Extra extra);
  void PlayTrial();
  void PlayJoints();

  ReplayerNodeConfig config_;
  std::string realtime_error_;  // why the real-time policy was not entered ("" when it was or not asked)
  std::unique_ptr<ReplayerCore> trial_;          // the trial mode
  std::unique_ptr<JointPlaybackCore> playback_;  // the joint-file mode
  Participant participant_;
  ClockResponder clock_responder_;  // the dashboard's clock round trips
  std::unique_ptr<Writer<ModelTopic>> model_writer_;
  std::unique_ptr<Writer<MarkersTopic>> markers_;
  std::unique_ptr<Writer<BodyPoseTopic>> poses_;
  StatusReporter status_;
  const char* noun_ = "frames";
  uint64_t late_ = 0;
};

}  // namespace mimic::nodes
