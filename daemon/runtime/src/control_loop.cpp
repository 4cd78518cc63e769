#include "mergemu/runtime/control_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <utility>

#include "mergemu/coordinator/mixed_traffic.hpp"
#include "mergemu/coordinator/road_control.hpp"
#include "mergemu/coordinator/zone.hpp"
#include "mergemu/runtime/describe_roads.hpp"
#include "mergemu/runtime/mixed_traffic.hpp"
#include "mergemu/runtime/paint.hpp"

namespace mergemu::runtime {

ControlLoop::ControlLoop(RuntimeParams params, sumo::Simulation& simulation,
                         const coordinator::GainPolicy& policy, RunObserver* observer)
    : params_(std::move(params)),
      rules_{params_.controller.desired_speed_mps, params_.loop.terminal_speed_step_mps,
             params_.loop.replan_interval_s, params_.loop.hold_distance_m},
      sim_(simulation),
      policy_(policy),
      observer_(observer),
      ledger_(params_.loop.merged_window_s, params_.coordinator.planner.min_time_gap_s, metrics_,
              observer),
      served_(params_.controller.desired_speed_mps, params_.coordinator.zone.downstream_m),
      fleet_(params_, rules_, metrics_, ledger_, served_),
      predictor_(params_) {
  metrics_.penetration = params_.loop.penetration;
}

sumo::Status ControlLoop::Initialise() {
  DescribedRoads roads;
  const sumo::Status s = DescribeRoads(sim_, params_.road, &roads);
  if (!s.Ok()) return s;
  fleet_.SetRoads(std::move(*roads.map));
  time_s_ = sim_.Current().time_s;
  return {};
}

std::map<std::string, double> ControlLoop::CurrentGains() const {
  std::map<std::string, double> gains;
  for (const RoadSlot& s : view_.main) {
    gains[*s.id] = std::isnan(s.vehicle->mu) ? params_.loop.initial_mu : s.vehicle->mu;
  }
  return gains;
}

sumo::Status ControlLoop::StepOnce() {
  clock_.BeginStep();
  sumo::Status status;
  Timed(Phase::kSimulation, [&] { status = sim_.Step(); });
  if (!status.Ok()) {
    CopyTimes();
    return status;
  }
  const sumo::StepData& data = sim_.Current();
  time_s_ = data.time_s;
  ++metrics_.steps;
  Timed(Phase::kObserve, [&] { Observe(data, sim_.StepLength()); });
  Timed(Phase::kMerges, [&] { CompleteMerges(); });
  Timed(Phase::kPlanning, [&] { PlanRamp(); });
  Timed(Phase::kControl, [&] { Control(); });
  Timed(Phase::kActuate, [&] { Actuate(); });
  Timed(Phase::kOutputs, [&] { Report(); });
  const StepClock::StepTime step = clock_.EndStep();
  metrics_.step_latency.Add(step.total_s, ToString(step.longest), time_s_);
  CopyTimes();
  return status;
}

LoopOutcome ControlLoop::Run(double end_time_s, const std::function<bool()>& between_steps) {
  const auto start = StepClock::Clock::now();
  const double start_s = time_s_;
  LoopOutcome outcome;
  const double half_step = 0.5 * sim_.StepLength();
  while (time_s_ + half_step < end_time_s) {
    if (between_steps && !between_steps()) {
      outcome.stop_reason = "stopped on request";
      break;
    }
    const sumo::Status s = StepOnce();
    if (s.code == sumo::StatusCode::kSimulationEnded) {
      outcome.complete = true;
      outcome.stop_reason = "the simulation ended: " + s.message;
      break;
    }
    if (!s.Ok()) {
      outcome.status = s;
      outcome.stop_reason = std::string(sumo::ToString(s.code)) + ": " + s.message;
      break;
    }
  }
  if (outcome.stop_reason.empty()) {
    outcome.complete = true;
    outcome.stop_reason = "reached the end time";
  }
  FlushMerges();
  metrics_.simulated_s = time_s_ - start_s;
  metrics_.served = served_.Figures(metrics_.simulated_s);
  metrics_.wall_s += std::chrono::duration<double>(StepClock::Clock::now() - start).count();
  const sumo::Counters& c = sim_.counters();
  metrics_.vanished_commands = std::max(metrics_.vanished_commands, c.vanished_commands);
  return outcome;
}

void ControlLoop::FlushMerges() { ledger_.Flush(time_s_); }

// The phase totals as the run's metrics report them.
void ControlLoop::CopyTimes() {
  const auto total = [&](Phase p) { return clock_.total_s(p); };
  metrics_.simulation_wall_s = total(Phase::kSimulation);
  metrics_.controller_wall_s = total(Phase::kObserve) + total(Phase::kMerges) +
                               total(Phase::kPlanning) + total(Phase::kControl) +
                               total(Phase::kActuate) + total(Phase::kOutputs);
  metrics_.planning_wall_s = total(Phase::kPlanning);
  metrics_.gains_wall_s = total(Phase::kMerges);
  metrics_.command_wall_s = total(Phase::kActuate);
  metrics_.output_wall_s = total(Phase::kOutputs);
  metrics_.controller_max_step_s = clock_.max_control_s();
}

void ControlLoop::Observe(const sumo::StepData& data, double dt) {
  main_changed_ |= fleet_.Observe(data, dt, policy_.Name(), view_, merged_);
}

void ControlLoop::CompleteMerges() {
  for (TrackedVehicle* t : merged_) ReassignGains(*t);
  ledger_.FinishExpired(time_s_);
  RefreshGains();
}

// The zone a gain decision sees: with cooperation on, the planned ramp vehicles not yet merged
// are placed in it, as the model's vehicles they will be (coordinator/zone.hpp).
coordinator::ZoneSelection ControlLoop::GainZone() const {
  const coordinator::ZoneParams& params = params_.coordinator.zone;
  if (!Cooperating() || !params.planned_ramp_vehicles) {
    return coordinator::SelectZone(view_.main_road, params);
  }
  // Each where its plan's merge puts it on the main road's terms: at v_f, v_f (t_f - t) before
  // the merge point, the point its follower's guard tracks. Its own position and speed on the
  // ramp (a vehicle still at 20 m/s, 150 m out) would have the model's followers close on a slow
  // vehicle that is about to accelerate to v_f.
  std::vector<coordinator::PlannedRampVehicle> planned;
  for (const std::size_t k : PlannedRampIndices()) {
    const coordinator::CubicTrajectory& plan = *view_.ramp_vehicles[k].state->plan;
    const double v_f = plan.Speed(plan.end_time_s());
    planned.push_back({-v_f * std::max(0.0, plan.end_time_s() - time_s_), v_f});
  }
  return coordinator::SelectZoneWithPlanned(view_.main_road, planned, params, params_.controller);
}

// The ramp vehicles with a plan (indices into view_.ramp_vehicles and view_.ramp, most downstream
// first): GainZone's planned[j] is the j-th of them.
std::vector<std::size_t> ControlLoop::PlannedRampIndices() const {
  std::vector<std::size_t> out;
  for (std::size_t k = 0; k < view_.ramp_vehicles.size(); ++k) {
    const coordinator::RampVehicle& v = view_.ramp_vehicles[k];
    if (v.state != nullptr && v.state->plan) out.push_back(k);
  }
  return out;
}

// The ids of a zone's members (coordinator::ZoneSelection::indices), in its order.
std::vector<std::string> ControlLoop::ZoneMemberIds(const std::vector<int>& indices) const {
  const std::vector<std::size_t> planned = PlannedRampIndices();
  std::vector<std::string> ids;
  for (const int i : indices) {
    ids.push_back(i >= 0 ? *view_.main[static_cast<std::size_t>(i)].id
                         : *view_.ramp[planned[static_cast<std::size_t>(-i - 1)]].id);
  }
  return ids;
}

// The merged vehicle's place in a zone (coordinator::ZoneSelection::indices), -1 when it is not
// one of the zone's road vehicles.
int ControlLoop::MergedIndexInZone(const std::vector<int>& indices,
                                   const TrackedVehicle& merged) const {
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int i = indices[k];
    if (i >= 0 && view_.main[static_cast<std::size_t>(i)].vehicle == &merged) {
      return static_cast<int>(k);
    }
  }
  return -1;
}

