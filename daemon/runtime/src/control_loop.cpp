#include "mergemu/runtime/control_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/coordinator/hold.hpp"
#include "mergemu/coordinator/zone.hpp"
#include "mergemu/model/controller.hpp"
#include "mergemu/runtime/describe_roads.hpp"
#include "mergemu/runtime/mixed_traffic.hpp"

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
      served_(params_.controller.desired_speed_mps, params_.coordinator.zone.downstream_m) {}

sumo::Status ControlLoop::Initialise() {
  DescribedRoads roads;
  const sumo::Status s = DescribeRoads(sim_, params_.road, &roads);
  if (!s.Ok()) return s;
  road_map_ = std::move(roads.map);
  time_s_ = sim_.Current().time_s;
  return {};
}

std::vector<VehicleMetrics> ControlLoop::vehicle_metrics() const {
  std::vector<VehicleMetrics> all = finished_;
  std::vector<const TrackedVehicle*> live;
  for (const auto& [id, t] : tracked_) live.push_back(&t);
  std::sort(live.begin(), live.end(), [](const TrackedVehicle* a, const TrackedVehicle* b) {
    return a->ordinal < b->ordinal;
  });
  for (const TrackedVehicle* t : live) all.push_back(t->metrics);
  return all;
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

void ControlLoop::Forget(const std::string& id) {
  const auto it = tracked_.find(id);
  if (it == tracked_.end()) return;
  ledger_.Finish(it->second.merge, time_s_);
  served_.OnLeft(id);
  finished_.push_back(it->second.metrics);
  tracked_.erase(it);
}

void ControlLoop::Observe(const sumo::StepData& data, double dt) {
  metrics_.collision_reports += static_cast<std::int64_t>(data.collided.size());
  metrics_.teleports += static_cast<std::int64_t>(data.teleport_started.size());
  metrics_.vanished += static_cast<std::int64_t>(data.vanished.size());
  metrics_.vehicles_arrived += static_cast<std::int64_t>(data.arrived.size());
  view_.main.clear();  // It points into tracked_, which Forget changes.
  view_.ramp.clear();
  for (const std::string& id : data.arrived) Forget(id);
  for (const std::string& id : data.vanished) Forget(id);
  merged_.clear();
  view_.time_s = data.time_s;
  view_.step_s = dt;
  for (const sumo::VehicleState& v : data.vehicles) Track(v, dt);
  CompleteView(view_);
  for (std::size_t i = 1; i < view_.main.size(); ++i) {
    metrics_.min_spacing_m =
        std::min(metrics_.min_spacing_m, view_.main[i - 1].position_m - view_.main[i].position_m);
  }
}

// One vehicle's reading: its accounting, its place, a crossing of the merge point, its slot.
void ControlLoop::Track(const sumo::VehicleState& v, double dt) {
  const double now_s = view_.time_s;
  auto [it, inserted] = tracked_.try_emplace(v.id);
  TrackedVehicle& t = it->second;
  if (inserted) {
    t.ordinal = next_ordinal_++;
    t.metrics.id = v.id;
    t.metrics.entered_s = now_s;
    ++metrics_.vehicles_seen;
    t.controlled = DrawnControlled(params_.loop.penetration, params_.loop.penetration_seed, v.id);
    ++(t.controlled ? metrics_.controlled_vehicles : metrics_.uncontrolled_vehicles);
  }
  t.metrics.last_seen_s = now_s;
  if (!v.on_road) {
    t.commanded_accel_mps2 = kNone;  // A teleport breaks the command's step.
    t.seen_before = false;
    return;
  }
  // The realised acceleration of the step just done against what was commanded for it; a
  // command sent in the step the speed mode was set may still have been checked by SUMO.
  if (!std::isnan(t.commanded_accel_mps2) && t.speed_mode_time_s < now_s - dt - 1e-9) {
    metrics_.max_command_error_mps2 =
        std::max(metrics_.max_command_error_mps2, std::abs(v.accel_mps2 - t.commanded_accel_mps2));
  }
  t.commanded_accel_mps2 = kNone;
  const double a = v.accel_mps2;
  t.metrics.peak_abs_accel_mps2 = std::max(t.metrics.peak_abs_accel_mps2, std::abs(a));
  t.metrics.integral_sq_accel += a * a * dt;
  metrics_.peak_abs_accel_mps2 = std::max(metrics_.peak_abs_accel_mps2, std::abs(a));
  metrics_.integral_sq_accel += a * a * dt;
  if (t.merge != MergeLedger::kNoRecord && !ledger_.TrackAcceleration(t.merge, a)) {
    t.merge = MergeLedger::kNoRecord;
  }

  const Place place = road_map_->Locate(v.road_id, v.lane_position_m);
  if (inserted) {
    t.metrics.first_road = place.road;
    if (place.road == Road::kMain) main_changed_ = true;
    if (place.road == Road::kRamp) served_.OnRampDeparted();
  }
  if (place.road == Road::kOther) {
    t.road = Road::kOther;
    t.seen_before = false;
    return;
  }
  if (t.seen_before && t.position_m < 0.0 && place.position_m >= 0.0 &&
      (t.road == Road::kMain || (t.road == Road::kRamp && place.road == Road::kMain))) {
    // Interpolated within the step: the front crossed x = 0 between the two readings. The
    // speed at the crossing is not known; the first reading after it is.
    const double fraction = -t.position_m / (place.position_m - t.position_m);
    const bool from_ramp = t.road == Road::kRamp;
    const double crossed_s = now_s - dt + fraction * dt;
    const MergeLedger::Handle h =
        ledger_.OnCrossing(v.id, crossed_s, from_ramp, t.schedule, v.speed_mps, policy_.Name());
    served_.OnCrossing(v.id, crossed_s, from_ramp);
    if (from_ramp) {
      t.metrics.merged = true;
      t.merge = h;
      merged_.push_back(&t);
    }
  }
  t.road = place.road;
  t.position_m = place.position_m;
  t.seen_before = true;
  if (place.road == Road::kMain && t.metrics.first_road == Road::kMain) {
    served_.OnMainStep(v.id, place.position_m, v.speed_mps, dt);
  }
  if (place.road == Road::kRamp && !t.zone_entered &&
      coordinator::InRampZone(params_.coordinator.planner, place.position_m)) {
    t.zone_entered = true;
    served_.OnRampEntered(v.id, now_s, FreeFlowTime(t, place.position_m, v.speed_mps));
  }
  (place.road == Road::kMain ? view_.main : view_.ramp)
      .push_back({&it->first, &t, place.position_m, v.speed_mps, &v});
}

// The served-demand figures' free-flow time: the earliest merge the scheduler finds from this
// state with nothing else on either road (the time to the merge point at the current speed when
// even that has no plan).
double ControlLoop::FreeFlowTime(const TrackedVehicle& t, double position_m, double speed_mps) {
  coordinator::RampPlanState alone;
  const coordinator::RampVehicle vehicle{t.ordinal, position_m, speed_mps, &alone};
  (void)coordinator::ScheduleRamp(params_.coordinator, rules_, std::span(&vehicle, 1), {},
                                  /*recheck=*/false, view_.time_s);
  if (alone.plan) return alone.plan->end_time_s() - view_.time_s;
  return -position_m / std::max(speed_mps, 1.0);
}

void ControlLoop::CompleteMerges() {
  for (TrackedVehicle* t : merged_) ReassignGains(*t);
  ledger_.FinishExpired(time_s_);
}

void ControlLoop::ReassignGains(TrackedVehicle& merged) {
  const coordinator::ZoneSelection zone =
      coordinator::SelectZone(view_.main_road, params_.coordinator.zone);
  MergeRecord* r = ledger_.Find(merged.merge);
  if (r == nullptr) return;
  if (zone.indices.empty()) {
    r->gain_status = "empty_zone";
    return;
  }
  const coordinator::GainDecision d = policy_.Assign(zone.state);
  r->zone_position_m.assign(zone.state.position_m.begin(), zone.state.position_m.end());
  r->zone_speed_mps.assign(zone.state.speed_mps.begin(), zone.state.speed_mps.end());
  r->gain_time_s = time_s_;
  r->gain_status = coordinator::ToString(d.status);
  r->gain_message = d.message;
  r->policy_latency_s = d.compute_time_s;
  if (d.mu.size() != static_cast<Eigen::Index>(zone.indices.size())) return;
  for (std::size_t k = 0; k < zone.indices.size(); ++k) {
    const RoadSlot& s = view_.main[static_cast<std::size_t>(zone.indices[k])];
    const double mu = d.mu(static_cast<Eigen::Index>(k));
    s.vehicle->mu = mu;
    r->assigned_vehicles.push_back(*s.id);
    r->assigned_mu.push_back(mu);
  }
}

const Eigen::VectorXd& ControlLoop::MainGains() {
  const auto n = static_cast<Eigen::Index>(view_.main.size());
  gains_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double mu = view_.main[static_cast<std::size_t>(i)].vehicle->mu;
    gains_(i) = std::isnan(mu) ? params_.loop.initial_mu : mu;
  }
  return gains_;
}

