#include "sim/plant/pd_plant.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace mimic {
namespace {

constexpr double kTwoPi = 6.283185307179586;

// Closed-loop bandwidth (Hz) per joint: the heavy proximal joints (waist, hips) lower, the light
// distal ones higher; all well inside what a 420 Hz sampled loop allows (w T <= 0.25).
double BandwidthHz(const std::string& name) {
  if (name.find("eye") != std::string::npos) return 12.0;
  if (name.find("waist") != std::string::npos || name.find("hip") != std::string::npos) return 8.0;
  return 10.0;
}
constexpr double kZeta = 1.0;  // critically damped: no overshoot on a step
// N m/rad on every joint beside the inertia-weighted PD: the modes of tiny inertia (eyes, the shoulder
// near 90 deg abduction) get almost no torque from M(q) [kp e + kd de] and would be held by the
// passive damping alone; this brings them to the reference within b / k0 ~ 10 ms. A sampled
// stiffness on a damping-dominated mode is stable while k0 T / b < 2 (here about 0.1).
constexpr double kMinStiffness = 40.0;

}  // namespace

PdGains DefaultPdGains(const KinematicModel& db) {
  PdGains g;
  for (const Joint& j : db.joints()) {
    const double w = kTwoPi * BandwidthHz(j.name);
    g.kp.push_back(w * w);
    g.kd.push_back(2.0 * kZeta * w);
    g.k0.push_back(kMinStiffness);
  }
  return g;
}

void PdPlantConfig::Validate(int num_joints) const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("PdPlantConfig." + field + ": " + what);
  };
  if (substeps < 1 || substeps > 64) fail("substeps", "expected 1-64, got " + std::to_string(substeps));
  const auto n = static_cast<size_t>(num_joints);
  if (gains.kp.empty() && gains.kd.empty() && gains.k0.empty()) return;  // DefaultPdGains
  if (gains.kp.size() != n || gains.kd.size() != n || gains.k0.size() != n) {
    fail("gains", "expected " + std::to_string(n) + " kp, kd and k0 values");
  }
  for (size_t j = 0; j < n; ++j) {
    if (!(gains.kp[j] >= 0.0) || !std::isfinite(gains.kp[j])) fail("gains.kp[" + std::to_string(j) + "]", "expected >= 0");
    if (!(gains.kd[j] >= 0.0) || !std::isfinite(gains.kd[j])) fail("gains.kd[" + std::to_string(j) + "]", "expected >= 0");
    if (!(gains.k0[j] >= 0.0) || !std::isfinite(gains.k0[j])) fail("gains.k0[" + std::to_string(j) + "]", "expected >= 0");
  }
}

PdPlant::PdPlant(const KinematicModel& db, const PdPlantConfig& config)
    : PdPlant(db, LoadDbMujocoModel(), config) {}

PdPlant::PdPlant(const KinematicModel& db, MjModelPtr model, const PdPlantConfig& config)
    : config_(config), model_(std::move(model)) {
  if (config_.gains.kp.empty() && config_.gains.kd.empty() && config_.gains.k0.empty()) {
    config_.gains = DefaultPdGains(db);
  }
  config_.Validate(db.num_joints());
  if (db.num_joints() > 32) throw std::invalid_argument("PdPlant: at most 32 joints (the saturation mask)");
  mjModel* m = model_.get();
  // the plant's physics options: the tick split into substeps, self-contacts on or off
  m->opt.timestep = 1.0 / (static_cast<double>(kPlantRateHz) * config_.substeps);
  if (!config_.self_collisions) m->opt.disableflags |= mjDSBL_CONTACT;
  data_.reset(mj_makeData(m));
  for (const Joint& j : db.joints()) {
    const int id = mj_name2id(m, mjOBJ_JOINT, j.name.c_str());
    if (id < 0 || m->jnt_type[id] != mjJNT_HINGE) {
      throw std::invalid_argument("PdPlant: joint " + j.name + " is not a hinge of the MuJoCo model");
    }
    qadr_.push_back(m->jnt_qposadr[id]);
    dadr_.push_back(m->jnt_dofadr[id]);
    effort_.push_back(j.effort);
    damping_.push_back(m->dof_damping[m->jnt_dofadr[id]]);
  }
  const size_t n = qadr_.size();
  q_.assign(n, 0.0);
  qd_.assign(n, 0.0);
  tau_.assign(n, 0.0);
  acc_.assign(static_cast<size_t>(m->nv), 0.0);
  mtau_.assign(static_cast<size_t>(m->nv), 0.0);
  saturations_.assign(n, 0);
  Reset(q_);
}

void PdPlant::Reset(std::span<const double> q) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetData(m, d);
  for (int j = 0; j < num_joints(); ++j) {
    const int jid = m->dof_jntid[dadr_[j]];
    double x = std::isfinite(q[j]) ? q[j] : 0.0;
    if (m->jnt_limited[jid]) x = std::clamp(x, m->jnt_range[2 * jid], m->jnt_range[2 * jid + 1]);
    d->qpos[qadr_[j]] = x;
    q_[j] = x;
    qd_[j] = 0.0;
    tau_[j] = 0.0;
  }
  mj_forward(m, d);
}

void PdPlant::Tick(std::span<const double> q_ref, std::span<const double> qd_ref, std::span<const double> qdd_ref) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  // the state at the tick's start: positions, velocities, M(q), c(q, qd)
  mj_step1(m, d);
  // desired accelerations, then torques through the joint-space inertia
  std::fill(acc_.begin(), acc_.end(), 0.0);
  for (int j = 0; j < num_joints(); ++j) {
    q_[j] = d->qpos[qadr_[j]];
    qd_[j] = d->qvel[dadr_[j]];
    acc_[dadr_[j]] = config_.gains.kp[j] * (q_ref[j] - q_[j]) + config_.gains.kd[j] * (qd_ref[j] - qd_[j]);
    if (!qdd_ref.empty()) acc_[dadr_[j]] += qdd_ref[j];
  }
  mj_mulM(m, d, mtau_.data(), acc_.data());
  // gravity, Coriolis and damping compensation; DB's effort limits
  saturated_mask_ = 0;
  mju_zero(d->qfrc_applied, m->nv);
  for (int j = 0; j < num_joints(); ++j) {
    const int dof = dadr_[j];
    double tau = mtau_[dof] + config_.gains.k0[j] * (q_ref[j] - q_[j]);
    if (config_.bias_compensation) tau += d->qfrc_bias[dof] + damping_[j] * qd_ref[j];
    if (std::abs(tau) > effort_[j]) {
      tau = std::copysign(effort_[j], tau);
      saturated_mask_ |= 1u << j;
      ++saturations_[j];
    }
    tau_[j] = tau;
    d->qfrc_applied[dof] = tau;
  }
  // the physics over the tick, torques held
  mj_step2(m, d);
  for (int s = 1; s < config_.substeps; ++s) mj_step(m, d);
}

void PdPlant::Coast(int64_t ticks) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int64_t t = 0; t < ticks * config_.substeps; ++t) mj_step(m, d);
}

uint64_t PdPlant::total_torque_saturations() const {
  uint64_t n = 0;
  for (uint64_t s : saturations_) n += s;
  return n;
}

}  // namespace mimic
