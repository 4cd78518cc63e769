#include "mergemu/model/params.hpp"

#include <cmath>

namespace mergemu::model {

const char* ToString(CostRule rule) {
  const char* name = common::NameOf(rule);
  return name != nullptr ? name : "unknown";
}

const char* ToString(InfeasibleRule rule) {
  const char* name = common::NameOf(rule);
  return name != nullptr ? name : "unknown";
}

std::optional<common::FieldError> ControllerParams::Validate() const {
  if (!std::isfinite(min_spacing_m) || min_spacing_m <= 0.0) {
    return common::Invalid("min_spacing_m", min_spacing_m, "a finite value > 0");
  }
  if (!std::isfinite(interaction_range_m) || interaction_range_m <= min_spacing_m) {
    return common::Invalid("interaction_range_m", interaction_range_m,
                           "a finite value > min_spacing_m (lambda > L)");
  }
  if (!std::isfinite(max_speed_mps) || max_speed_mps <= 0.0) {
    return common::Invalid("max_speed_mps", max_speed_mps, "a finite value > 0");
  }
  if (!std::isfinite(desired_speed_mps) || desired_speed_mps <= 0.0 ||
      desired_speed_mps >= max_speed_mps) {
    return common::Invalid("desired_speed_mps", desired_speed_mps, "a value in (0, max_speed_mps)");
  }
  if (!std::isfinite(smoothing_mps2) || smoothing_mps2 <= 0.0) {
    return common::Invalid("smoothing_mps2", smoothing_mps2, "a finite value > 0");
  }
  return std::nullopt;
}

const char* ToString(IntegratorKind kind) {
  const char* name = common::NameOf(kind);
  return name != nullptr ? name : "unknown";
}

bool ParseIntegrator(std::string_view name, IntegratorKind& out) {
  const std::optional<IntegratorKind> kind = common::ValueNamed<IntegratorKind>(name);
  if (kind) out = *kind;
  return kind.has_value();
}

std::optional<common::FieldError> HorizonOptions::Validate() const {
  if (!std::isfinite(horizon_s) || horizon_s <= 0.0) {
    return common::Invalid("horizon_s", horizon_s, "a finite value > 0");
  }
  if (!std::isfinite(time_step_s) || time_step_s <= 0.0 || time_step_s > horizon_s) {
    return common::Invalid("time_step_s", time_step_s, "a value in (0, horizon_s]");
  }
  if (horizon_s / time_step_s > 1e8) {
    return common::Invalid("time_step_s", time_step_s, "at most 1e8 steps in the horizon");
  }
  if (max_step_halvings < 0 || max_step_halvings > 40) {
    return common::Invalid("max_step_halvings", max_step_halvings, "an integer in [0, 40]");
  }
  return std::nullopt;
}

std::optional<common::FieldError> AccelBounds::Validate() const {
  if (!std::isfinite(min_mps2) || min_mps2 >= 0.0) {
    return common::Invalid("min_mps2", min_mps2, "a finite value < 0");
  }
  if (!std::isfinite(max_mps2) || max_mps2 <= 0.0) {
    return common::Invalid("max_mps2", max_mps2, "a finite value > 0");
  }
  if (comfort_vehicle < -1) {
    return common::Invalid("comfort_vehicle", comfort_vehicle, "-1 (none) or a vehicle index");
  }
  if (HasComfort() && !(comfort_mps2 > 0.0)) {
    return common::Invalid("comfort_mps2", comfort_mps2, "a value > 0");
  }
  return std::nullopt;
}

std::optional<common::FieldError> OptimizerOptions::Validate() const {
  if (!std::isfinite(mu_min) || mu_min <= 0.0) {
    return common::Invalid("mu_min", mu_min, "a finite value > 0");
  }
  if (!std::isfinite(mu_max) || mu_max <= mu_min) {
    return common::Invalid("mu_max", mu_max, "a finite value > mu_min");
  }
  if (grid_points < 2 || grid_points > 100000) {
    return common::Invalid("grid_points", grid_points, "an integer in [2, 100000]");
  }
  if (brent_max_iterations < 0 || brent_max_iterations > 10000) {
    return common::Invalid("brent_max_iterations", brent_max_iterations,
                           "an integer in [0, 10000]");
  }
  if (brent_bits < 4 || brent_bits > 52) {
    return common::Invalid("brent_bits", brent_bits, "an integer in [4, 52]");
  }
  return std::nullopt;
}

}  // namespace mergemu::model
