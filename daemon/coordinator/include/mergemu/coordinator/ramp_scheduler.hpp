// The merge schedule of the ramp's control zone, one call per step that needs it:
//
//   - first in, first out: a vehicle is planned only once every ramp vehicle ahead of it in the
//     zone has a plan, so no plan ignores a vehicle ahead that is still unscheduled;
//   - recheck: when the main road changed (a vehicle entered it) the plans are checked against
//     the new predicted crossings; a plan within t_min of one (less kReplanSlack) is dropped
//     with every plan behind it, and those vehicles are planned again at once; a vehicle that
//     can no longer stop before the merge point at u_min keeps its plan;
//   - each plan is coordinator::PlanMerge with the drawn terminal speed first, then the grid of
//     TerminalSpeedCandidates nearest to it; a vehicle that no candidate admits waits
//     replan_interval_s, and those behind it wait for it;
//   - cooperation (cooperation.hpp), when enabled and the caller gives the main road: the plan is
//     PlanCooperativeMerge's (the earliest merge the main road can make room for, a natural gap
//     first), PlanMerge in the predicted gaps when that finds none; one vehicle is planned per
//     call, because its virtual vehicle changes the main road's prediction for the next.
//
// Pure: the caller predicts the main road's crossings and keeps each vehicle's RampPlanState.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <span>

#include "mergemu/coordinator/cooperation.hpp"
#include "mergemu/coordinator/cubic.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/coordinator/planner.hpp"

namespace mergemu::coordinator {

// A plan is kept while it misses t_min by less than this against a new prediction (s): the
// prediction of the same vehicles moves by round-off from step to step.
inline constexpr double kReplanSlack = 1e-3;
// The planner needs v0 > v_min strictly; a held vehicle at rest starts its plan at
// v_min + kStandstillSpeedMps, which the first command realises within one step.
inline constexpr double kStandstillSpeedMps = 0.1;

// What the scheduler keeps of one ramp vehicle between steps.
// NaN: not yet known.
struct RampPlanState {
  std::optional<CubicTrajectory> plan;
  double plan_time_s{std::numeric_limits<double>::quiet_NaN()};         // When the plan was made.
  double terminal_speed_mps{std::numeric_limits<double>::quiet_NaN()};  // v_f of the plan.
  // The policy's draw (the plan's v_f differs when it was a fallback).
  double drawn_terminal_speed_mps{std::numeric_limits<double>::quiet_NaN()};
  double next_plan_time_s{0.0};  // Not planned before this after an infeasible plan.
  // Cooperation: the key of the last main-road vehicle ahead of the planned slot (none: the slot
  // is ahead of every vehicle), and when the main road began to make room.
  std::optional<std::uint64_t> slot_leader;
  double cooperation_start_s{std::numeric_limits<double>::quiet_NaN()};
  // A cooperative search that ran out of the step's predictions goes on after this t_f.
  double resume_after_tf_s{-std::numeric_limits<double>::infinity()};
};

// One ramp vehicle this step. `state` is read and written.
struct RampVehicle {
  std::uint64_t ordinal{0};  // Stream of its terminal-speed draw (order of first sight).
  double position_m{0.0};    // From the merge point along the ramp, negative before it.
  double speed_mps{0.0};
  RampPlanState* state{nullptr};
};

// The rules of the schedule beyond the planner's own parameters.
struct ScheduleRules {
  double desired_speed_mps{0.0};        // The main road's v* (TerminalSpeedMode::kMatchMainRoad).
  double terminal_speed_step_mps{0.0};  // Grid of the fallback terminal speeds (0: none).
  double replan_interval_s{1.0};        // Wait after an infeasible plan.
  // A vehicle stopped (below kStoppedSpeedMps) nearer the merge point than this (a plan dropped
  // past the hold line) may merge below uniform_min_mps: it could not reach that speed any more.
  // 0: never.
  double hold_distance_m{0.0};
};

inline constexpr double kStoppedSpeedMps = 1.0;

// Whether the zone needs the scheduler this step: a vehicle in it wants a plan, or it holds
// plans that a changed main road must be checked against.
struct RampDemand {
  bool wants_plan{false};
  bool has_plans{false};
  [[nodiscard]] bool NeedsSchedule(bool main_road_changed) const {
    return wants_plan || (main_road_changed && has_plans);
  }
};

// True when x is in the ramp's control zone [-ramp_zone_length_m, 0).
[[nodiscard]] bool InRampZone(const PlannerParams& planner, double position_m);

// `ramp` most downstream first.
[[nodiscard]] RampDemand AssessRamp(const PlannerParams& planner, std::span<const RampVehicle> ramp,
                                    double now_s);

// The main road as the cooperative planner sees it: its state (leader first) with each vehicle's
// gain and a stable key, its prediction with the scheduled virtual vehicles over the horizon
// (PredictCooperativeArrivals), and the crossings of the last t_min seconds.
struct CooperativeRoad {
  const model::ControllerParams* controller{nullptr};  // The main road's cruise controller.
  const model::PlatoonState* state{nullptr};
  const Eigen::VectorXd* mu{nullptr};
  std::span<const std::uint64_t> keys;
  const CooperativePrediction* base{nullptr};
  std::span<const double> recent_crossings_s;
  std::span<const RampPlanState* const> main_plans;  // As VirtualVehicles takes them.
};

// The planned vehicles of `ramp` (most downstream first) as virtual vehicles on the main road
// whose keys are `keys` and positions `position_m` (leader first), ordered by slot, then first
// in, first out. The slot is behind its leader and, before its t_f, behind every vehicle at or
// past the merge point (those crossed before it); after its t_f (the vehicle late on its plan),
// behind every vehicle further on than v_f (t - t_f); a leader no longer on the main road counts
// as none. `main_plans` (one per main-road vehicle, leader first; null for one that never had a
// plan) adds the merged ramp vehicles still on the main road (up to 30 s after their merge), as
// on-road virtual vehicles whose guard acts on the vehicle behind them (slot = index + 1; the
// last vehicle's, slot n, guards no one) and which tell CooperativeAccelerations when each
// merged (MergedPushWeight).
[[nodiscard]] std::vector<VirtualVehicle> VirtualVehicles(
    const model::ControllerParams& controller, std::span<const RampVehicle> ramp,
    std::span<const std::uint64_t> keys, const Eigen::Ref<const Eigen::VectorXd>& position_m,
    double now_s, std::span<const RampPlanState* const> main_plans = {});

struct ScheduleResult {
  int plans{0};                     // PlanMerge searches run (one per vehicle tried).
  int cooperative_plans{0};         // Plans whose gap the main road opens (not a natural one).
  int cooperation_predictions{0};   // Closed-loop predictions those searches ran.
  int replans{0};                   // Plans dropped in the recheck.
  int terminal_speed_fallbacks{0};  // Plans made with another than the drawn v_f.
  // The vehicle that could not be planned (then those behind it waited), and why.
  std::optional<Infeasibility> infeasible;
};

// `ramp` most downstream first; `arrivals_s` every main-road crossing the plans must keep t_min
// from (predicted, and the recent ones); `recheck` when the main road changed; `road` the main
// road for cooperation (null: none).
[[nodiscard]] ScheduleResult ScheduleRamp(const CoordinatorParams& params,
                                          const ScheduleRules& rules,
                                          std::span<const RampVehicle> ramp,
                                          std::span<const double> arrivals_s, bool recheck,
                                          double now_s, const CooperativeRoad* road = nullptr);

}  // namespace mergemu::coordinator
