#include "mergemu/coordinator/ramp_scheduler.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "mergemu/coordinator/terminal_speed.hpp"

namespace mergemu::coordinator {
namespace {

// Reasons that no terminal speed can cure: the candidate search ends at once.
bool Incurable(const MergePlan& plan) {
  return plan.reason == Infeasibility::kInitialSpeed || plan.reason == Infeasibility::kInitialGap ||
         plan.reason == Infeasibility::kOutsideZone || plan.status == PlanStatus::kInvalidInput;
}

bool ConflictsWithArrival(const PlannerParams& planner, const CubicTrajectory& plan,
                          std::span<const double> arrivals_s) {
  for (double arrival : arrivals_s) {
    if (std::abs(plan.end_time_s() - arrival) < planner.min_time_gap_s - kReplanSlack) return true;
  }
  return false;
}

// True when braking at u_min from its speed would not stop the vehicle before the merge point.
bool Committed(const PlannerParams& planner, const RampVehicle& v) {
  return v.speed_mps * v.speed_mps > 2.0 * -planner.min_accel_mps2 * -v.position_m;
}

// The FIFO pass: drops the plans that conflict (and every plan behind the first such) and
// returns the vehicles to plan now, most downstream first.
std::vector<const RampVehicle*> DropAndQueue(const PlannerParams& planner,
                                             std::span<const RampVehicle> ramp,
                                             std::span<const double> arrivals_s, bool recheck,
                                             double now_s, ScheduleResult& result) {
  bool dropping = false;
  std::vector<const RampVehicle*> to_plan;
  for (const RampVehicle& v : ramp) {
    if (!InRampZone(planner, v.position_m)) continue;
    RampPlanState& s = *v.state;
    // A vehicle that can no longer stop before the merge point keeps its plan: dropped, it
    // would cross unplanned while braking at u_min. The main road's cooperation and its
    // controller's V' then make the room.
    const bool committed = s.plan && Committed(planner, v);
    if (s.plan && !dropping && recheck && !committed) {
      dropping = ConflictsWithArrival(planner, *s.plan, arrivals_s);
    }
    if (s.plan && dropping && !committed) {
      s.plan.reset();
      s.slot_leader.reset();
      ++result.replans;
    }
    if (s.plan) continue;
    if (now_s < s.next_plan_time_s && !dropping) break;
    to_plan.push_back(&v);
  }
  return to_plan;
}

// The grid's lowest terminal speed: max(v_min, uniform_min_mps), or lower for a vehicle held to
// a stop past the hold line that cannot reach that speed any more, so that it is not held for
// ever: half the speed it would reach at u_max over its distance to the merge point (a cubic's
// acceleration is linear in time, so it reaches less than that bound).
double LowestTerminalSpeed(const CoordinatorParams& params, const ScheduleRules& rules,
                           const MergeRequest& request) {
  const PlannerParams& planner = params.planner;
  const double usual = std::max(planner.min_speed_mps, params.terminal_speed.uniform_min_mps);
  const bool stopped_past_line =
      request.speed_mps < kStoppedSpeedMps && request.position_m > -rules.hold_distance_m;
  if (!stopped_past_line) return usual;
  const double reachable =
      std::sqrt(request.speed_mps * request.speed_mps +
                2.0 * planner.max_accel_mps2 * std::max(-request.position_m, 0.0));
  if (reachable > usual) return usual;
  return std::max(0.5 * reachable, planner.min_speed_mps + kStandstillSpeedMps);
}

// Records a plan in the vehicle's state.
void Accept(RampPlanState& s, const CubicTrajectory& plan, double v_f, double now_s,
            ScheduleResult& result) {
  s.plan = plan;
  s.plan_time_s = now_s;
  s.terminal_speed_mps = v_f;
  s.cooperation_start_s = now_s;
  if (v_f != s.drawn_terminal_speed_mps) ++result.terminal_speed_fallbacks;
}

enum class CooperativeOutcome {
  kPlanned,
  kNone,     // No candidate was accepted: the plan in the predicted gaps is tried instead.
  kPending,  // The step's predictions ran out: the search goes on at the next step.
};

// The cooperative plan (cooperation.hpp).
CooperativeOutcome PlanCooperatively(const CoordinatorParams& params, const CooperativeRoad& road,
                       const MergeRequest& request, std::span<const double> candidates,
                       std::span<const RampVehicle> ramp, RampPlanState& s, double now_s,
                       ScheduleResult& result) {
  CooperativeRequest cr;
  cr.merge = request;
  cr.merge.terminal_speed_mps = candidates.front();
  cr.merge.main_arrival_times_s.assign(road.recent_crossings_s.begin(),
                                       road.recent_crossings_s.end());
  cr.terminal_speeds_mps.assign(candidates.begin() + 1, candidates.end());
  cr.road = *road.state;
  cr.mu = *road.mu;
  cr.scheduled = VirtualVehicles(*road.controller, ramp, road.keys, road.state->position_m,
                                 request.time_s, road.main_plans);
  cr.base = *road.base;
  cr.resume_after_tf_s = s.resume_after_tf_s;
  const CooperativePlan cp = PlanCooperativeMerge(params.planner, params.cooperation,
                                                  *road.controller, params.prediction, cr);
  result.cooperation_predictions += cp.closed_loop_runs;
  if (cp.out_of_budget) {
    s.resume_after_tf_s = cp.last_tried_tf_s;
    return CooperativeOutcome::kPending;
  }
  s.resume_after_tf_s = -std::numeric_limits<double>::infinity();
  if (!cp.plan.Planned()) return CooperativeOutcome::kNone;
  Accept(s, cp.plan.trajectory, cp.terminal_speed_mps, now_s, result);
  if (cp.vehicle.slot > 0) s.slot_leader = road.keys[static_cast<std::size_t>(cp.vehicle.slot - 1)];
  if (!cp.natural) ++result.cooperative_plans;
  return CooperativeOutcome::kPlanned;
}

// One vehicle's plan: cooperatively when the road is given, else (or when that finds none) in
// the predicted gaps, trying the candidates in turn; false when none admits a plan, or when the
// cooperative search goes on at the next step (then nothing else is tried now).
bool PlanOne(const CoordinatorParams& params, const ScheduleRules& rules, const RampVehicle& v,
             std::span<const RampVehicle> ramp, std::span<const double> arrivals_s, double now_s,
             const CooperativeRoad* road, ScheduleResult& result) {
  const PlannerParams& planner = params.planner;
  RampPlanState& s = *v.state;
  MergeRequest request;
  request.time_s = now_s;
  request.position_m = v.position_m;
  request.speed_mps = std::max(v.speed_mps, planner.min_speed_mps + kStandstillSpeedMps);
  s.drawn_terminal_speed_mps = ChooseTerminalSpeed(params.terminal_speed, planner.max_speed_mps,
                                                   rules.desired_speed_mps, v.ordinal);
  for (const RampVehicle& other : ramp) {
    if (other.state->plan && other.state != v.state)
      request.ramp_plans.push_back(*other.state->plan);
  }
  const std::vector<double> candidates =
      TerminalSpeedCandidates(s.drawn_terminal_speed_mps, rules.terminal_speed_step_mps,
                              LowestTerminalSpeed(params, rules, request), planner.max_speed_mps);
  ++result.plans;
  s.slot_leader.reset();
  if (road != nullptr) {
    const CooperativeOutcome c =
        PlanCooperatively(params, *road, request, candidates, ramp, s, now_s, result);
    if (c == CooperativeOutcome::kPlanned) return true;
    if (c == CooperativeOutcome::kPending) return false;  // Tried again at the next step.
    // The natural plan was a candidate whose main-road response was checked and refused (a
    // follower that would brake beyond the bounds, a gap short of t_min + margin): it is not
    // taken unchecked.
    result.infeasible = Infeasibility::kLateralGap;
    s.next_plan_time_s = now_s + rules.replan_interval_s;
    return false;
  }
  request.main_arrival_times_s.assign(arrivals_s.begin(), arrivals_s.end());
  MergePlan plan;
  for (double v_f : candidates) {
    request.terminal_speed_mps = v_f;
    plan = PlanMerge(planner, request);
    if (plan.Planned() || Incurable(plan)) break;
  }
  if (!plan.Planned()) {
    result.infeasible = plan.reason;
    s.next_plan_time_s = now_s + rules.replan_interval_s;
    return false;
  }
  Accept(s, plan.trajectory, request.terminal_speed_mps, now_s, result);
  if (road != nullptr) {  // Its slot in the main road's predicted order.
    const int slot = SlotFor(*road->state, road->base->arrival_time_s, plan.merge_time_s());
    if (slot > 0) s.slot_leader = road->keys[static_cast<std::size_t>(slot - 1)];
  }
  return true;
}

}  // namespace

bool InRampZone(const PlannerParams& planner, double position_m) {
  return position_m >= -planner.ramp_zone_length_m && position_m < 0.0;
}

RampDemand AssessRamp(const PlannerParams& planner, std::span<const RampVehicle> ramp,
                      double now_s) {
  RampDemand demand;
  for (const RampVehicle& v : ramp) {
    if (!InRampZone(planner, v.position_m)) continue;
    if (v.state->plan) {
      demand.has_plans = true;
    } else if (now_s >= v.state->next_plan_time_s) {
      demand.wants_plan = true;
    }
  }
  return demand;
}

std::vector<VirtualVehicle> VirtualVehicles(const model::ControllerParams& controller,
                                            std::span<const RampVehicle> ramp,
                                            std::span<const std::uint64_t> keys,
                                            const Eigen::Ref<const Eigen::VectorXd>& position_m,
                                            double now_s,
                                            std::span<const RampPlanState* const> main_plans) {
  std::vector<VirtualVehicle> out;
  int crossed = 0;  // Vehicles at or past the merge point: leader first, so a prefix.
  while (crossed < position_m.size() && position_m(crossed) >= 0.0) ++crossed;
  for (const RampVehicle& v : ramp) {
    const RampPlanState& s = *v.state;
    if (!s.plan) continue;
    // Before its t_f the slot is behind every vehicle past the merge point; after it (the ramp
    // vehicle a moment late on its plan) the vehicle is on the main road on its plan's terms,
    // v_f (t - t_f) past the merge point, behind every real vehicle further on: a slot that
    // put it ahead of them would give them a spacing below zero.
    const double tf = s.plan->end_time_s();
    int slot = crossed;
    if (now_s >= tf) {
      const double x = s.plan->Speed(tf) * (now_s - tf);
      slot = 0;
      while (slot < position_m.size() && position_m(slot) > x) ++slot;
    }
    if (s.slot_leader) {
      const auto it = std::find(keys.begin(), keys.end(), *s.slot_leader);
      if (it != keys.end()) slot = std::max(slot, static_cast<int>(it - keys.begin()) + 1);
    }
    out.push_back(MakeVirtualVehicle(controller, *s.plan, slot, s.cooperation_start_s));
  }
  const auto n = static_cast<int>(std::min<std::size_t>(main_plans.size(), position_m.size()));
  // A merged one guards the vehicle behind it, and its entry tells CooperativeAccelerations
  // when it merged (MergedPushWeight). The last vehicle gets one too (slot n, which guards no
  // one): at sparse demand a vehicle that has just merged is often the last on the road.
  for (int j = 0; j < n; ++j) {
    const RampPlanState* s = main_plans[static_cast<std::size_t>(j)];
    // A guard acts until t_f + t_min + margin at most; kOnRoadGuardS bounds that generously, and
    // the push on a merged vehicle is full by then.
    constexpr double kOnRoadGuardS = 30.0;
    if (s == nullptr || !s->plan || (j + 1 < n && position_m(j + 1) >= 0.0) ||
        now_s > s->plan->end_time_s() + kOnRoadGuardS) {
      continue;
    }
    VirtualVehicle v = MakeVirtualVehicle(controller, *s->plan, j + 1, s->cooperation_start_s);
    v.on_road = true;
    out.push_back(v);
  }
  std::stable_sort(out.begin(), out.end(), [](const VirtualVehicle& a, const VirtualVehicle& b) {
    return a.slot < b.slot;
  });
  return out;
}

ScheduleResult ScheduleRamp(const CoordinatorParams& params, const ScheduleRules& rules,
                            std::span<const RampVehicle> ramp, std::span<const double> arrivals_s,
                            bool recheck, double now_s, const CooperativeRoad* road) {
  ScheduleResult result;
  const std::vector<const RampVehicle*> to_plan =
      DropAndQueue(params.planner, ramp, arrivals_s, recheck, now_s, result);
  const bool cooperative =
      road != nullptr && params.cooperation.enabled && road->state->position_m.size() > 0;
  for (const RampVehicle* v : to_plan) {
    // Those behind an infeasible vehicle wait for it (first in, first out).
    if (!PlanOne(params, rules, *v, ramp, arrivals_s, now_s, cooperative ? road : nullptr,
                 result)) {
      break;
    }
    // Its virtual vehicle changes the main road's prediction: the next one waits a step.
    if (cooperative) break;
  }
  return result;
}

}  // namespace mergemu::coordinator
