#include "core/ik/ik_options.h"

#include <cmath>
#include <string>

namespace mimic {
namespace {

void Require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw IkConfigError(std::string("IkOptions.") + field + ": " + what);
}

}  // namespace

void IkOptions::Validate(int num_markers) const {
  Require(max_iterations >= 2, "max_iterations", "must be at least 2");
  Require(function_tolerance > 0.0 && function_tolerance < 1.0, "function_tolerance", "must be in (0, 1)");
  Require(parameter_tolerance > 0.0 && parameter_tolerance < 1.0, "parameter_tolerance",
          "must be in (0, 1)");
  Require(max_bound_restarts >= 0, "max_bound_restarts", "must not be negative");
  Require(marker_weights.empty() || static_cast<int>(marker_weights.size()) == num_markers,
          "marker_weights",
          "has " + std::to_string(marker_weights.size()) + " entries for " + std::to_string(num_markers) +
              " markers (leave it empty for equal weights)");
  for (size_t i = 0; i < marker_weights.size(); ++i) {
    Require(std::isfinite(marker_weights[i]) && marker_weights[i] >= 0.0, "marker_weights",
            "entry " + std::to_string(i) + " is negative or not finite");
  }
  Require(std::isfinite(prior_stiffness) && prior_stiffness > 0.0, "prior_stiffness", "must be positive");
  Require(std::isfinite(singularity_damping) && singularity_damping >= 0.0, "singularity_damping",
          "must not be negative");
  Require(singularity_conditioning > 0.0 && singularity_conditioning < 1.0, "singularity_conditioning",
          "must be in (0, 1)");
  Require(std::isfinite(singularity_release_time) && singularity_release_time >= 0.0, "singularity_release_time",
          "must not be negative");
  Require(std::isfinite(continuity_step) && continuity_step >= 0.0, "continuity_step", "must not be negative");
  Require(std::isfinite(flips.angle_jump) && flips.angle_jump > 0.0, "flips.angle_jump", "must be positive");
  Require(std::isfinite(flips.marker_travel) && flips.marker_travel > 0.0, "flips.marker_travel",
          "must be positive");
  Require(std::isfinite(absurd_coordinate) && absurd_coordinate > 0.0, "absurd_coordinate",
          "must be positive");
  Require(min_markers >= 3, "min_markers", "must be at least 3");
  Require(max_gap_frames >= 0, "max_gap_frames", "must not be negative");
  Require(std::isfinite(max_rms_residual) && max_rms_residual > 0.0, "max_rms_residual", "must be positive");
  Require(std::isfinite(residual_jump_ratio) && residual_jump_ratio > 1.0, "residual_jump_ratio",
          "must be above 1");
  Require(std::isfinite(residual_jump_floor) && residual_jump_floor > 0.0, "residual_jump_floor",
          "must be positive");
}

}  // namespace mimic