void ControlLoop::ReassignGains(TrackedVehicle& merged) {
  const coordinator::ZoneSelection zone = GainZone();
  MergeRecord* r = ledger_.Find(merged.merge);
  if (r == nullptr) return;
  if (zone.indices.empty()) {
    r->gain_status = "empty_zone";
    return;
  }
  const coordinator::GainDecision d =
      policy_.AssignAfterMerge(zone.state, MergedIndexInZone(zone.indices, merged));
  r->zone_position_m.assign(zone.state.position_m.begin(), zone.state.position_m.end());
  r->zone_speed_mps.assign(zone.state.speed_mps.begin(), zone.state.speed_mps.end());
  r->gain_time_s = time_s_;
  r->gain_status = coordinator::ToString(d.status);
  r->gain_message = d.message;
  r->gain_decision = coordinator::ToString(d.source);
  r->gain_spread = d.spread;
  r->gain_comfort = coordinator::ToString(d.comfort);
  r->policy_latency_s = d.compute_time_s;
  r->zone_vehicles = ZoneMemberIds(zone.indices);
  if (d.mu.size() != static_cast<Eigen::Index>(zone.indices.size())) return;
  for (std::size_t k = 0; k < zone.indices.size(); ++k) {
    if (zone.indices[k] < 0) continue;  // A planned ramp vehicle: its gain comes at its merge.
    const RoadSlot& s = view_.main[static_cast<std::size_t>(zone.indices[k])];
    const double mu = d.mu(static_cast<Eigen::Index>(k));
    s.vehicle->mu = mu;
    r->assigned_vehicles.push_back(*s.id);
    r->assigned_mu.push_back(mu);
  }
}

