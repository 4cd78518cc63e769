#include "mergemu/runtime/params.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::runtime {

std::optional<common::FieldError> RoadLayout::Validate() const {
  const auto empty_id = [](const std::vector<std::string>& ids,
                           const char* field) -> std::optional<common::FieldError> {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i].empty()) {
        return common::Invalid(std::string(field) + "[" + std::to_string(i) + "]", ids[i],
                               "a non-empty edge id");
      }
    }
    return std::nullopt;
  };
  if (auto error = empty_id(main_edges, "main_edges")) return error;
  if (auto error = empty_id(ramp_edges, "ramp_edges")) return error;
  if (main_edges.empty()) return common::FieldError{"main_edges", "[]", "at least one edge id"};
  if (ramp_edges.empty()) return common::FieldError{"ramp_edges", "[]", "at least one edge id"};
  if (std::find(main_edges.begin(), main_edges.end(), merge_edge) == main_edges.end()) {
    return common::Invalid("merge_edge", merge_edge, "one of main_edges");
  }
  if (merge_edge == main_edges.front()) {
    return common::Invalid("merge_edge", merge_edge,
                           "an edge after the first of main_edges (the main road must approach "
                           "the merge point)");
  }
  for (const std::string& e : ramp_edges) {
    if (std::find(main_edges.begin(), main_edges.end(), e) != main_edges.end()) {
      return common::Invalid("ramp_edges", e, "edges not on the main road");
    }
  }
  return std::nullopt;
}

std::optional<common::FieldError> LoopParams::Validate() const {
  if (!std::isfinite(initial_mu) || initial_mu <= 0.0) {
    return common::Invalid("initial_mu", initial_mu, "a finite gain > 0");
  }
  if (!std::isfinite(replan_interval_s) || replan_interval_s <= 0.0) {
    return common::Invalid("replan_interval_s", replan_interval_s, "a finite value > 0");
  }
  if (!std::isfinite(merged_window_s) || merged_window_s <= 0.0) {
    return common::Invalid("merged_window_s", merged_window_s, "a finite value > 0");
  }
  if (!std::isfinite(terminal_speed_step_mps) || terminal_speed_step_mps < 0.0) {
    return common::Invalid("terminal_speed_step_mps", terminal_speed_step_mps,
                           "a finite value >= 0");
  }
  if (!std::isfinite(hold_distance_m) || hold_distance_m < 0.0) {
    return common::Invalid("hold_distance_m", hold_distance_m, "a finite value >= 0");
  }
  if (!std::isfinite(hold_margin_m) || hold_margin_m < 0.0) {
    return common::Invalid("hold_margin_m", hold_margin_m, "a finite value >= 0");
  }
  if (!std::isfinite(fallback_decel_mps2) || fallback_decel_mps2 >= 0.0) {
    return common::Invalid("fallback_decel_mps2", fallback_decel_mps2, "a finite value < 0");
  }
  if (!(penetration >= 0.0 && penetration <= 1.0)) {
    return common::Invalid("penetration", penetration, "a share in [0, 1]");
  }
  if (!std::isfinite(actuation_lag_s) || actuation_lag_s < 0.0) {
    return common::Invalid("actuation_lag_s", actuation_lag_s, "a finite time >= 0 (0: no lag)");
  }
  if (command_delay_steps < 0 || command_delay_steps > kMaxCommandDelaySteps) {
    return common::Invalid("command_delay_steps", command_delay_steps,
                           "an integer in [0, " + std::to_string(kMaxCommandDelaySteps) + "]");
  }
  return std::nullopt;
}

std::optional<common::FieldError> RuntimeParams::Validate() const {
  for (const auto& error :
       {common::Within("controller", controller.Validate()),
        common::Within("coordinator", coordinator.Validate()),
        common::Within("road", road.Validate()), common::Within("loop", loop.Validate())}) {
    if (error) return error;
  }
  if (coordinator.planner.max_speed_mps > controller.max_speed_mps) {
    return common::Invalid(
        "coordinator.planner.max_speed_mps", coordinator.planner.max_speed_mps,
        "at most controller.max_speed_mps = " + common::FormatNumber(controller.max_speed_mps));
  }
  return std::nullopt;
}

}  // namespace mergemu::runtime
