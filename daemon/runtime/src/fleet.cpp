#include "mergemu/runtime/fleet.hpp"

#include <algorithm>
#include <cmath>
#include <span>

#include "mergemu/runtime/mixed_traffic.hpp"

namespace mergemu::runtime {

bool Fleet::Observe(const sumo::StepData& data, double dt, const char* policy, StepView& view,
                    std::vector<TrackedVehicle*>& merged) {
  metrics_.collision_reports += static_cast<std::int64_t>(data.collided.size());
  metrics_.teleports += static_cast<std::int64_t>(data.teleport_started.size());
  metrics_.vanished += static_cast<std::int64_t>(data.vanished.size());
  metrics_.vehicles_arrived += static_cast<std::int64_t>(data.arrived.size());
  view.main.clear();  // It points into tracked_, which Forget changes.
  view.ramp.clear();
  for (const std::string& id : data.arrived) Forget(id, data.time_s, true);
  for (const std::string& id : data.vanished) Forget(id, data.time_s, false);
  merged.clear();
  view.time_s = data.time_s;
  view.step_s = dt;
  bool entered_main = false;
  for (const sumo::VehicleState& v : data.vehicles) {
    entered_main |= Track({v, dt, policy, view, merged});
  }
  CompleteView(view, params_.controller.max_speed_mps);
  for (std::size_t i = 1; i < view.main.size(); ++i) {
    metrics_.min_spacing_m =
        std::min(metrics_.min_spacing_m, view.main[i - 1].position_m - view.main[i].position_m);
  }
  return entered_main;
}

std::vector<VehicleMetrics> Fleet::vehicle_metrics() const {
  std::vector<VehicleMetrics> all = finished_;
  std::vector<const TrackedVehicle*> live;
  for (const auto& [id, t] : tracked_) live.push_back(&t);
  std::sort(live.begin(), live.end(), [](const TrackedVehicle* a, const TrackedVehicle* b) {
    return a->ordinal < b->ordinal;
  });
  for (const TrackedVehicle* t : live) all.push_back(t->metrics);
  return all;
}

void Fleet::Forget(const std::string& id, double now_s, bool arrived) {
  const auto it = tracked_.find(id);
  if (it == tracked_.end()) return;
  it->second.metrics.left = true;
  it->second.metrics.arrived = arrived;
  ledger_.Finish(it->second.merge, now_s);
  served_.OnLeft(id);
  finished_.push_back(it->second.metrics);
  tracked_.erase(it);
}

bool Fleet::Track(const Reading& r) {
  const sumo::VehicleState& v = r.v;
  const double now_s = r.view.time_s;
  auto [it, inserted] = tracked_.try_emplace(v.id);
  TrackedVehicle& t = it->second;
  if (inserted) FirstSight(v.id, t, now_s);
  t.metrics.last_seen_s = now_s;
  if (!v.on_road) {
    t.commanded_accel_mps2 = kNone;  // A teleport breaks the command's step.
    t.seen_before = false;
    return false;
  }
  Account(t, r);
  const Place place = road_map_->Locate(v.road_id, v.lane_position_m);
  if (inserted) {
    t.metrics.first_road = place.road;
    if (place.road == Road::kRamp) served_.OnRampDeparted();
  }
  if (place.road == Road::kOther) {
    t.road = Road::kOther;
    t.seen_before = false;
    return false;
  }
  DetectCrossing(t, place, r);
  t.road = place.road;
  t.position_m = place.position_m;
  t.seen_before = true;
  if (place.road == Road::kMain && t.metrics.first_road == Road::kMain) {
    served_.OnMainStep(v.id, place.position_m, v.speed_mps, r.dt);
  }
  if (place.road == Road::kRamp && !t.zone_entered &&
      coordinator::InRampZone(params_.coordinator.planner, place.position_m)) {
    t.zone_entered = true;
    served_.OnRampEntered(v.id, now_s, FreeFlowTime(t, place.position_m, v.speed_mps, now_s));
  }
  (place.road == Road::kMain ? r.view.main : r.view.ramp)
      .push_back({&it->first, &t, place.position_m, v.speed_mps, &v});
  return inserted && place.road == Road::kMain;
}

void Fleet::FirstSight(const std::string& id, TrackedVehicle& t, double now_s) {
  t.ordinal = next_ordinal_++;
  t.metrics.id = id;
  t.metrics.entered_s = now_s;
  ++metrics_.vehicles_seen;
  t.controlled = DrawnControlled(params_.loop.penetration, params_.loop.penetration_seed, id);
  ++(t.controlled ? metrics_.controlled_vehicles : metrics_.uncontrolled_vehicles);
}

// The realised acceleration of the step just done: against what was commanded for it (a command
// sent in the step the speed mode was set may still have been checked by SUMO), and into the
// vehicle's, the run's and its merge record's figures.
void Fleet::Account(TrackedVehicle& t, const Reading& r) {
  const double a = r.v.accel_mps2;
  if (!std::isnan(t.commanded_accel_mps2) && t.speed_mode_time_s < r.view.time_s - r.dt - 1e-9) {
    metrics_.max_command_error_mps2 =
        std::max(metrics_.max_command_error_mps2, std::abs(a - t.commanded_accel_mps2));
  }
  t.commanded_accel_mps2 = kNone;
  t.metrics.peak_abs_accel_mps2 = std::max(t.metrics.peak_abs_accel_mps2, std::abs(a));
  t.metrics.integral_sq_accel += a * a * r.dt;
  metrics_.peak_abs_accel_mps2 = std::max(metrics_.peak_abs_accel_mps2, std::abs(a));
  metrics_.integral_sq_accel += a * a * r.dt;
  if (std::isfinite(r.v.time_loss_s)) t.metrics.time_loss_s = r.v.time_loss_s;
  if (t.metrics.merged) {
    AddSettleReading(t.metrics.settle, params_.controller.desired_speed_mps, r.view.time_s,
                     r.v.speed_mps);
  }
  if (t.merge != MergeLedger::kNoRecord && !ledger_.TrackAcceleration(t.merge, a)) {
    t.merge = MergeLedger::kNoRecord;
  }
}

// A front that crossed x = 0 between the last two readings, on the main road or from the ramp
// onto it: its time is interpolated within the step; the speed at the crossing is not known, the
// first reading after it is.
void Fleet::DetectCrossing(TrackedVehicle& t, const Place& place, const Reading& r) {
  if (!t.seen_before || t.position_m >= 0.0 || place.position_m < 0.0) return;
  if (!(t.road == Road::kMain || (t.road == Road::kRamp && place.road == Road::kMain))) return;
  const double fraction = -t.position_m / (place.position_m - t.position_m);
  const bool from_ramp = t.road == Road::kRamp;
  const double crossed_s = r.view.time_s - r.dt + fraction * r.dt;
  const MergeLedger::Handle h =
      ledger_.OnCrossing(r.v.id, crossed_s, from_ramp, t.schedule, r.v.speed_mps, r.policy);
  served_.OnCrossing(r.v.id, crossed_s, from_ramp);
  if (from_ramp) {
    t.metrics.merged = true;
    StartSettling(t.metrics.settle, crossed_s);
    AddSettleReading(t.metrics.settle, params_.controller.desired_speed_mps, r.view.time_s,
                     r.v.speed_mps);
    t.merge = h;
    r.merged.push_back(&t);
  }
}

// The served-demand figures' free-flow time: the earliest merge the scheduler finds from this
// state with nothing else on either road (the time to the merge point at the current speed when
// even that has no plan).
double Fleet::FreeFlowTime(const TrackedVehicle& t, double position_m, double speed_mps,
                           double now_s) const {
  coordinator::RampPlanState alone;
  const coordinator::RampVehicle vehicle{t.ordinal, position_m, speed_mps, &alone};
  (void)coordinator::ScheduleRamp(params_.coordinator, rules_, std::span(&vehicle, 1), {},
                                  /*recheck=*/false, now_s);
  if (alone.plan) return alone.plan->end_time_s() - now_s;
  return -position_m / std::max(speed_mps, 1.0);
}

}  // namespace mergemu::runtime
