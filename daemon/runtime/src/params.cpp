#include "mergemu/runtime/params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mergemu/model/field_error.hpp"

namespace mergemu::runtime {
namespace {

bool Fail(std::string* message, const std::string& text) {
  if (message != nullptr) *message = text;
  return false;
}

std::string Number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

}  // namespace

bool RoadLayout::IsValid(std::string* message) const {
  if (main_edges.empty()) return Fail(message, "main_edges = []: expected at least one edge id");
  if (ramp_edges.empty()) return Fail(message, "ramp_edges = []: expected at least one edge id");
  if (std::find(main_edges.begin(), main_edges.end(), merge_edge) == main_edges.end()) {
    return Fail(message, "merge_edge = \"" + merge_edge + "\": expected one of main_edges");
  }
  if (merge_edge == main_edges.front()) {
    return Fail(message, "merge_edge = \"" + merge_edge +
                             "\": expected an edge after the first of main_edges (the main road "
                             "must approach the merge point)");
  }
  for (const std::string& e : ramp_edges) {
    if (std::find(main_edges.begin(), main_edges.end(), e) != main_edges.end()) {
      return Fail(message, "ramp_edges = \"" + e + "\": expected edges not on the main road");
    }
  }
  return true;
}

bool LoopParams::IsValid(std::string* message) const {
  if (!std::isfinite(initial_mu) || initial_mu <= 0.0) {
    return model::FailField(message, "initial_mu", initial_mu, "a finite gain > 0");
  }
  if (!std::isfinite(replan_interval_s) || replan_interval_s <= 0.0) {
    return model::FailField(message, "replan_interval_s", replan_interval_s, "a finite value > 0");
  }
  if (!std::isfinite(merged_window_s) || merged_window_s <= 0.0) {
    return model::FailField(message, "merged_window_s", merged_window_s, "a finite value > 0");
  }
  if (!std::isfinite(terminal_speed_step_mps) || terminal_speed_step_mps < 0.0) {
    return model::FailField(message, "terminal_speed_step_mps", terminal_speed_step_mps,
                            "a finite value >= 0");
  }
  if (!std::isfinite(hold_distance_m) || hold_distance_m < 0.0) {
    return model::FailField(message, "hold_distance_m", hold_distance_m, "a finite value >= 0");
  }
  if (!std::isfinite(hold_margin_m) || hold_margin_m < 0.0) {
    return model::FailField(message, "hold_margin_m", hold_margin_m, "a finite value >= 0");
  }
  if (!std::isfinite(fallback_decel_mps2) || fallback_decel_mps2 >= 0.0) {
    return model::FailField(message, "fallback_decel_mps2", fallback_decel_mps2,
                            "a finite value < 0");
  }
  if (!(penetration >= 0.0 && penetration <= 1.0)) {
    return model::FailField(message, "penetration", penetration, "a share in [0, 1]");
  }
  if (!std::isfinite(actuation_lag_s) || actuation_lag_s < 0.0) {
    return model::FailField(message, "actuation_lag_s", actuation_lag_s,
                            "a finite time >= 0 (0: no lag)");
  }
  return true;
}

bool RuntimeParams::IsValid(std::string* message) const {
  std::string inner;
  if (!controller.IsValid(&inner)) return Fail(message, "controller." + inner);
  if (!coordinator.IsValid(&inner)) return Fail(message, "coordinator." + inner);
  if (!road.IsValid(&inner)) return Fail(message, "road." + inner);
  if (!loop.IsValid(&inner)) return Fail(message, "loop." + inner);
  if (coordinator.planner.max_speed_mps > controller.max_speed_mps) {
    return Fail(
        message,
        "coordinator.planner.max_speed_mps = " + Number(coordinator.planner.max_speed_mps) +
            ": expected at most controller.max_speed_mps = " + Number(controller.max_speed_mps));
  }
  return true;
}

}  // namespace mergemu::runtime
