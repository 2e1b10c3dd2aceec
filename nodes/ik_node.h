#pragma once
/// mimic-ik's application object: every mimic/markers frame through IkNodeCore (nodes/ik_core.h) to
/// mimic/body_pose. The node only moves samples: the DDS callbacks put frames into a newest-wins
/// slot, the loop takes the newest and solves it; frames that arrive while it solves are dropped
/// (newest wins) and counted with the frames lost on the way (SeqTracker). A frame older than one
/// already solved is skipped (counted out of order); a frame numbered from 0 again, or far below the
/// last, is a restart of the marker stream (a new replayer).

#include <cstdint>
#include <memory>
#include <string>

#include "core/timing/seq_tracker.h"
#include "nodes/clock_responder.h"
#include "nodes/endpoint.h"
#include "nodes/ik_core.h"
#include "nodes/newest_slot.h"
#include "nodes/node_options.h"
#include "nodes/participant.h"
#include "nodes/status.h"
#include "nodes/topics.h"

namespace mimic::nodes {

/// The ik node's configuration; Validate() names the field of a bad value.
struct IkNodeConfig {
  NodeOptions node;            ///< DDS, status, duration
  std::string model;           ///< performer model YAML (mimic-calibrate)
  IkOptions ik;                ///< the per-frame estimator (bounds, solver, priors)
  int ownership_strength = 0;  ///< 0: shared mimic/body_pose; N > 0: exclusive of strength N (a hot standby)
  int rt_priority = 0;         ///< SCHED_FIFO priority of the loop and the DDS threads; 0: normal scheduling

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

class IkNode {
 public:
  /// Loads the model (throws naming the file), enters the real-time policy (before the participant,
  /// whose threads inherit it), creates the participant, the body-pose writer and the readers.
  explicit IkNode(const IkNodeConfig& config);

  /// The start-up line: model, markers, bounds, solver, ownership.
  std::string Banner() const;
  /// Solves frames until a stop is requested or the configured duration has passed.
  void Run();
  /// The totals: poses, frames dropped, first and last frame, re-initialisations, flips.
  std::string Summary() const;

 private:
  void SolveFrame(const mimic_msgs::msg::MarkerFrame& frame);

  IkNodeConfig config_;
  IkNodeCore core_;
  std::string realtime_error_;  // why the real-time policy was not entered ("" when it was or not asked)
  std::unique_ptr<NewestSlot<mimic_msgs::msg::MarkerFrame>> frames_;
  std::unique_ptr<NewestSlot<mimic_msgs::msg::PerformerModel>> models_;
  Participant participant_;
  ClockResponder clock_responder_;  // the dashboard's clock round trips
  Writer<BodyPoseTopic> poses_;
  Reader<ModelTopic> model_reader_;
  Reader<MarkersTopic> marker_reader_;
  std::unique_ptr<mimic_msgs::msg::BodyPose> pose_;
  StatusReporter status_;
  SeqTracker frames_seen_;          // the marker stream's numbers: drops, reordering, restarts
  uint64_t poses_published_ = 0;    // this node's own pose numbers (shared mode)
  uint64_t first_frame_ = 0, last_frame_ = 0, skipped_out_of_order_ = 0;
  bool have_frame_ = false;
};

}  // namespace mimic::nodes
