#include "mergemu/runtime/describe_roads.hpp"

namespace mergemu::runtime {

sumo::Status DescribeRoads(sumo::Simulation& simulation, const RoadLayout& layout,
                           DescribedRoads* out) {
  *out = {};
  sumo::Status s = simulation.DescribeRoute(layout.main_edges, &out->main);
  if (!s.Ok()) return {s.code, "scenario.road.main_edges: " + s.message};
  s = simulation.DescribeRoute(RoadMap::RampChain(layout), &out->ramp);
  if (!s.Ok()) {
    return {s.code, "scenario.road.ramp_edges (then main_edges from merge_edge on): " + s.message};
  }
  std::string message;
  out->map = RoadMap::Make(layout, out->main, out->ramp, &message);
  if (!out->map) return {sumo::StatusCode::kInvalidArgument, message};
  return {};
}

}  // namespace mergemu::runtime
