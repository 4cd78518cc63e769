// The main-road vehicles that get a new gain when a merge completes (seed Remark 3: the
// coordinator reaches only its control zone).
#pragma once

#include <span>
#include <vector>

#include "mergemu/coordinator/params.hpp"
#include "mergemu/model/closed_loop.hpp"

namespace mergemu::coordinator {

struct ZoneSelection {
  std::vector<int> indices;   // Into the road's platoon, increasing (leader first).
  model::PlatoonState state;  // Those vehicles' positions and speeds, in the same order.
};

// `road` holds the main road, leader first, positions in m relative to the merge point. A vehicle
// is in the zone when -upstream_m <= x <= downstream_m; of those, the max_vehicles nearest to the
// merge point by |x| are kept (on a tie the downstream one wins). Nearest-n to a point of a line
// is a run of consecutive vehicles, so the selection is a contiguous sub-platoon: the
// controller's neighbour terms of the selected vehicles see the same leaders and followers as on
// the road, except at the selection's two ends. Empty when nobody is in the zone.
[[nodiscard]] ZoneSelection SelectZone(const model::PlatoonState& road, const ZoneParams& zone);

// A planned ramp vehicle that has not merged yet, as a main-road vehicle (m from the merge point,
// negative before it; m/s): the loop places it at v_f (t_f - t) before the merge point at v_f,
// where its plan's merge puts it. With cooperation on, its virtual vehicle already sits in the
// main road's interaction terms (cooperation.hpp).
struct PlannedRampVehicle {
  double position_m{0.0};
  double speed_mps{0.0};
};

// How much more than L a planned vehicle's gap to each neighbour must be for it to count as in
// line (m): a smaller one is still beside the gap being opened for it.
inline constexpr double kInLineSpacingMargin_m = 5.0;

// The zone the gain policies see with cooperation on (docs/coordinator.md, "What the gain
// policies see"): SelectZone over the road with each planned ramp vehicle placed in it by
// position, as the vehicle it will be once merged. One whose gap to a neighbour would be below
// L + kInLineSpacingMargin_m, or whose speed lies outside [0, v_max], is left out, so the zone
// stays in seed eq. (7)'s state space. indices[k] >= 0 is a road vehicle; -(j + 1) is planned[j].
[[nodiscard]] ZoneSelection SelectZoneWithPlanned(const model::PlatoonState& road,
                                                  std::span<const PlannedRampVehicle> planned,
                                                  const ZoneParams& zone,
                                                  const model::ControllerParams& controller);

}  // namespace mergemu::coordinator