// The main road's gains for this step's planning and control, leader first (the initial mu
// where none was assigned yet); after the merges phase, which may assign new ones.
void ControlLoop::RefreshGains() {
  const auto n = static_cast<Eigen::Index>(view_.main.size());
  gains_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double mu = view_.main[static_cast<std::size_t>(i)].vehicle->mu;
    gains_(i) = std::isnan(mu) ? params_.loop.initial_mu : mu;
  }
}

bool ControlLoop::Cooperating() const {
  return params_.coordinator.cooperation.enabled && !view_.main.empty();
}

void ControlLoop::PlanRamp() {
  const coordinator::RampDemand demand =
      coordinator::AssessRamp(params_.coordinator.planner, view_.ramp_vehicles, time_s_);
  // A main-road vehicle that entered after a plan was made was not in its prediction: the
  // plans are checked against the new prediction then.
  // With cooperation the main road's response also drifts from the prediction a plan was made
  // with (gain changes at other merges, guards that bind): the plans are checked every
  // replan_interval_s too.
  const bool due = Cooperating() && time_s_ >= next_recheck_s_;
  const bool recheck = (main_changed_ || due) && demand.has_plans;
  main_changed_ = false;
  if (recheck) next_recheck_s_ = time_s_ + params_.loop.replan_interval_s;
  if (!demand.wants_plan && !recheck) return;
  arrivals_.clear();
  const bool cooperating = Cooperating();
  if (!predictor_.Predict(view_, gains_, cooperating, arrivals_, metrics_)) {
    ++metrics_.infeasible_reasons["main_road_prediction"];
    return;
  }
  // The crossings of the last t_min seconds still constrain a merge that comes soon.
  const std::size_t predicted = arrivals_.size();
  ledger_.RecentCrossings(time_s_, arrivals_);
  std::optional<coordinator::CooperativeRoad> road;
  if (cooperating) {
    road = predictor_.CooperativeRoad(view_, gains_, std::span(arrivals_).subspan(predicted));
  }
  const coordinator::ScheduleResult result =
      coordinator::ScheduleRamp(params_.coordinator, rules_, view_.ramp_vehicles, arrivals_,
                                recheck, time_s_, road ? &*road : nullptr);
  metrics_.plans += result.plans;
  metrics_.replans += result.replans;
  metrics_.terminal_speed_fallbacks += result.terminal_speed_fallbacks;
  metrics_.cooperative_plans += result.cooperative_plans;
  metrics_.cooperation_predictions += result.cooperation_predictions;
  if (result.infeasible) {
    ++metrics_.infeasible_plans;
    ++metrics_.infeasible_reasons[coordinator::ToString(*result.infeasible)];
  }
}