// The main road's state for the model: speeds capped at the controller's v_max (its state space).
model::PlatoonState ControlLoop::ModelRoad() const {
  model::PlatoonState road = view_.main_road;
  road.speed_mps = road.speed_mps.cwiseMin(params_.controller.max_speed_mps);
  return road;
}

// The main road's predicted crossings, from the model with every vehicle's own gain: the kept
// prediction while the road follows it (forecast.hpp), else a new one. False when the model
// refused the state.
bool ControlLoop::PredictMainArrivals(std::vector<double>& arrivals) {
  if (view_.main.empty()) return true;
  const model::PlatoonState road = ModelRoad();
  const Eigen::VectorXd& mu = MainGains();
  if (auto kept =
          forecast_.Follow(road, view_.main_keys, mu, time_s_, coordinator::ForecastTolerance{})) {
    ++metrics_.predictions_reused;
    arrivals.insert(arrivals.end(), kept->begin(), kept->end());
    return true;
  }
  coordinator::ArrivalPrediction prediction = coordinator::PredictArrivals(
      params_.controller, params_.coordinator.prediction, road, mu, time_s_);
  ++metrics_.predictions;
  if (prediction.status == coordinator::PredictionStatus::kInvalidInput) return false;
  for (const auto& t : prediction.arrival_time_s) {
    if (t) arrivals.push_back(*t);
  }
  forecast_.Keep(std::move(prediction), view_.main_keys, mu, time_s_);
  return true;
}

