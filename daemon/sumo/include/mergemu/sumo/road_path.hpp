// Distance along a road through every edge and junction internal lane, not straight-line
// distance. A road is a chain of segments (edges and the internal lanes SUMO puts between them);
// a vehicle on segment k at lane position p is at
//
//   x = sum_{j < k} length_j + p   metres from the start of the road,
//
// and at x - x_m from a point at x_m (for example the merge point, the start of the edge after
// the merge junction): negative before the point, positive after it.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace mergemu::sumo {

struct PathSegment {
  std::string edge_id;  // Normal edge, or ":<node>_<k>" for a junction's internal edge.
  double length_m{0.0};
  bool internal{false};
  // What the scenario checks need (runtime/road.hpp): the edge's number of lanes (an internal
  // segment is one lane) and the heading of its first lane where it starts and where it ends,
  // in degrees counter-clockwise from the x axis (atan2(dy, dx) of the lane shape's first and
  // last pieces).
  int lanes{1};
  double start_heading_deg{0.0};
  double end_heading_deg{0.0};
};

class RoadPath {
 public:
  RoadPath() = default;

  // Fails (nullopt, *message set) when a segment repeats, is unnamed, or has a non-finite or
  // negative length, or when there is no segment.
  [[nodiscard]] static std::optional<RoadPath> Make(std::vector<PathSegment> segments,
                                                    std::string* message);

  [[nodiscard]] bool Contains(std::string_view edge_id) const;
  // Metres from the start of the road to the start of the edge.
  [[nodiscard]] std::optional<double> EdgeStart(std::string_view edge_id) const;
  // Metres from the start of the road to a vehicle's front at `lane_position_m` on the edge.
  [[nodiscard]] std::optional<double> PositionAlong(std::string_view edge_id,
                                                    double lane_position_m) const;
  // PositionAlong minus `point_m`: negative before the point.
  [[nodiscard]] std::optional<double> PositionFrom(std::string_view edge_id, double lane_position_m,
                                                   double point_m) const;

  [[nodiscard]] double length_m() const { return length_m_; }
  [[nodiscard]] const std::vector<PathSegment>& segments() const { return segments_; }

 private:
  std::vector<PathSegment> segments_;
  std::unordered_map<std::string, double> start_m_;
  double length_m_{0.0};
};

}  // namespace mergemu::sumo
