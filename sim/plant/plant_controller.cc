#include "sim/plant/plant_controller.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace mimic {
namespace {

std::vector<double> Field(const KinematicModel& db, double Joint::*field) {
  std::vector<double> v;
  for (const Joint& j : db.joints()) v.push_back(j.*field);
  return v;
}

}  // namespace

void PlantConfig::Validate(int num_joints) const {
  pd.Validate(num_joints);
  if (!(hold_timeout > 0.0 && hold_timeout <= 10.0)) {
    throw std::invalid_argument("PlantConfig.hold_timeout: expected (0, 10] s, got " + std::to_string(hold_timeout));
  }
}

PlantController::PlantController(const KinematicModel& db, const PlantConfig& config)
    : config_(config),
      plant_(db, config.pd),
      interpolator_(Field(db, &Joint::lower), Field(db, &Joint::upper), Field(db, &Joint::velocity),
                    Field(db, &Joint::acceleration), plant_.tick_period(), config.playout) {
  config_.pd = plant_.config();  // with the default gains filled in
  config_.Validate(db.num_joints());
  error_.assign(static_cast<size_t>(db.num_joints()), 0.0);
  position_.assign(error_.size(), 0.0);
  velocity_.assign(error_.size(), 0.0);
  Reset(position_);
}

void PlantController::Reset(std::span<const double> q) {
  plant_.Reset(q);
  interpolator_.Reset(plant_.position());
  for (int j = 0; j < num_joints(); ++j) {
    position_[j] = plant_.PositionNow(j);
    velocity_[j] = 0.0;
  }
  std::fill(error_.begin(), error_.end(), 0.0);
  error_rms_ = 0.0;
  tick_count_ = 0;
  last_command_tick_ = -1;
}

int64_t PlantController::AddTarget(std::span<const double> q, double period, int* clamped, bool fresh,
                                   double age) {
  if (fresh) last_command_tick_ = tick_count_;
  return interpolator_.AddTarget(q, period, clamped, age);
}

void PlantController::Tick(int64_t ticks) {
  if (ticks < 1) ticks = 1;
  // ticks the controller missed: time passes, the torques stay
  if (ticks > 1) plant_.Coast(ticks - 1);
  interpolator_.Advance(ticks);
  plant_.Tick(interpolator_.reference(), interpolator_.reference_velocity(),
              config_.acceleration_feedforward ? interpolator_.reference_acceleration() : std::span<const double>());
  double sum = 0.0;
  for (int j = 0; j < num_joints(); ++j) {
    position_[j] = plant_.PositionNow(j);
    velocity_[j] = plant_.VelocityNow(j);
    error_[j] = interpolator_.reference()[j] - position_[j];
    sum += error_[j] * error_[j];
  }
  error_rms_ = std::sqrt(sum / num_joints());
  tick_count_ += ticks;
}

bool PlantController::holding() const {
  if (last_command_tick_ < 0) return true;
  return static_cast<double>(tick_count_ - last_command_tick_) * tick_period() > config_.hold_timeout;
}

}  // namespace mimic
