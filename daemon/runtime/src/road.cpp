#include "mergemu/runtime/road.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mergemu::runtime {

const char* ToString(Road road) {
  switch (road) {
    case Road::kMain:
      return "main";
    case Road::kRamp:
      return "ramp";
    case Road::kOther:
      return "other";
  }
  return "other";
}

double TurnIntoMergeEdge(const std::vector<sumo::PathSegment>& segments,
                         const std::string& merge_edge) {
  const sumo::PathSegment* before = nullptr;
  for (const sumo::PathSegment& s : segments) {
    if (s.edge_id == merge_edge) {
      if (before == nullptr) return 0.0;
      const double turn = std::remainder(s.start_heading_deg - before->end_heading_deg, 360.0);
      return std::abs(turn);
    }
    if (!s.internal) before = &s;
  }
  return 0.0;
}

namespace {

std::string Degrees(double v) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(1);
  out << v;
  return out.str();
}

// The first edge of `edges` whose segment has more than one lane, as a one-line error.
std::string CheckLanes(const std::vector<std::string>& edges, const char* key,
                       const std::vector<sumo::PathSegment>& segments) {
  for (std::size_t k = 0; k < edges.size(); ++k) {
    for (const sumo::PathSegment& s : segments) {
      if (s.internal || s.edge_id != edges[k] || s.lanes == 1) continue;
      return std::string("scenario.road.") + key + "[" + std::to_string(k) + "] = \"" + edges[k] +
             "\": " + std::to_string(s.lanes) +
             " lanes; expected 1 (the loop drives one lane per road: a vehicle beside another "
             "would be its neighbour at zero gap)";
    }
  }
  return "";
}

}  // namespace

std::string CheckRoads(const RoadLayout& layout,
                       const std::vector<sumo::PathSegment>& main_segments,
                       const std::vector<sumo::PathSegment>& ramp_segments) {
  if (std::string e = CheckLanes(layout.main_edges, "main_edges", main_segments); !e.empty()) {
    return e;
  }
  if (std::string e = CheckLanes(layout.ramp_edges, "ramp_edges", ramp_segments); !e.empty()) {
    return e;
  }
  const double main_turn = TurnIntoMergeEdge(main_segments, layout.merge_edge);
  const double ramp_turn = TurnIntoMergeEdge(ramp_segments, layout.merge_edge);
  if (main_turn > ramp_turn + kTurnToleranceDeg) {
    const auto merge =
        std::find(layout.main_edges.begin(), layout.main_edges.end(), layout.merge_edge);
    const std::string before = merge != layout.main_edges.begin() ? *(merge - 1) : "";
    return "scenario.road.main_edges: \"" + before + "\" turns " + Degrees(main_turn) +
           " deg into merge_edge \"" + layout.merge_edge + "\", more than the ramp's \"" +
           layout.ramp_edges.back() + "\" (" + Degrees(ramp_turn) +
           " deg); expected the main road to go straight through the merge junction and the "
           "ramp to join it (are main_edges and ramp_edges swapped?)";
  }
  return "";
}

std::vector<std::string> RoadMap::RampChain(const RoadLayout& layout) {
  std::vector<std::string> chain = layout.ramp_edges;
  const auto merge =
      std::find(layout.main_edges.begin(), layout.main_edges.end(), layout.merge_edge);
  chain.insert(chain.end(), merge, layout.main_edges.end());
  return chain;
}

std::optional<RoadMap> RoadMap::Make(const RoadLayout& layout,
                                     std::vector<sumo::PathSegment> main_segments,
                                     std::vector<sumo::PathSegment> ramp_segments,
                                     std::string* message) {
  if (std::string refused = CheckRoads(layout, main_segments, ramp_segments); !refused.empty()) {
    if (message) *message = refused;
    return std::nullopt;
  }
  const double main_turn = TurnIntoMergeEdge(main_segments, layout.merge_edge);
  const double ramp_turn = TurnIntoMergeEdge(ramp_segments, layout.merge_edge);
  std::string inner;
  auto main = sumo::RoadPath::Make(std::move(main_segments), &inner);
  if (!main) {
    if (message) *message = "scenario.road.main_edges: " + inner;
    return std::nullopt;
  }
  auto ramp = sumo::RoadPath::Make(std::move(ramp_segments), &inner);
  if (!ramp) {
    if (message) *message = "scenario.road.ramp_edges: " + inner;
    return std::nullopt;
  }
  const auto main_merge = main->EdgeStart(layout.merge_edge);
  const auto ramp_merge = ramp->EdgeStart(layout.merge_edge);
  if (!main_merge || !ramp_merge) {
    if (message) {
      *message = "scenario.road.merge_edge = \"" + layout.merge_edge +
                 "\": expected an edge downstream of both the main road and the ramp";
    }
    return std::nullopt;
  }
  RoadMap map;
  map.main_ = std::move(*main);
  map.ramp_ = std::move(*ramp);
  map.main_merge_m_ = *main_merge;
  map.ramp_merge_m_ = *ramp_merge;
  map.main_turn_deg_ = main_turn;
  map.ramp_turn_deg_ = ramp_turn;
  return map;
}

Place RoadMap::Locate(std::string_view edge_id, double lane_position_m) const {
  if (const auto x = main_.PositionFrom(edge_id, lane_position_m, main_merge_m_)) {
    return {Road::kMain, *x};
  }
  if (const auto x = ramp_.PositionFrom(edge_id, lane_position_m, ramp_merge_m_)) {
    return {Road::kRamp, *x};
  }
  return {Road::kOther, 0.0};
}

}  // namespace mergemu::runtime
