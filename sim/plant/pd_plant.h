#pragma once
/// DB in MuJoCo 2.2 under a 420 Hz PD law (paper Section 7): the physics of the plant.
///
/// The URDF model has no actuators (MuJoCo 2.2 cannot add them to a URDF model; DESIGN section 4):
/// DB's hydraulics act as torque sources, so the PD torques are written to qfrc_applied. Each tick
/// reads the state at the tick's start (mj_step1), computes
///
///   tau = clamp( M(q) [qdd_ref + kp (q_ref - q) + kd (qd_ref - qd)] + k0 (q_ref - q) + c(q, qd) + b qd_ref,
///                -effort, +effort )
///
/// per joint, and holds it (zero-order hold, as a digital controller does) over `substeps` physics
/// steps of 1 / (420 substeps) s (default 2: a 1.19 ms step, under MuJoCo's 2 ms default, where the
/// joint-limit constraints (and contacts, if turned on) are well resolved; with contacts off the
/// tracking is the same to 0.003 deg from 1 to 16 substeps, so more would only cost time). Here
/// * kp (1/s^2) and kd (1/s) are per joint, set as a bandwidth: kp = w^2, kd = 2 zeta w;
/// * M(q) is MuJoCo's joint-space inertia (mj_mulM): the PD acts in acceleration units, so every
///   joint and every direction gets the same closed-loop bandwidth whatever the posture. qdd_ref,
///   the reference's acceleration (0 when not given), is the feedforward of the motion itself: with
///   it the error dynamics are those of the PD alone, so an accelerating reference is followed
///   without the lag a pure PD has. A plain
///   diagonal PD (tau_j = Kp_j e_j + Kd_j de_j) cannot be tuned for DB at 420 Hz: the eyes, and the
///   shoulder near 90 deg abduction (the T-pose: flexion and rotation axes line up), have modes of
///   ~1e-6 kg m^2 whose velocity answers a sampled torque within microseconds. Measured: a diagonal
///   PD with Kp = M_jj(0) w^2, Kd = 2 M_jj(0) w diverges in the T-pose even at w = 2 pi 1 Hz;
/// * k0 (N m/rad, small) is a plain stiffness on every joint beside it: those tiny-inertia modes get
///   almost no torque from M(q) [...] and would otherwise be held by the passive damping alone;
/// * c(q, qd) is MuJoCo's qfrc_bias (gravity and Coriolis/centrifugal terms at the measured state):
///   the gravity compensation;
/// * b qd_ref compensates the URDF's passive joint damping b (0.5 N m s/rad) by feedforward of the
///   reference velocity: without it the light joints (eyes, wrists, shoulder rotation) would lag
///   behind a moving reference; with the measured velocity instead (cancelling qfrc_passive) it
///   would be a sampled positive velocity feedback that destabilises those same fast modes;
/// * effort is DB's per-joint effort limit (URDF): every torque applied is inside it; clamped
///   joint-ticks are counted.
/// Self-contacts are off by default (mjDSBL_CONTACT): where limbs touch (legs crossing, an arm against
/// the torso) the contact forces push joints off the target (measured on a synthetic motion: the
/// worst joint error rises from 0.7 to 1.7 deg with contacts on); transition planning checks
/// collisions separately (sim/, OMPL). Joint limits stay on, as DB's mechanical stops.
/// Stepping allocates nothing.

#include <cstdint>
#include <span>
#include <stdexcept>
#include <vector>

#include "core/kinematics/kinematic_model.h"
#include "sim/mujoco_model.h"

namespace mimic {

/// The PD rate of the plant (paper Section 7), Hz.
inline constexpr int64_t kPlantRateHz = 420;

struct PdGains {
  std::vector<double> kp;  ///< per joint, 1/s^2 (acceleration per rad of error)
  std::vector<double> kd;  ///< per joint, 1/s (acceleration per rad/s of error)
  std::vector<double> k0;  ///< per joint, N m/rad: a stiffness beside the inertia-weighted PD
};

/// DB's gains: a closed-loop bandwidth per joint group, critically damped (see pd_plant.cc).
PdGains DefaultPdGains(const KinematicModel& db);

struct PdPlantConfig {
  int substeps = 2;              ///< physics steps per 420 Hz tick, 1-64 (timestep = 1/(420 substeps))
  bool self_collisions = false;  ///< contacts between DB's own links
  bool bias_compensation = true; ///< add c(q, qd) (gravity, Coriolis) and b qd_ref to the PD torques
  PdGains gains;                 ///< empty vectors: DefaultPdGains

  /// Throws std::invalid_argument naming the field.
  void Validate(int num_joints) const;
};

class PdPlant {
 public:
  /// DB of this source tree (sim/db/db.urdf), joints in `db`'s order. Throws MujocoLoadError or
  /// std::invalid_argument.
  PdPlant(const KinematicModel& db, const PdPlantConfig& config = {});
  /// The same with a model already loaded; every joint of `db` must exist in it by name.
  PdPlant(const KinematicModel& db, MjModelPtr model, const PdPlantConfig& config);

  int num_joints() const { return static_cast<int>(qadr_.size()); }
  /// The physics timestep, s.
  double timestep() const { return model_->opt.timestep; }
  /// The tick period, s (1/420).
  double tick_period() const { return 1.0 / static_cast<double>(kPlantRateHz); }
  const PdPlantConfig& config() const { return config_; }

  /// Puts DB at `q` (rad, clamped into the joint ranges), at rest, torques zero, time 0.
  void Reset(std::span<const double> q);
  /// One PD tick towards `q_ref` (rad) with reference velocity `qd_ref` (rad/s) and acceleration
  /// `qdd_ref` (rad/s^2; empty: 0), each num_joints().
  void Tick(std::span<const double> q_ref, std::span<const double> qd_ref, std::span<const double> qdd_ref = {});
  /// Physics only over `ticks` tick periods with the last torques held: ticks the controller missed.
  void Coast(int64_t ticks);

  // The state at the start of the last tick (what the PD law saw), and the torques it applied.
  std::span<const double> position() const { return q_; }   ///< rad
  std::span<const double> velocity() const { return qd_; }  ///< rad/s
  std::span<const double> torque() const { return tau_; }   ///< N m, inside the effort limits
  /// The state now (after the last tick's physics), rad.
  double PositionNow(int j) const { return data_->qpos[qadr_[j]]; }
  /// The velocity now, rad/s.
  double VelocityNow(int j) const { return data_->qvel[dadr_[j]]; }
  /// Bit j: joint j's torque was clamped in the last tick.
  uint32_t saturated_mask() const { return saturated_mask_; }
  /// Clamped joint-ticks per joint, and in all, since construction.
  const std::vector<uint64_t>& torque_saturations() const { return saturations_; }
  uint64_t total_torque_saturations() const;
  /// Simulated time, s.
  double time() const { return data_->time; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }

 private:
  PdPlantConfig config_;
  MjModelPtr model_;
  MjDataPtr data_;
  std::vector<int> qadr_, dadr_;  // qpos and dof address of each joint
  std::vector<double> effort_, damping_;
  std::vector<double> q_, qd_, tau_;
  std::vector<mjtNum> acc_, mtau_;  // (nv) desired acceleration, M times it
  uint32_t saturated_mask_ = 0;
  std::vector<uint64_t> saturations_;
};

}  // namespace mimic
