// Parameters of the co-simulation loop: where the roads are in the SUMO network and how the
// loop treats vehicles. SI units in the names, defaults in one place (the Bronx River Parkway
// scenario's edge names).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::runtime {

// The two roads as chains of SUMO edges. The merge point is the start of merge_edge, which
// must be on the main road; the ramp's chain continues into the main road from merge_edge on,
// so a ramp vehicle's distance to the merge point is measured along its own road.
struct RoadLayout {
  std::vector<std::string> main_edges{"main_up", "main_down"};
  std::vector<std::string> ramp_edges{"ramp"};
  std::string merge_edge{"main_down"};

  // Every edge id non-empty, merge_edge on the main road after its first edge, no ramp edge on
  // the main road.
  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(main_edges));
    a->Visit(MERGEMU_NVP(ramp_edges));
    a->Visit(MERGEMU_NVP(merge_edge));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// The longest command delay accepted (steps; 100 s at SUMO's 0.1 s step).
inline constexpr int kMaxCommandDelaySteps = 1000;

struct LoopParams {
  // The gain of a main-road vehicle until a merge assigns it one (Karafyllis et al.: 0.5).
  double initial_mu{model::kBaselineMu};
  // A ramp vehicle whose merge was infeasible is planned again after this long (it drives under
  // SUMO's own model meanwhile).
  double replan_interval_s{1.0};
  // How long after its merge a merged vehicle's peak acceleration is tracked for its record
  // (the seed's Figures 10-11 show about 20 s).
  double merged_window_s{30.0};
  // When the drawn terminal speed admits no plan, other terminal speeds are tried on this grid
  // over the seed's range [terminal_speed.uniform_min_mps, v_max], nearest to the drawn one
  // first (0 disables the fallback). Slower merges are not offered: a vehicle entering the main
  // road far below v* is a hazard to the vehicle behind it, which the lateral gap alone does not
  // cover.
  double terminal_speed_step_mps{1.0};
  // An unplanned ramp vehicle in the zone is held back so that no vehicle enters the main road
  // without a plan: it keeps its speed until it must brake to stop at the hold line,
  // hold_distance_m before the merge point (hold_margin_m before it once past the line), or
  // s_bar behind the ramp vehicle ahead. From the hold line a plan can still reach the seed's
  // lowest terminal speed within the bounds (23 m/s from rest needs about 76 m at 3.5 m/s^2).
  double hold_distance_m{150.0};
  double hold_margin_m{2.0};
  // The deceleration commanded when the controller's force is not finite (a gap at or below L:
  // the model has left its state space, which only a disturbance can cause).
  double fallback_decel_mps2{-9.0};
  // Mixed traffic: the share of vehicles the loop controls, in [0, 1]. Each vehicle is drawn
  // once, from penetration_seed and its id (runtime/mixed_traffic.hpp), so the same vehicles are
  // controlled on every backend and in every run with the seed; the others drive SUMO's own
  // car-following model and are observed neighbours of the controlled ones. The seed is the
  // run's (run.seed, set by the caller), not a key of its own.
  double penetration{1.0};
  std::uint64_t penetration_seed{1};
  // The first-order actuation lag tau (s) between the commanded and the realised acceleration,
  // as Plexe's engine lag; 0 (the default) sends the command as it is.
  double actuation_lag_s{0.0};
  // A command delay in control steps (runtime/mixed_traffic.hpp, CommandDelay): each command is
  // applied this many steps after the controller issued it, before the actuation lag; a vehicle
  // new to control drives SUMO's model until its first command is due. 0 (the default): none.
  int command_delay_steps{0};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(initial_mu));
    a->Visit(MERGEMU_NVP(replan_interval_s));
    a->Visit(MERGEMU_NVP(merged_window_s));
    a->Visit(MERGEMU_NVP(terminal_speed_step_mps));
    a->Visit(MERGEMU_NVP(hold_distance_m));
    a->Visit(MERGEMU_NVP(hold_margin_m));
    a->Visit(MERGEMU_NVP(fallback_decel_mps2));
    a->Visit(MERGEMU_NVP(penetration));
    a->Visit(MERGEMU_NVP(actuation_lag_s));
    a->Visit(MERGEMU_NVP(command_delay_steps));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

struct RuntimeParams {
  model::ControllerParams controller;
  coordinator::CoordinatorParams coordinator;
  RoadLayout road;
  LoopParams loop;

  // Each part's Validate (fields under "controller.", "coordinator.", "road.", "loop."), then
  // the planner's v_max against the controller's.
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

}  // namespace mergemu::runtime
