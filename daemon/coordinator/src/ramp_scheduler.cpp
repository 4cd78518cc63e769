#include "mergemu/coordinator/ramp_scheduler.hpp"

#include <algorithm>
#include <cmath>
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
    if (s.plan && !dropping && recheck) {
      dropping = ConflictsWithArrival(planner, *s.plan, arrivals_s);
    }
    if (s.plan && dropping) {
      s.plan.reset();
      ++result.replans;
    }
    if (s.plan) continue;
    if (now_s < s.next_plan_time_s && !dropping) break;
    to_plan.push_back(&v);
  }
  return to_plan;
}

// One vehicle's plan, trying the candidates in turn; false when none admits a plan.
bool PlanOne(const CoordinatorParams& params, const ScheduleRules& rules, const RampVehicle& v,
             std::span<const RampVehicle> ramp, std::span<const double> arrivals_s, double now_s,
             ScheduleResult& result) {
  const PlannerParams& planner = params.planner;
  RampPlanState& s = *v.state;
  MergeRequest request;
  request.time_s = now_s;
  request.position_m = v.position_m;
  request.speed_mps = std::max(v.speed_mps, planner.min_speed_mps + kStandstillSpeedMps);
  s.drawn_terminal_speed_mps = ChooseTerminalSpeed(params.terminal_speed, planner.max_speed_mps,
                                                   rules.desired_speed_mps, v.ordinal);
  request.main_arrival_times_s.assign(arrivals_s.begin(), arrivals_s.end());
  for (const RampVehicle& other : ramp) {
    if (other.state->plan && other.state != v.state)
      request.ramp_plans.push_back(*other.state->plan);
  }
  const std::vector<double> candidates = TerminalSpeedCandidates(
      s.drawn_terminal_speed_mps, rules.terminal_speed_step_mps,
      std::max(planner.min_speed_mps, params.terminal_speed.uniform_min_mps),
      planner.max_speed_mps);
  ++result.plans;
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
  s.plan = plan.trajectory;
  s.plan_time_s = now_s;
  s.terminal_speed_mps = request.terminal_speed_mps;
  if (request.terminal_speed_mps != s.drawn_terminal_speed_mps) ++result.terminal_speed_fallbacks;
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

ScheduleResult ScheduleRamp(const CoordinatorParams& params, const ScheduleRules& rules,
                            std::span<const RampVehicle> ramp, std::span<const double> arrivals_s,
                            bool recheck, double now_s) {
  ScheduleResult result;
  const std::vector<const RampVehicle*> to_plan =
      DropAndQueue(params.planner, ramp, arrivals_s, recheck, now_s, result);
  for (const RampVehicle* v : to_plan) {
    // Those behind an infeasible vehicle wait for it (first in, first out).
    if (!PlanOne(params, rules, *v, ramp, arrivals_s, now_s, result)) break;
  }
  return result;
}

}  // namespace mergemu::coordinator