bool ControlLoop::Cooperating() const {
  return params_.coordinator.cooperation.enabled && !view_.main.empty();
}

// The same with the planned ramp vehicles as virtual vehicles on the main road
// (coordinator/cooperation.hpp), kept in cooperative_ for the cooperative planner.
bool ControlLoop::PredictCooperatively(std::vector<double>& arrivals) {
  const std::vector<coordinator::VirtualVehicle> virtuals =
      coordinator::VirtualVehicles(params_.controller, view_.ramp_vehicles, view_.main_keys,
                                   view_.main_road.position_m, time_s_);
  cooperative_ = coordinator::PredictCooperativeArrivals(
      params_.controller, params_.coordinator.cooperation, params_.coordinator.planner,
      params_.coordinator.prediction, ModelRoad(), MainGains(), virtuals, time_s_,
      std::numeric_limits<double>::infinity());
  ++metrics_.predictions;
  if (cooperative_.status == coordinator::PredictionStatus::kInvalidInput) return false;
  for (double t : cooperative_.KnownTimes()) arrivals.push_back(t);
  return true;
}

void ControlLoop::PlanRamp() {
  const coordinator::RampDemand demand =
      coordinator::AssessRamp(params_.coordinator.planner, view_.ramp_vehicles, time_s_);
  // A main-road vehicle that entered after a plan was made was not in its prediction: the
  // plans are checked against the new prediction then.
  const bool recheck = main_changed_ && demand.has_plans;
  main_changed_ = false;
  if (!demand.wants_plan && !recheck) return;
  arrivals_.clear();
  const bool cooperating = Cooperating();
  if (!(cooperating ? PredictCooperatively(arrivals_) : PredictMainArrivals(arrivals_))) {
    ++metrics_.infeasible_reasons["main_road_prediction"];
    return;
  }
  // The crossings of the last t_min seconds still constrain a merge that comes soon.
  const std::size_t predicted = arrivals_.size();
  ledger_.RecentCrossings(time_s_, arrivals_);
  std::optional<coordinator::CooperativeRoad> road;
  if (cooperating) {
    cooperative_road_ = ModelRoad();
    road = coordinator::CooperativeRoad{
        &params_.controller, &cooperative_road_, &gains_,
        view_.main_keys,     &cooperative_,      std::span(arrivals_).subspan(predicted)};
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
  if (Cooperating()) {
    CooperativeControl();
  } else {
    SeedControl();
  }
  RampControl();
}

// F_i of seed eq. (2) for every controlled main-road vehicle.
void ControlLoop::SeedControl() {
  const model::ControllerParams& p = params_.controller;
  const std::size_t n = view_.main.size();
  for (std::size_t i = 0; i < n; ++i) {
    const RoadSlot& s = view_.main[i];
    const double ahead = i > 0 ? view_.main[i - 1].position_m - s.position_m : model::kNoNeighbour;
    const double behind =
        i + 1 < n ? s.position_m - view_.main[i + 1].position_m : model::kNoNeighbour;
    TrackedVehicle& t = *s.vehicle;
    if (!t.controlled) continue;  // A neighbour of the others, driven by SUMO.
    if (std::isnan(t.mu)) t.mu = params_.loop.initial_mu;
    commands_.push_back({&s, model::CruiseAcceleration(p, std::min(s.speed_mps, p.max_speed_mps),
                                                       t.mu, ahead, behind)});
  }
}

// The same with the planned ramp vehicles as virtual vehicles in their neighbours' interaction
// terms (coordinator/cooperation.hpp); without any it is SeedControl's law.
void ControlLoop::CooperativeControl() {
  const coordinator::CooperationParams& coop = params_.coordinator.cooperation;
  virtual_states_.clear();
  for (const coordinator::VirtualVehicle& w :
       coordinator::VirtualVehicles(params_.controller, view_.ramp_vehicles, view_.main_keys,
                                    view_.main_road.position_m, time_s_)) {
    virtual_states_.push_back(coordinator::StateAt(coop, w, time_s_));
  }
  if (virtual_states_.empty()) {
    SeedControl();
    return;
  }
  const auto n = static_cast<Eigen::Index>(view_.main.size());
  accel_.resize(n);
  coordinator::CooperativeAccelerations(params_.controller, coop, params_.coordinator.planner,
                                        view_.main_road.position_m, view_.main_road.speed_mps,
                                        MainGains(), virtual_states_, accel_);
  for (Eigen::Index i = 0; i < n; ++i) {
    const RoadSlot& s = view_.main[static_cast<std::size_t>(i)];
    TrackedVehicle& t = *s.vehicle;
    if (!t.controlled) continue;
    if (std::isnan(t.mu)) t.mu = params_.loop.initial_mu;
    commands_.push_back({&s, accel_(i)});
  }
}

// Every planned ramp vehicle its cubic's speed, every unplanned one in the zone the hold law.
void ControlLoop::RampControl() {
  const coordinator::PlannerParams& planner = params_.coordinator.planner;
  const coordinator::HoldLine hold{params_.loop.hold_distance_m, params_.loop.hold_margin_m};
  double ahead_m = std::numeric_limits<double>::infinity();  // The ramp vehicle ahead's position.
  std::int64_t held = 0;
  for (const RoadSlot& s : view_.ramp) {
    if (!s.vehicle->controlled) {
      ahead_m = s.position_m;
      continue;
    }
    const coordinator::RampPlanState& plan = s.vehicle->schedule;
    if (plan.plan) {
      // The cubic's speed one step ahead; past t_f (the front not yet on the merge edge) the
      // terminal speed is held.
      const double t_next = std::min(time_s_ + view_.step_s, plan.plan->end_time_s());
      commands_.push_back({&s, (plan.plan->Speed(t_next) - s.speed_mps) / view_.step_s});
    } else if (s.position_m >= -planner.ramp_zone_length_m) {
      commands_.push_back(
          {&s, coordinator::HoldAcceleration(planner, hold, s.position_m, s.speed_mps, ahead_m)});
      ++metrics_.held_vehicle_steps;
      ++held;
    }
    ahead_m = s.position_m;
  }
  served_.OnQueue(held);
}

void ControlLoop::Actuate() {
  const coordinator::PlannerParams& planner = params_.coordinator.planner;
  const ActuationLimits limits{params_.controller.max_speed_mps, params_.loop.fallback_decel_mps2,
                               planner.min_accel_mps2, planner.max_accel_mps2};
  if (params_.loop.actuation_lag_s > 0.0) {
    for (Command& c : commands_) {
      c.accel_mps2 = LaggedAcceleration(c.slot->reading->accel_mps2, c.accel_mps2,
                                        params_.loop.actuation_lag_s, view_.step_s);
    }
  }
  SendCommands(sim_, commands_, limits, time_s_, view_.step_s, metrics_);
  Paint();
}

// For sumo-gui: each vehicle's colour by its role this step, sent only when it changes.
void ControlLoop::Paint() {
  if (!colour_by_role_) return;
  const model::OptimizerOptions range;  // The gains' range, for the shade.
  const auto paint = [&](const RoadSlot& s, Role role) {
    TrackedVehicle& t = *s.vehicle;
    if (!t.controlled) role = Role::kRampSumo;  // SUMO drives it wherever it is.
    const sumo::Color c = RoleColour(role, t.mu, range.mu_min, range.mu_max);
    if (t.painted && t.painted->r == c.r && t.painted->g == c.g && t.painted->b == c.b) return;
    if (sim_.SetColor(*s.id, c) == sumo::CommandStatus::kOk) t.painted = c;
  };
  for (const RoadSlot& s : view_.main)
    paint(s, s.vehicle->metrics.merged ? Role::kMerged : Role::kMain);
  const double zone_m = params_.coordinator.planner.ramp_zone_length_m;
  for (const RoadSlot& s : view_.ramp) {
    if (s.vehicle->schedule.plan) {
      paint(s, Role::kRampPlanned);
    } else {
      paint(s, s.position_m >= -zone_m ? Role::kRampHeld : Role::kRampSumo);
    }
  }
}

void ControlLoop::Report() {
  rows_.clear();
  // A vehicle's row, with SUMO's own view of where it is (as its FCD output has it).
  const auto row = [&](const RoadSlot& s, Road road, double mu) {
    const sumo::VehicleState& r = *s.reading;
    return TrajectoryRow{time_s_,      *s.id,
                         road,         s.position_m,
                         s.speed_mps,  s.vehicle->commanded_accel_mps2,
                         mu,           r.road_id,
                         r.lane_index, r.lane_position_m,
                         r.x_m,        r.y_m};
  };
  for (const RoadSlot& s : view_.main) {
    rows_.push_back(row(s, Road::kMain, s.vehicle->controlled ? s.vehicle->mu : kNone));
  }
  for (const RoadSlot& s : view_.ramp) rows_.push_back(row(s, Road::kRamp, kNone));
  if (observer_) observer_->OnStep(rows_);
}

}  // namespace mergemu::runtime
