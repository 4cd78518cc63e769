#include "mergemu/runtime/step_view.hpp"

#include <algorithm>

namespace mergemu::runtime {

void CompleteView(StepView& view) {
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
  for (Eigen::Index i = 0; i < n; ++i) {
    const RoadSlot& s = view.main[static_cast<std::size_t>(i)];
    view.main_road.position_m(i) = s.position_m;
    view.main_road.speed_mps(i) = s.speed_mps;
    view.main_keys.push_back(s.vehicle->ordinal);
  }
  view.ramp_vehicles.clear();
  for (const RoadSlot& s : view.ramp) {
    if (!s.vehicle->controlled) continue;  // SUMO drives it: nothing to schedule.
    view.ramp_vehicles.push_back(
        {s.vehicle->ordinal, s.position_m, s.speed_mps, &s.vehicle->schedule});
  }
}

}  // namespace mergemu::runtime
