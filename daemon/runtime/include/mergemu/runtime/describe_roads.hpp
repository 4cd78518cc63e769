// The two roads of a layout as the simulation describes them, checked (runtime/road.hpp's
// CheckRoads) and made into a RoadMap: what ControlLoop::Initialise and `mergemu check-scenario`
// both do before anything moves.
#pragma once

#include <optional>
#include <vector>

#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

struct DescribedRoads {
  std::vector<sumo::PathSegment> main;  // layout.main_edges, as DescribeRoute gave them.
  std::vector<sumo::PathSegment> ramp;  // RoadMap::RampChain(layout).
  std::optional<RoadMap> map;           // Set when the status is Ok.
};

// kInvalidArgument with one line naming the JSON path (scenario.road...) and the edge when an
// edge is unknown, two do not chain, an edge has more than one lane, the merge edge is not
// downstream of both roads, or the roles do not match the geometry. The segments found are kept
// in *out either way (for a report).
[[nodiscard]] sumo::Status DescribeRoads(sumo::Simulation& simulation, const RoadLayout& layout,
                                         DescribedRoads* out);

}  // namespace mergemu::runtime
