#pragma once
/// Joint playback (`mimic-replayer --joints FILE`): plays a joint trajectory CSV (the format of
/// mimic-convert and mimic-concat, sim/planning/joint_clip.h) in real time as mimic/body_pose, in
/// place of the replayer -> ik part of the pipeline. The limiter and the plant run as always: the
/// limiter enforces DB's limits and plans the transition from the robot's posture to the first
/// frame, the plant plays the commands. A clip joined by mimic-concat therefore reaches the robot
/// with its planned transitions between clips intact (they are inside DB's limits).
///
/// The limiter drops the poses that arrive while it plays a planned transition, so a clip that does
/// not begin at the robot's posture would lose its first frames to the start-up transition: the
/// playback therefore begins with a lead-in (default 2 s, `--lead-in`), the clip's first frame
/// repeated at the clip's rate, during which the limiter moves the robot there. A clip made with
/// `mimic-concat --from-zero` begins at DB's zero posture, where the plant starts, and needs none.
///
/// Published pose k (counting every pose: lead-in, then the clip, over loops) is BodyPose seq = k,
/// source_seq = k, with the frame's 30 joint angles and root pose, status POSE_OK, no residual
/// (markers_used 0, iterations 0). Its stamps: capture_ns is its instant on the wall clock, start +
/// lead-in + (time_i - time_0) / speed (a loop adds the clip's duration plus one frame period); publish_ns,
/// ik_start_ns and ik_done_ns are all the instant it is written (no IK stage: the pose comes from a
/// file). The frame-building logic here knows no DDS (tests/nodes/joint_playback_test.cc).

#include <cstdint>
#include <string>

#include "core/kinematics/kinematic_model.h"
#include "idl/body_pose.h"
#include "sim/planning/joint_clip.h"

namespace mimic::nodes {

struct JointPlaybackConfig {
  std::string joints;   ///< joint trajectory CSV
  double speed = 1.0;   ///< wall time per clip time
  bool loop = false;    ///< restart the clip at its end
  double start = 0.0;   ///< clip time (from its first frame) to start from, s
  double lead_in = 2.0; ///< s of wall time the first frame is repeated before the clip plays (file comment)

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

class JointPlaybackCore {
 public:
  /// Reads the CSV for `db`'s joints. Throws JointClipError naming the file, line and column, or
  /// std::invalid_argument for a bad configuration or a `start` past the clip's end.
  JointPlaybackCore(const KinematicModel& db, const JointPlaybackConfig& config);

  const JointClip& clip() const { return clip_; }
  /// The clip's frame rate (Hz, JointClip::rate_hz) times the speed.
  double rate_hz() const { return rate_hz_ * config_.speed; }
  /// Frames in one pass (from `start` to the end).
  int64_t frames_per_pass() const { return static_cast<int64_t>(clip_.num_frames()) - first_; }
  /// Poses of the lead-in (published before the clip's first pass).
  int64_t lead_in_frames() const { return lead_frames_; }
  /// The clip's frame index (0-based, in the file) that published pose k shows.
  int64_t ClipFrame(int64_t k) const;

  /// Wall-clock offset (ns, from the start instant) of published frame k.
  int64_t CaptureOffsetNs(int64_t k) const;
  /// Fills `out` with published frame k; capture_ns = start_ns + CaptureOffsetNs(k), the other
  /// stamps 0 (the caller stamps the write). Allocates nothing. False past the end of a clip that
  /// does not loop.
  bool Fill(int64_t k, int64_t start_ns, mimic_msgs::msg::BodyPose& out) const;

 private:
  JointPlaybackConfig config_;
  JointClip clip_;
  int first_ = 0;          // the first frame played (from `start`)
  int64_t lead_frames_ = 0;
  double rate_hz_ = 0.0;   // of the clip
  double frame_period_ = 0.0;  // s, 1 / rate_hz_ (1/120 s for a single frame)
  double pass_ = 0.0;      // s of clip time per pass: its span from first_ plus one frame period
};

}  // namespace mimic::nodes
