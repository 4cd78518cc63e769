// What the loop keeps of each vehicle between steps, and the view of both roads it builds once
// per step from the simulation's reading: every vehicle on the main road (leader first) and on
// the ramp (most downstream first) with its position along its road and its speed as read, and
// the main road as a model::PlatoonState. The phases after the observation read only this view.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/runtime/merge_ledger.hpp"
#include "mergemu/runtime/mixed_traffic.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

struct TrackedVehicle {
  std::uint64_t ordinal{0};  // Order of first sight.
  Road road{Road::kOther};
  double position_m{0.0};
  bool seen_before{false};   // On a road in the previous reading (a crossing needs two).
  bool zone_entered{false};  // Seen in the ramp's control zone (served demand counts it once).
  double mu{kNone};          // Its gain; NaN until it is first driven on the main road.
  bool controlled{true};     // Drawn at first sight (LoopParams::penetration); else SUMO drives it.
  coordinator::RampPlanState schedule;
  bool speed_mode_sent{false};
  double speed_mode_time_s{0.0};
  double commanded_accel_mps2{kNone};  // Sent in the previous step.
  CommandDelay delayed;                // Issued, not yet applied (LoopParams::command_delay_steps).
  MergeLedger::Handle merge{MergeLedger::kNoRecord};  // Its record while the window runs.
  std::optional<sumo::Color> painted;                 // The colour last sent (ColourByRole).
  VehicleMetrics metrics;
};

// One vehicle on one road this step.
struct RoadSlot {
  const std::string* id{nullptr};
  TrackedVehicle* vehicle{nullptr};
  double position_m{0.0};                      // From the merge point along its road.
  double speed_mps{0.0};                       // As read (not capped at v_max).
  const sumo::VehicleState* reading{nullptr};  // SUMO's state of it this step (edge, lane, x, y).
};

struct StepView {
  double time_s{0.0};
  double step_s{0.0};
  std::vector<RoadSlot> main;            // Leader first.
  std::vector<RoadSlot> ramp;            // Most downstream first.
  model::PlatoonState main_road;         // `main`'s positions and speeds, leader first.
  model::PlatoonState model_road;        // The same with speeds capped at v_max (the model's).
  std::vector<std::uint64_t> main_keys;  // `main`'s ordinals, leader first.
  std::vector<coordinator::RampVehicle> ramp_vehicles;  // `ramp` for the scheduler.
  // `main`'s schedules (null for a controlled vehicle that never had a plan and for SUMO's):
  // the merged ramp vehicles' plans, whose guards act on the vehicles behind them.
  std::vector<const coordinator::RampPlanState*> main_plans;
};

// Orders the roads (leader first: decreasing position, ties by id) and fills main_road,
// model_road (speeds capped at max_speed_mps, the controller's state space) and ramp_vehicles
// from them.
void CompleteView(StepView& view, double max_speed_mps);

// The step's trajectory rows, main road then ramp, with SUMO's own view of where each vehicle is
// (as its FCD output has it): the commanded acceleration of the step and, on the main road, the
// gain of a controlled vehicle.
void AppendTrajectoryRows(const StepView& view, std::vector<TrajectoryRow>& rows);

}  // namespace mergemu::runtime
