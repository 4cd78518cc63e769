#include "mergemu/coordinator/zone.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::coordinator {

ZoneSelection SelectZone(const model::PlatoonState& road, const ZoneParams& zone) {
  std::vector<int> inside;
  for (Eigen::Index i = 0; i < road.position_m.size(); ++i) {
    const double x = road.position_m(i);
    if (x >= -zone.upstream_m && x <= zone.downstream_m) inside.push_back(static_cast<int>(i));
  }
  // A stable sort by distance keeps the lower index (downstream, the road is leader first) on
  // ties.
  std::stable_sort(inside.begin(), inside.end(), [&](int a, int b) {
    return std::abs(road.position_m(a)) < std::abs(road.position_m(b));
  });
  if (inside.size() > static_cast<std::size_t>(zone.max_vehicles)) {
    inside.resize(static_cast<std::size_t>(zone.max_vehicles));
  }
  std::sort(inside.begin(), inside.end());
  ZoneSelection selection;
  selection.indices = inside;
  const auto n = static_cast<Eigen::Index>(inside.size());
  selection.state.position_m.resize(n);
  selection.state.speed_mps.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    selection.state.position_m(k) = road.position_m(inside[static_cast<std::size_t>(k)]);
    selection.state.speed_mps(k) = road.speed_mps(inside[static_cast<std::size_t>(k)]);
  }
  return selection;
}

namespace {

struct Member {
  double position_m;
  double speed_mps;
  int index;  // As ZoneSelection::indices.
};

// The road with each planned vehicle that fits in line inserted by position (leader first).
std::vector<Member> RoadWithPlanned(const model::PlatoonState& road,
                                    std::span<const PlannedRampVehicle> planned,
                                    const model::ControllerParams& controller) {
  std::vector<Member> line;
  for (Eigen::Index i = 0; i < road.position_m.size(); ++i) {
    line.push_back({road.position_m(i), road.speed_mps(i), static_cast<int>(i)});
  }
  const double in_line = controller.min_spacing_m + kInLineSpacingMargin_m;
  for (std::size_t j = 0; j < planned.size(); ++j) {
    const PlannedRampVehicle& p = planned[j];
    if (!(p.speed_mps >= 0.0 && p.speed_mps <= controller.max_speed_mps)) continue;
    if (!std::isfinite(p.position_m)) continue;
    // First member behind it; a tie puts the planned vehicle behind (it is the one merging).
    const auto at = std::find_if(line.begin(), line.end(),
                                 [&](const Member& m) { return m.position_m < p.position_m; });
    const bool clear_ahead = at == line.begin() || (at - 1)->position_m - p.position_m >= in_line;
    const bool clear_behind = at == line.end() || p.position_m - at->position_m >= in_line;
    if (!clear_ahead || !clear_behind) continue;
    line.insert(at, {p.position_m, p.speed_mps, -static_cast<int>(j) - 1});
  }
  return line;
}

}  // namespace

ZoneSelection SelectZoneWithPlanned(const model::PlatoonState& road,
                                    std::span<const PlannedRampVehicle> planned,
                                    const ZoneParams& zone,
                                    const model::ControllerParams& controller) {
  const std::vector<Member> line = RoadWithPlanned(road, planned, controller);
  model::PlatoonState merged;
  merged.position_m.resize(static_cast<Eigen::Index>(line.size()));
  merged.speed_mps.resize(static_cast<Eigen::Index>(line.size()));
  for (std::size_t k = 0; k < line.size(); ++k) {
    merged.position_m(static_cast<Eigen::Index>(k)) = line[k].position_m;
    merged.speed_mps(static_cast<Eigen::Index>(k)) = line[k].speed_mps;
  }
  ZoneSelection selection = SelectZone(merged, zone);
  for (int& i : selection.indices) i = line[static_cast<std::size_t>(i)].index;
  return selection;
}

}  // namespace mergemu::coordinator
