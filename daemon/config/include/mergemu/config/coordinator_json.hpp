// JSON mappings of the on-ramp coordinator: the input lines of `mergemu plan-merge` and the plans
// it writes. Its parameter sections (coordinator.planner, zone, terminal_speed, gain,
// prediction) are read and written through their field lists (json_archive.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/config/model_json.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/coordinator/planner.hpp"

namespace mergemu::config {

// One input line of `mergemu plan-merge`:
//   {"time": s, "position": m (negative, before the merge point), "speed": m/s,
//    "terminal_speed": m/s            (optional; else the configured terminal-speed policy),
//    "vehicle": integer >= 0          (optional; the seeded policy's stream, else the line's
//                                      record number),
//    "main_arrivals": [s...]          (optional; predicted main-road crossings, absolute),
//    "ramp_plans": [{"t_f": s, "coefficients": [a, b, c, d]}...]
//                                     (optional; scheduled ramp vehicles, the seed's constants
//                                      as plan-merge writes them),
//    "main_road": {"positions": [m...], "speeds": [m/s...], "mu": number or per vehicle}
//                                     (optional; positions relative to the merge point, leader
//                                      first; its predicted arrivals join main_arrivals)}
struct PlanMergeInput {
  coordinator::MergeRequest request;  // terminal_speed_mps is set only when given.
  std::optional<double> terminal_speed_mps;
  std::optional<std::uint64_t> vehicle;
  std::optional<InitialCondition> main_road;
};

[[nodiscard]] PlanMergeInput ParsePlanMergeInput(const nlohmann::json& j,
                                                 const model::ControllerParams& controller,
                                                 const model::OptimizerOptions& mu_bounds);

// {"status", "reason", "message", "t_f", "coefficients": [a, b, c, d], "max_accel", "min_accel",
//  "min_speed", "max_speed", "terminal_speed", "evaluations"}; the plan's fields are null when it
// is not planned.
[[nodiscard]] nlohmann::json ToJson(const coordinator::MergePlan& plan);

}  // namespace mergemu::config
