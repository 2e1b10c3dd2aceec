#pragma once
/// Joining joint trajectories (JointClip) into one, with planned transitions between them: what
/// mimic-concat does (the paper's long dance was such a chain of short captures).
///
/// The output timeline, at a uniform frame rate:
///   [from zero] clip 1, transition, clip 2, transition, ..., clip N [, to zero]
/// A transition goes from the last frame of one clip to the first frame of the next along a path
/// of TransitionPlanner (collision-free, within DB's limits, timed under DB's velocity and
/// acceleration limits), at rest at both ends, with `pause` seconds held still before and after.
/// Every part is stretched to a whole number of frame periods by holding its last posture, so each
/// part starts on a frame: a clip recorded at the output rate keeps its frames exactly (a frame
/// within 2 us of a grid instant is taken as it is: CSV times have 6 decimals); another is
/// resampled (joints and root position linearly, root orientation by slerp).
/// During a transition the root pose (the performer's, informative only) moves from the one clip's
/// to the other's, slerped over the transition's time.
///
/// Note: a clip that ends in motion stops at once where its transition begins (a transition starts
/// at rest); the limiter's acceleration limits smooth that on the robot.

#include <stdexcept>
#include <string>
#include <vector>

#include "sim/planning/joint_clip.h"
#include "sim/planning/transition_planner.h"

namespace mimic {

/// Settings of a concatenation. Validate() checks them.
struct ConcatOptions {
  /// Output frame rate (Hz), >= 0; 0: the frame rate of the first clip with two or more frames.
  double rate_hz = 0.0;
  /// Seconds held still before and after each transition, >= 0.
  double pause = 0.0;
  /// Clamp every frame of every clip into DB's position limits (counted in the result). Without
  /// it, a transition whose end is outside the limits fails, naming the joint; other frames are
  /// copied as they are (the limiter enforces DB's limits when the file is played).
  bool clamp_to_limits = false;
  /// Begin with a transition from DB's zero posture (standing, arms down) to the first clip.
  bool from_zero = false;
  /// End with a transition from the last clip back to the zero posture.
  bool to_zero = false;

  /// Throws std::invalid_argument naming the field.
  void Validate() const;
};

/// A clip and the name messages use for it (its file name).
struct NamedClip {
  std::string name;
  JointClip clip;
};

/// One planned transition of a concatenation.
struct TransitionReport {
  std::string from;       ///< "clip (last frame)" or "zero posture"
  std::string to;         ///< "clip (first frame)" or "zero posture"
  double start = 0.0;     ///< output time (s) the transition (its first pause) begins
  double duration = 0.0;  ///< the motion (s), without the pauses
  int waypoints = 0;      ///< corners of the path, ends included
  bool direct = false;    ///< the straight line was free
  double planning_seconds = 0.0;
};

/// A concatenation.
struct ConcatResult {
  JointClip clip;                             ///< the joined trajectory, frames from 0 s at rate_hz
  double rate_hz = 0.0;                       ///< its frame rate (Hz)
  std::vector<TransitionReport> transitions;  ///< in order
  int clamped_values = 0;                     ///< joint values clamped into the limits
};

/// Thrown when a concatenation cannot be made; the message names the clips and, for a transition,
/// the planner's reason (e.g. "goal posture in collision: torso with r_hand (12.0 mm deep)").
class ConcatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Joins `clips` (at least one; each of the planner's joint count) with transitions planned by
/// `planner` (file comment). Throws ConcatError (no clips, a clip of the wrong size, no rate, a
/// transition the planner cannot make) or std::invalid_argument (options).
ConcatResult ConcatenateClips(const std::vector<NamedClip>& clips, TransitionPlanner& planner,
                              const ConcatOptions& options);

}  // namespace mimic
