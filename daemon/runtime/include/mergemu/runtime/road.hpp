// Where each vehicle is: on the main road, on the ramp, or elsewhere, and its distance along its
// road from the merge point (through every edge and junction internal lane; negative before the
// point). Pure: built from the route segments the Simulation describes.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mergemu/runtime/params.hpp"
#include "mergemu/sumo/road_path.hpp"

namespace mergemu::runtime {

enum class Road { kMain, kRamp, kOther };

[[nodiscard]] const char* ToString(Road road);

struct Place {
  Road road{Road::kOther};
  double position_m{0.0};  // From the merge point along `road`; meaningless for kOther.
};

// Within this much, the two roads turn equally at the merge junction (degrees).
inline constexpr double kTurnToleranceDeg = 1.0;

// The heading change from the end of the last normal edge before `merge_edge` on `segments` to
// the start of `merge_edge`, |wrap(start - end)| in [0, 180] degrees; 0 when there is none.
[[nodiscard]] double TurnIntoMergeEdge(const std::vector<sumo::PathSegment>& segments,
                                       const std::string& merge_edge);

// The scenario checks of what the loop can control (docs/scenarios.md), on the segments
// DescribeRoute gave (which also proved that each chain's edges connect in order): every main
// and ramp edge has one lane (the controller orders one lane of vehicles; a vehicle beside
// another would be its neighbour at zero gap), and the main road is the one that goes straight
// through the merge junction, the ramp the one that turns into it:
//   turn(main) <= turn(ramp) + kTurnToleranceDeg.
// Empty when the roads pass, else one line naming the JSON path, the edge and what is wrong.
[[nodiscard]] std::string CheckRoads(const RoadLayout& layout,
                                     const std::vector<sumo::PathSegment>& main_segments,
                                     const std::vector<sumo::PathSegment>& ramp_segments);

class RoadMap {
 public:
  // main_segments describe layout.main_edges; ramp_segments describe layout.ramp_edges followed
  // by the main edges from merge_edge on. nullopt (and *message) when a chain is unusable or
  // fails CheckRoads.
  [[nodiscard]] static std::optional<RoadMap> Make(const RoadLayout& layout,
                                                   std::vector<sumo::PathSegment> main_segments,
                                                   std::vector<sumo::PathSegment> ramp_segments,
                                                   std::string* message);

  // The main road wins for the shared edges from merge_edge on: a ramp vehicle that has passed
  // the merge point is a main-road vehicle.
  [[nodiscard]] Place Locate(std::string_view edge_id, double lane_position_m) const;

  // The ramp's edges followed by the main road's from merge_edge on (what DescribeRoute needs).
  [[nodiscard]] static std::vector<std::string> RampChain(const RoadLayout& layout);

  [[nodiscard]] double main_merge_point_m() const { return main_merge_m_; }
  [[nodiscard]] double ramp_merge_point_m() const { return ramp_merge_m_; }
  [[nodiscard]] const sumo::RoadPath& main() const { return main_; }
  [[nodiscard]] const sumo::RoadPath& ramp() const { return ramp_; }
  [[nodiscard]] double main_turn_deg() const { return main_turn_deg_; }
  [[nodiscard]] double ramp_turn_deg() const { return ramp_turn_deg_; }

 private:
  sumo::RoadPath main_;
  sumo::RoadPath ramp_;
  double main_merge_m_{0.0};
  double ramp_merge_m_{0.0};
  double main_turn_deg_{0.0};
  double ramp_turn_deg_{0.0};
};

}  // namespace mergemu::runtime
