#include "mergemu/model/params.hpp"

#include <cmath>
#include <sstream>

#include "mergemu/model/field_error.hpp"

namespace mergemu::model {

bool ControllerParams::IsValid(std::string* message) const {
  if (!std::isfinite(min_spacing_m) || min_spacing_m <= 0.0) {
    return FailField(message, "min_spacing_m", min_spacing_m, "a finite value > 0");
  }
  if (!std::isfinite(interaction_range_m) || interaction_range_m <= min_spacing_m) {
    return FailField(message, "interaction_range_m", interaction_range_m,
                     "a finite value > min_spacing_m (lambda > L)");
  }
  if (!std::isfinite(max_speed_mps) || max_speed_mps <= 0.0) {
    return FailField(message, "max_speed_mps", max_speed_mps, "a finite value > 0");
  }
  if (!std::isfinite(desired_speed_mps) || desired_speed_mps <= 0.0 ||
      desired_speed_mps >= max_speed_mps) {
    return FailField(message, "desired_speed_mps", desired_speed_mps,
                     "a value in (0, max_speed_mps)");
  }
  if (!std::isfinite(smoothing_mps2) || smoothing_mps2 <= 0.0) {
    return FailField(message, "smoothing_mps2", smoothing_mps2, "a finite value > 0");
  }
  return true;
}

const char* ToString(IntegratorKind kind) {
  return kind == IntegratorKind::kRk4Fixed ? "rk4_fixed" : "dopri5";
}

bool ParseIntegrator(std::string_view name, IntegratorKind& out) {
  if (name == "rk4_fixed") {
    out = IntegratorKind::kRk4Fixed;
  } else if (name == "dopri5") {
    out = IntegratorKind::kDopri5;
  } else {
    return false;
  }
  return true;
}

bool HorizonOptions::IsValid(std::string* message) const {
  if (!std::isfinite(horizon_s) || horizon_s <= 0.0) {
    return FailField(message, "horizon_s", horizon_s, "a finite value > 0");
  }
  if (!std::isfinite(time_step_s) || time_step_s <= 0.0 || time_step_s > horizon_s) {
    return FailField(message, "time_step_s", time_step_s, "a value in (0, horizon_s]");
  }
  if (horizon_s / time_step_s > 1e8) {
    return FailField(message, "time_step_s", time_step_s, "at most 1e8 steps in the horizon");
  }
  if (max_step_halvings < 0 || max_step_halvings > 40) {
    return FailField(message, "max_step_halvings", max_step_halvings, "an integer in [0, 40]");
  }
  return true;
}

bool AccelBounds::IsValid(std::string* message) const {
  if (!std::isfinite(min_mps2) || min_mps2 >= 0.0) {
    return FailField(message, "min_mps2", min_mps2, "a finite value < 0");
  }
  if (!std::isfinite(max_mps2) || max_mps2 <= 0.0) {
    return FailField(message, "max_mps2", max_mps2, "a finite value > 0");
  }
  return true;
}

bool OptimizerOptions::IsValid(std::string* message) const {
  if (!std::isfinite(mu_min) || mu_min <= 0.0) {
    return FailField(message, "mu_min", mu_min, "a finite value > 0");
  }
  if (!std::isfinite(mu_max) || mu_max <= mu_min) {
    return FailField(message, "mu_max", mu_max, "a finite value > mu_min");
  }
  if (grid_points < 2 || grid_points > 100000) {
    return FailField(message, "grid_points", grid_points, "an integer in [2, 100000]");
  }
  if (brent_max_iterations < 0 || brent_max_iterations > 10000) {
    return FailField(message, "brent_max_iterations", brent_max_iterations,
                     "an integer in [0, 10000]");
  }
  if (brent_bits < 4 || brent_bits > 52) {
    return FailField(message, "brent_bits", brent_bits, "an integer in [4, 52]");
  }
  return true;
}

}  // namespace mergemu::model
