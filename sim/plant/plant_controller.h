#pragma once
/// The plant without DDS: joint commands in, a 420 Hz PD tick at a time, DB's state out. The mimic-plant
/// node feeds it from mimic/joint_command on the ticks of a TickScheduler; tests feed it directly.
///
/// Per tick n: the reference moves on to its value for the end of the tick, t_n+1 (TargetInterpolator),
/// the PD law and physics run over [t_n, t_n+1] (PdPlant), and the tracking error is the reference
/// minus DB's position, both at t_n+1.

#include <cstdint>
#include <span>
#include <vector>

#include "core/kinematics/kinematic_model.h"
#include "sim/plant/pd_plant.h"
#include "sim/plant/target_interpolator.h"

namespace mimic {

struct PlantConfig {
  PdPlantConfig pd;            ///< PD law and physics
  TargetInterpolatorConfig playout;  ///< the playout of the commands (prediction and blend)
  double hold_timeout = 0.1;   ///< s without a command before the plant reports that it holds
  /// the reference's acceleration into the PD law (PdPlant); off by default: with it DB followed the
  /// bundled clip less closely and moved more sharply (tests/bench/playout_benchmark, BM_PlantDance)
  bool acceleration_feedforward = false;

  /// Throws std::invalid_argument naming the field.
  void Validate(int num_joints) const;
};

class PlantController {
 public:
  /// DB of this source tree; starts at DB's zero, at rest. Throws std::invalid_argument or
  /// MujocoLoadError.
  explicit PlantController(const KinematicModel& db, const PlantConfig& config = {});

  int num_joints() const { return plant_.num_joints(); }
  double tick_period() const { return plant_.tick_period(); }

  /// Puts DB and the reference at `q` (rad), at rest.
  void Reset(std::span<const double> q);
  /// A joint command: targets (rad, DB order) `period` s of motion after the previous command (see
  /// TargetInterpolator). Returns its vertex id; `clamped` (optional) gets how many joints were
  /// outside DB's limits (they are clamped). `fresh` = made from new motion; a held command (the
  /// limiter holding while its upstream is silent) is played the same but does not end `holding()`.
  /// `age`: s from its arrival to the next Tick (TargetInterpolator::AddTarget).
  int64_t AddTarget(std::span<const double> q, double period, int* clamped = nullptr, bool fresh = true,
                    double age = 0.0);
  /// Runs the next tick; `ticks` > 1 when the ticks before it were missed: the reference moves on by
  /// all of them and the physics coasts through the missed ones with the torques held.
  void Tick(int64_t ticks = 1);

  /// Ticks run or coasted since Reset.
  int64_t tick_count() const { return tick_count_; }
  /// Whether no fresh command came for longer than the hold timeout (or none yet).
  bool holding() const;

  // The last tick.
  std::span<const double> reference() const { return interpolator_.reference(); }  ///< rad, for t_n+1
  std::span<const double> position() const { return position_; }   ///< rad, at t_n+1
  std::span<const double> velocity() const { return velocity_; }   ///< rad/s, at t_n+1
  std::span<const double> torque() const { return plant_.torque(); }  ///< N m, applied over the tick
  std::span<const double> tracking_error() const { return error_; }  ///< rad, reference - position
  /// RMS of tracking_error over the joints, rad.
  double tracking_error_rms() const { return error_rms_; }

  const PdPlant& plant() const { return plant_; }
  const TargetInterpolator& interpolator() const { return interpolator_; }

 private:
  PlantConfig config_;
  PdPlant plant_;
  TargetInterpolator interpolator_;
  std::vector<double> position_, velocity_, error_;
  double error_rms_ = 0.0;
  int64_t tick_count_ = 0;
  int64_t last_command_tick_ = -1;
};

}  // namespace mimic