void ControlLoop::Control() {
  commands_.clear();
  MainRoadControl();
  RampControl();
}

// F_i for every controlled main-road vehicle (coordinator/road_control.hpp).
void ControlLoop::MainRoadControl() {
  const coordinator::MainRoadInput in{&view_.main_road,    &gains_, view_.main_keys,
                                      view_.ramp_vehicles, time_s_, view_.main_plans};
  coordinator::MainRoadAccelerations(params_.coordinator, params_.controller, in, virtual_states_,
                                     accel_);
  for (std::size_t i = 0; i < view_.main.size(); ++i) {
    const RoadSlot& s = view_.main[i];
    TrackedVehicle& t = *s.vehicle;
    if (!t.controlled) continue;  // A neighbour of the others, driven by SUMO.
    if (std::isnan(t.mu)) t.mu = params_.loop.initial_mu;
    double a = accel_(static_cast<Eigen::Index>(i));
    if (Mixed()) a = MixedMainRoadCommand(i, a);
    commands_.push_back({&s, a});
  }
}

// A ramp vehicle SUMO drives that would reach the merge point up to this long after a controlled
// main-road vehicle is yielded to as well: SUMO's junction model lets it go when the two arrive
// together (s; measured: side-by-side collisions at the merge point without it).
constexpr double kYieldMarginS = 1.0;

bool ControlLoop::Mixed() const { return params_.loop.penetration < 1.0; }

// The vehicles controlled main-road vehicle i must stay behind (its leader, and a ramp vehicle
// SUMO merges first), and its command filtered for them (coordinator/mixed_traffic.hpp).
double ControlLoop::MixedMainRoadCommand(std::size_t i, double accel_mps2) const {
  const RoadSlot& self = view_.main[i];
  std::array<coordinator::Obstacle, 2> obstacles;
  std::size_t n = 0;
  if (i > 0) obstacles[n++] = ObstacleAhead(view_.main[i - 1], self);
  if (const RoadSlot* merging = SumoMergingAhead(self)) {
    obstacles[n++] = ObstacleAhead(*merging, self);
  }
  return MixedCommand(accel_mps2, self, std::span(obstacles.data(), n));
}

double ControlLoop::MixedCommand(double accel_mps2, const RoadSlot& self,
                                 std::span<const coordinator::Obstacle> obstacles) const {
  return coordinator::MixedTrafficCommand(params_.controller, params_.coordinator.cooperation,
                                          params_.coordinator.planner,
                                          params_.loop.fallback_decel_mps2, accel_mps2,
                                          self.speed_mps, obstacles);
}

coordinator::Obstacle ControlLoop::ObstacleAhead(const RoadSlot& leader, const RoadSlot& self) {
  return {leader.position_m - self.position_m, leader.speed_mps, leader.reading->accel_mps2,
          !leader.vehicle->controlled};
}

// The ramp vehicle SUMO drives that is nearest ahead of main-road vehicle `self` before the
// merge point (both measured to it) and would reach it first, or less than kYieldMarginS after
// it, or null: SUMO merges it by its own rules, so a controlled vehicle yields to it (not to one
// that waits, standing). The ramp vehicle's arrival counts its acceleration: SUMO's model
// accelerates it towards a gap it has chosen, there sooner than its speed says (measured: with
// the speed alone the yield came a second late, at spacings below L).
const RoadSlot* ControlLoop::SumoMergingAhead(const RoadSlot& self) const {
  if (self.position_m >= 0.0) return nullptr;
  const double own = coordinator::ArrivalTimeS(-self.position_m, self.speed_mps, 0.0);
  const RoadSlot* nearest = nullptr;
  for (const RoadSlot& r : view_.ramp) {  // Most downstream first: the last one ahead is nearest.
    if (r.position_m <= self.position_m) break;
    if (r.vehicle->controlled) continue;
    const double arrival =
        coordinator::ArrivalTimeS(-r.position_m, r.speed_mps, r.reading->accel_mps2);
    if (arrival < own + kYieldMarginS) nearest = &r;
  }
  return nearest;
}

