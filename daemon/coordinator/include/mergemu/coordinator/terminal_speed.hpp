// The terminal speed v(t_f) of a ramp vehicle at the merge point, by the configured policy:
// the seed's uniform draw on [uniform_min_mps, v_max) (Section 5: [23 m/s, v_max]) from stream
// `vehicle_index` of the policy's seed (model::StreamFor, so the draw of a vehicle does not
// depend on the order of the others), a fixed value, or the main road's desired speed v*.
#pragma once

#include <cstdint>
#include <vector>

#include "mergemu/coordinator/params.hpp"

namespace mergemu::coordinator {

[[nodiscard]] double ChooseTerminalSpeed(const TerminalSpeedPolicy& policy, double max_speed_mps,
                                         double desired_speed_mps, std::uint64_t vehicle_index);

// The terminal speeds a merge plan tries in turn: the drawn one first, then, when step_mps > 0,
// the grid v_max, v_max - step, ... down to lowest_mps (inclusive to 1e-9 m/s), ordered by
// distance to the drawn speed (nearest first). step_mps = 0 gives the drawn speed alone.
[[nodiscard]] std::vector<double> TerminalSpeedCandidates(double drawn_mps, double step_mps,
                                                          double lowest_mps, double max_speed_mps);

}  // namespace mergemu::coordinator
