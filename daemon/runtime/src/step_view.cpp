#include "mergemu/runtime/step_view.hpp"

#include <algorithm>

namespace mergemu::runtime {

void CompleteView(StepView& view, double max_speed_mps) {
  // Leader first: decreasing position; ties (which cannot happen without an overlap) by id.
  const auto leader_first = [](const RoadSlot& a, const RoadSlot& b) {
    return a.position_m != b.position_m ? a.position_m > b.position_m : *a.id < *b.id;
  };
  std::sort(view.main.begin(), view.main.end(), leader_first);
  std::sort(view.ramp.begin(), view.ramp.end(), leader_first);

  const auto n = static_cast<Eigen::Index>(view.main.size());
  view.main_road.position_m.resize(n);
  view.main_road.speed_mps.resize(n);
  view.main_keys.clear();
  view.main_plans.clear();
  for (Eigen::Index i = 0; i < n; ++i) {
    const RoadSlot& s = view.main[static_cast<std::size_t>(i)];
    view.main_road.position_m(i) = s.position_m;
    view.main_road.speed_mps(i) = s.speed_mps;
    view.main_keys.push_back(s.vehicle->ordinal);
    const coordinator::RampPlanState& plan = s.vehicle->schedule;
    view.main_plans.push_back(s.vehicle->controlled && plan.plan ? &plan : nullptr);
  }
  view.model_road.position_m = view.main_road.position_m;
  view.model_road.speed_mps = view.main_road.speed_mps.cwiseMin(max_speed_mps);
  view.ramp_vehicles.clear();
  for (const RoadSlot& s : view.ramp) {
    if (!s.vehicle->controlled) continue;  // SUMO drives it: nothing to schedule.
    view.ramp_vehicles.push_back(
        {s.vehicle->ordinal, s.position_m, s.speed_mps, &s.vehicle->schedule});
  }
}

void AppendTrajectoryRows(const StepView& view, std::vector<TrajectoryRow>& rows) {
  const auto row = [&](const RoadSlot& s, Road road, double mu) {
    const sumo::VehicleState& r = *s.reading;
    return TrajectoryRow{view.time_s,  *s.id,
                         road,         s.position_m,
                         s.speed_mps,  s.vehicle->commanded_accel_mps2,
                         mu,           r.road_id,
                         r.lane_index, r.lane_position_m,
                         r.x_m,        r.y_m};
  };
  for (const RoadSlot& s : view.main) {
    rows.push_back(row(s, Road::kMain, s.vehicle->controlled ? s.vehicle->mu : kNone));
  }
  for (const RoadSlot& s : view.ramp) rows.push_back(row(s, Road::kRamp, kNone));
}

}  // namespace mergemu::runtime