// The main-road vehicle nearest ahead of `position_m` (the one the first ramp vehicle follows
// once it crosses the merge point), or null.
const RoadSlot* ControlLoop::MainRoadVehicleAhead(double position_m) const {
  const RoadSlot* nearest = nullptr;
  for (const RoadSlot& m : view_.main) {  // Leader first: the last one ahead is the nearest.
    if (m.position_m <= position_m) break;
    nearest = &m;
  }
  return nearest;
}

// Every controlled ramp vehicle its cubic's speed or, unplanned in the zone, the hold law.
void ControlLoop::RampControl() {
  const coordinator::HoldLine hold{params_.loop.hold_distance_m, params_.loop.hold_margin_m};
  double ahead_m = std::numeric_limits<double>::infinity();  // The ramp vehicle ahead's position.
  std::int64_t held = 0;
  const RoadSlot* ahead = nullptr;  // The ramp vehicle ahead.
  for (const RoadSlot& s : view_.ramp) {
    const double ahead_position_m = std::exchange(ahead_m, s.position_m);
    const RoadSlot* leader = std::exchange(ahead, &s);
    if (!s.vehicle->controlled) continue;
    const coordinator::RampCommand c = coordinator::RampAcceleration(
        params_.coordinator.planner, hold, s.vehicle->schedule, s.position_m, s.speed_mps,
        ahead_position_m, time_s_, view_.step_s);
    if (leader == nullptr) leader = MainRoadVehicleAhead(s.position_m);
    if (c.accel_mps2) {
      double a = *c.accel_mps2;
      if (Mixed()) {
        const std::array<coordinator::Obstacle, 1> ahead{
            leader != nullptr ? ObstacleAhead(*leader, s) : coordinator::Obstacle{}};
        a = MixedCommand(a, s, std::span(ahead.data(), leader != nullptr ? 1 : 0));
      }
      commands_.push_back({&s, a});
    }
    held += c.held ? 1 : 0;
  }
  metrics_.held_vehicle_steps += held;
  served_.OnQueue(held);
}

void ControlLoop::Actuate() {
  const coordinator::PlannerParams& planner = params_.coordinator.planner;
  const ActuationLimits limits{params_.controller.max_speed_mps, params_.loop.fallback_decel_mps2,
                               planner.min_accel_mps2, planner.max_accel_mps2};
  if (params_.loop.command_delay_steps > 0) DelayCommands();
  if (params_.loop.actuation_lag_s > 0.0) {
    for (Command& c : commands_) {
      c.accel_mps2 = LaggedAcceleration(c.slot->reading->accel_mps2, c.accel_mps2,
                                        params_.loop.actuation_lag_s, view_.step_s);
    }
  }
  SendCommands(sim_, commands_, limits, time_s_, view_.step_s, metrics_);
  if (colour_by_role_) {
    PaintRoles(sim_, view_, params_.coordinator.planner.ramp_zone_length_m);
  }
}

// This step's commands into each vehicle's delay line, and the ones issued
// loop.command_delay_steps ago out of it, in place of them (main road first, as issued).
void ControlLoop::DelayCommands() {
  const std::int64_t step = metrics_.steps;
  for (const Command& c : commands_) c.slot->vehicle->delayed.Issue(step, c.accel_mps2);
  commands_.clear();
  for (const std::vector<RoadSlot>* road : {&view_.main, &view_.ramp}) {
    for (const RoadSlot& s : *road) {
      if (!s.vehicle->controlled) continue;
      const std::optional<double> due =
          s.vehicle->delayed.Due(step, params_.loop.command_delay_steps);
      if (due) commands_.push_back({&s, *due});
    }
  }
}

void ControlLoop::Report() {
  rows_.clear();
  AppendTrajectoryRows(view_, rows_);
  if (observer_) observer_->OnStep(rows_);
}

}  // namespace mergemu::runtime
