// What a run reports: a row per vehicle and step, a record per merge, and the run's metrics.
// Plain structs; the config layer maps them to CSV and JSON.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/runtime/latency_histogram.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/runtime/served_demand.hpp"
#include "mergemu/runtime/trip_metrics.hpp"

namespace mergemu::runtime {

inline constexpr double kNone = std::numeric_limits<double>::quiet_NaN();
// m/s^2 beyond a bound before a command counts as outside it (round-off of the cubic's speed).
inline constexpr double kAccelBoundTolerance = 1e-9;

// One vehicle after one step, at SUMO's time stamp of that state (sumo::StepData::time_s, the
// time its FCD output gives the same state). accel_cmd_mps2 and mu are NaN where the loop does not
// drive the vehicle (a ramp vehicle before its plan) or it has no gain (a ramp vehicle before its
// merge).
struct TrajectoryRow {
  double time_s{0.0};
  std::string vehicle;
  Road road{Road::kOther};
  double position_m{0.0};  // From the merge point along its road, negative before it.
  double speed_mps{0.0};
  double accel_cmd_mps2{kNone};
  double mu{kNone};
  // Where SUMO has it, as its FCD output does: edge, lane index, front bumper on the lane, and
  // the front bumper's network coordinates.
  std::string edge;
  int lane{0};
  double lane_position_m{0.0};
  double x_m{0.0};
  double y_m{0.0};
};

// A merge, written once the merged vehicle's window has passed (or it left, or the run ended).
struct MergeRecord {
  std::string vehicle;
  bool planned{false};                 // False: no plan was feasible; SUMO drove it in.
  double plan_time_s{kNone};           // When its plan was made.
  double planned_merge_time_s{kNone};  // t_f of the plan.
  double actual_merge_time_s{0.0};     // Its front crossing the merge point (interpolated).
  double planned_terminal_speed_mps{kNone};
  double drawn_terminal_speed_mps{kNone};  // The policy's draw; differs when it was infeasible.
  double actual_merge_speed_mps{0.0};
  // Crossing-time gaps to the vehicles that crossed the merge point just before and just after
  // it (any road); empty when there was none (yet).
  std::optional<double> gap_to_leader_s;
  std::string leader;
  std::optional<double> gap_to_follower_s;
  std::string follower;
  std::string policy;
  std::string gain_status;
  std::string gain_message;
  // How the gain was decided (coordinator::GainSource): "closed_form", "network", "refined",
  // "optimiser" or "baseline" under the certified learned policy; "network" (learned-raw),
  // "fixed", "optimiser" (optimal) otherwise; "none" when no gain was decided; empty without a
  // zone. Its wall time is policy_latency_s.
  std::string gain_decision;
  // The proposer's doubt (coordinator::GainDecision::spread): an ensemble's max ln mu_k -
  // min ln mu_k over its members; 0 for one network and for the other policies.
  double gain_spread{0.0};
  // The merged vehicle's comfort bound at the decision (coordinator::ComfortOutcome): "off",
  // "met" or "relaxed"; empty without a zone.
  std::string gain_comfort;
  std::vector<std::string> assigned_vehicles;  // The control zone, leader first.
  std::vector<double> assigned_mu;
  // The zone's state as the gain policy saw it, leader first (positions from the merge point,
  // m; speeds as measured, m/s), and the time it was taken: `run --record-zones`.
  std::vector<double> zone_position_m;
  std::vector<double> zone_speed_mps;
  // The zone's vehicles in the same order: assigned_vehicles, and with cooperation on the
  // planned ramp vehicles the policy saw in it (coordinator/zone.hpp), which get no gain there.
  std::vector<std::string> zone_vehicles;
  double gain_time_s{kNone};
  double policy_latency_s{0.0};
  // Realised acceleration of the merged vehicle from its merge over the window.
  double peak_abs_accel_after_mps2{0.0};
  double max_accel_after_mps2{-std::numeric_limits<double>::infinity()};
  double min_accel_after_mps2{std::numeric_limits<double>::infinity()};
  double window_s{0.0};  // How much of the window was observed.
};

// Realised-acceleration and trip figures of one vehicle over its time in the network.
struct VehicleMetrics {
  std::string id;
  Road first_road{Road::kOther};
  bool merged{false};
  bool left{false};     // Left the network before the run ended (arrived or vanished).
  bool arrived{false};  // Left it at its route's end (SUMO's arrived vehicles).
  double entered_s{0.0};
  double last_seen_s{0.0};
  double peak_abs_accel_mps2{0.0};
  double integral_sq_accel{0.0};  // integral of a^2 dt, (m/s^2)^2 s.
  // SUMO's time loss at its last reading (trip_metrics.hpp), s; NaN without one.
  double time_loss_s{kNone};
  SettleTrack settle;  // Its speed against v* after its merge (a merged vehicle's only).
};

// The gain decisions of one kind (MergeRecord::gain_decision) over the merges written so far.
struct GainDecisionStats {
  std::int64_t count{0};
  double total_s{0.0};  // Sum of their policy_latency_s.
  double max_s{0.0};
};

struct RunMetrics {
  std::int64_t steps{0};
  double simulated_s{0.0};
  std::int64_t vehicles_seen{0};
  double penetration{1.0};                // LoopParams::penetration, for batches that sweep it.
  std::int64_t controlled_vehicles{0};    // Drawn controlled (LoopParams::penetration).
  std::int64_t uncontrolled_vehicles{0};  // Left to SUMO's own car-following model.
  std::int64_t vehicles_arrived{0};
  std::int64_t merges{0};
  std::int64_t plans{0};
  std::int64_t infeasible_plans{0};
  std::map<std::string, std::int64_t> infeasible_reasons;   // By coordinator::Infeasibility.
  std::map<std::string, GainDecisionStats> gain_decisions;  // By MergeRecord::gain_decision.
  std::int64_t unplanned_merges{0};  // Crossed without a plan (should stay 0: they are held).
  std::int64_t replans{0};  // Plans dropped because a main-road vehicle entered in conflict.
  std::int64_t terminal_speed_fallbacks{0};  // Plans made with another than the drawn v_f.
  std::int64_t cooperative_plans{0};  // Plans whose gap the main road opens (not a natural one).
  std::int64_t cooperation_predictions{0};  // Closed-loop predictions spent by those searches.
  std::int64_t held_vehicle_steps{0};       // Steps an unplanned ramp vehicle was held back.
  std::int64_t predictions{0};              // Main-road arrival predictions integrated.
  std::int64_t predictions_reused{0};       // Schedules that reused the kept prediction instead.
  std::int64_t collision_reports{0};  // Vehicles SUMO reported in a collision (real overlaps).
  std::int64_t teleports{0};
  std::int64_t vanished{0};
  std::int64_t vanished_commands{0};
  std::int64_t clamped_commands{0};   // Speed commands brought into [0, v_max].
  std::int64_t fallback_commands{0};  // Non-finite controller output replaced by the fallback.
  // Commanded accelerations outside the coordinator's bounds [planner.min_accel_mps2,
  // planner.max_accel_mps2] (more than kAccelBoundTolerance beyond), and the one furthest out
  // (signed, m/s^2; NaN with none): a run with any is not a clean run of the model.
  std::int64_t accel_bound_violations{0};
  double accel_bound_worst_mps2{kNone};
  double min_spacing_m{std::numeric_limits<double>::infinity()};  // Main road, front to front.
  double min_merge_time_gap_s{std::numeric_limits<double>::infinity()};
  double peak_abs_accel_mps2{0.0};
  double integral_sq_accel{0.0};  // Summed over vehicles.
  double merged_peak_abs_accel_max_mps2{0.0};
  double merged_peak_abs_accel_mean_mps2{0.0};
  double max_command_error_mps2{0.0};  // max |realised - commanded| acceleration.
  double wall_s{0.0};
  double simulation_wall_s{0.0};  // Inside Simulation::Step().
  double controller_wall_s{0.0};  // Everything else of a step, of which:
  double planning_wall_s{0.0};    //   merge planning (arrival prediction and PlanMerge),
  double gains_wall_s{0.0};       //   gain reassignment at merges,
  double output_wall_s{0.0};      //   the observer (writing outputs),
  double command_wall_s{0.0};     //   sending commands (a TraCI round trip each on libtraci).
  double controller_max_step_s{0.0};
  ServedDemandFigures served;  // Filled at the end of Run (served_demand.hpp).
  TripFigures trips;           // Filled at the end of RunSession (trip_metrics.hpp).
  StepLatency step_latency;    // Every whole step, Simulation::Step() included.
};

}  // namespace mergemu::runtime
