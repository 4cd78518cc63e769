#include "mergemu/runtime/road.hpp"

#include <gtest/gtest.h>

#include "mergemu/runtime/control_loop.hpp"

namespace mergemu::runtime {
namespace {

constexpr double kExact = 1e-12;

std::vector<sumo::PathSegment> Segments(
    std::initializer_list<std::pair<const char*, double>> edges) {
  std::vector<sumo::PathSegment> out;
  for (const auto& [id, length] : edges) {
    out.push_back({id, length, id[0] == ':'});
  }
  return out;
}

TEST(RoadLayout, RejectsMergeEdgeOffTheMainRoadOrFirst) {
  RoadLayout layout;
  layout.merge_edge = "ramp";
  std::string message;
  ASSERT_TRUE(layout.Validate().has_value());
  message = layout.Validate()->Message();
  EXPECT_NE(message.find("merge_edge"), std::string::npos);
  layout.merge_edge = "main_up";
  ASSERT_TRUE(layout.Validate().has_value());
  message = layout.Validate()->Message();
  layout = {};
  layout.ramp_edges = {"main_down"};
  ASSERT_TRUE(layout.Validate().has_value());
  message = layout.Validate()->Message();
  EXPECT_FALSE(RoadLayout{}.Validate().has_value()) << RoadLayout{}.Validate()->Message();
}

TEST(RoadMap, RejectsAMergeEdgeMissingFromARoad) {
  std::string message;
  const auto map = RoadMap::Make(RoadLayout{}, Segments({{"main_up", 600}, {"main_down", 1000}}),
                                 Segments({{"ramp", 250}}), &message);
  EXPECT_FALSE(map);
  EXPECT_NE(message.find("main_down"), std::string::npos);
}

TEST(RoadMap, MeasuresAlongEachRoadFromTheMergePoint) {
  std::string message;
  const RoadLayout layout;
  EXPECT_EQ(RoadMap::RampChain(layout), (std::vector<std::string>{"ramp", "main_down"}));
  const auto map =
      RoadMap::Make(layout, Segments({{"main_up", 600}, {":merge_0", 7.5}, {"main_down", 1000}}),
                    Segments({{"ramp", 250}, {":merge_1", 9.0}, {"main_down", 1000}}), &message);
  ASSERT_TRUE(map) << message;
  const Place on_main = map->Locate("main_up", 100.0);
  EXPECT_EQ(on_main.road, Road::kMain);
  EXPECT_NEAR(on_main.position_m, 100.0 - 607.5, kExact);
  // The junction's internal lane counts: continuous through it.
  EXPECT_NEAR(map->Locate(":merge_0", 7.5).position_m, 0.0, kExact);
  const Place on_ramp = map->Locate("ramp", 50.0);
  EXPECT_EQ(on_ramp.road, Road::kRamp);
  EXPECT_NEAR(on_ramp.position_m, 50.0 - 259.0, kExact);
  EXPECT_EQ(map->Locate(":merge_1", 1.0).road, Road::kRamp);
  // Past the merge point a ramp vehicle is on the main road.
  const Place merged = map->Locate("main_down", 3.0);
  EXPECT_EQ(merged.road, Road::kMain);
  EXPECT_NEAR(merged.position_m, 3.0, kExact);
  EXPECT_EQ(map->Locate("elsewhere", 3.0).road, Road::kOther);
}

TEST(CheckCommand, ReplacesNonFiniteForceByTheFallback) {
  const CheckedCommand c = CheckCommand(20.0, std::nan(""), 0.1, 35.0, -9.0);
  EXPECT_TRUE(c.fallback);
  EXPECT_NEAR(c.speed_mps, 20.0 - 0.9, kExact);
  EXPECT_NEAR(c.accel_mps2, -9.0, 1e-9);
}

TEST(CheckCommand, KeepsSpeedsInsideZeroToVmax) {
  const CheckedCommand low = CheckCommand(0.2, -4.0, 0.1, 35.0, -9.0);
  EXPECT_TRUE(low.clamped);
  EXPECT_EQ(low.speed_mps, 0.0);
  EXPECT_NEAR(low.accel_mps2, -2.0, 1e-9);  // What the clamped speed realises.
  const CheckedCommand high = CheckCommand(34.9, 3.0, 0.1, 35.0, -9.0);
  EXPECT_TRUE(high.clamped);
  EXPECT_EQ(high.speed_mps, 35.0);
  const CheckedCommand plain = CheckCommand(30.0, 1.5, 0.1, 35.0, -9.0);
  EXPECT_FALSE(plain.clamped || plain.fallback);
  EXPECT_NEAR(plain.speed_mps, 30.15, kExact);
  EXPECT_NEAR(plain.accel_mps2, 1.5, 1e-9);
}

// The Bronx geometry: the main road runs north (90 deg) through the merge junction, the ramp
// arrives heading 105 deg (it joins at 15 deg from the east).
sumo::PathSegment Edge(const char* id, double length_m, double start_deg, double end_deg,
                       int lanes = 1) {
  sumo::PathSegment s{id, length_m, false};
  s.lanes = lanes;
  s.start_heading_deg = start_deg;
  s.end_heading_deg = end_deg;
  return s;
}

constexpr double kHeadingExact = 1e-9;  // deg

TEST(CheckRoads, RefusesAMainEdgeWithTwoLanesNamingIt) {
  const RoadLayout layout;
  const std::string e =
      CheckRoads(layout, {Edge("main_up", 600, 90, 90, 2), Edge("main_down", 1000, 90, 90)},
                 {Edge("ramp", 250, 105, 105), Edge("main_down", 1000, 90, 90)});
  EXPECT_NE(e.find("scenario.road.main_edges[0] = \"main_up\": 2 lanes; expected 1"),
            std::string::npos)
      << e;
  std::string message;
  EXPECT_FALSE(
      RoadMap::Make(layout, {Edge("main_up", 600, 90, 90, 2), Edge("main_down", 1000, 90, 90)},
                    {Edge("ramp", 250, 105, 105), Edge("main_down", 1000, 90, 90)}, &message));
  EXPECT_EQ(message, e);
}

TEST(CheckRoads, RefusesARampWithTwoLanesAndAMergeEdgeWithTwo) {
  const RoadLayout layout;
  std::string e =
      CheckRoads(layout, {Edge("main_up", 600, 90, 90), Edge("main_down", 1000, 90, 90)},
                 {Edge("ramp", 250, 105, 105, 3), Edge("main_down", 1000, 90, 90)});
  EXPECT_NE(e.find("scenario.road.ramp_edges[0] = \"ramp\": 3 lanes"), std::string::npos) << e;
  e = CheckRoads(layout, {Edge("main_up", 600, 90, 90), Edge("main_down", 1000, 90, 90, 2)},
                 {Edge("ramp", 250, 105, 105), Edge("main_down", 1000, 90, 90, 2)});
  EXPECT_NE(e.find("scenario.road.main_edges[1] = \"main_down\": 2 lanes"), std::string::npos) << e;
}

TEST(CheckRoads, RefusesTheRampListedAsTheMainRoad) {
  RoadLayout swapped;
  swapped.main_edges = {"ramp", "main_down"};
  swapped.ramp_edges = {"main_up"};
  const std::string e =
      CheckRoads(swapped, {Edge("ramp", 250, 105, 105), Edge("main_down", 1000, 90, 90)},
                 {Edge("main_up", 600, 90, 90), Edge("main_down", 1000, 90, 90)});
  EXPECT_NE(e.find("scenario.road.main_edges: \"ramp\" turns 15.0 deg into merge_edge "
                   "\"main_down\", more than the ramp's \"main_up\" (0.0 deg)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("swapped"), std::string::npos);
}

TEST(CheckRoads, AcceptsTheBronxGeometryAndMeasuresTheTurns) {
  std::string message;
  const auto map =
      RoadMap::Make(RoadLayout{}, {Edge("main_up", 600, 90, 90), Edge("main_down", 1000, 90, 90)},
                    {Edge("ramp", 250, 105, 105), Edge("main_down", 1000, 90, 90)}, &message);
  ASSERT_TRUE(map) << message;
  EXPECT_NEAR(map->main_turn_deg(), 0.0, kHeadingExact);
  EXPECT_NEAR(map->ramp_turn_deg(), 15.0, kHeadingExact);
  // Equal turns (a symmetric Y) are accepted: within kTurnToleranceDeg either road may be main.
  EXPECT_EQ(
      CheckRoads(RoadLayout{}, {Edge("main_up", 600, 80, 80), Edge("main_down", 1000, 90, 90)},
                 {Edge("ramp", 250, 100.5, 100.5), Edge("main_down", 1000, 90, 90)}),
      "");
}

TEST(TurnIntoMergeEdge, WrapsAroundTheCircleAndSkipsInternalLanes) {
  // Heading 175 deg into -175 deg is a 10 deg turn, not 350.
  sumo::PathSegment internal = Edge(":merge_0", 5, 0, 0);
  internal.internal = true;
  EXPECT_NEAR(TurnIntoMergeEdge({Edge("a", 10, 0, 175), internal, Edge("b", 10, -175, 0)}, "b"),
              10.0, kHeadingExact);
  EXPECT_NEAR(TurnIntoMergeEdge({Edge("a", 10, 0, -30), Edge("b", 10, 30, 0)}, "b"), 60.0,
              kHeadingExact);
  // No edge before it: nothing turns.
  EXPECT_EQ(TurnIntoMergeEdge({Edge("b", 10, 30, 0)}, "b"), 0.0);
}

}  // namespace
}  // namespace mergemu::runtime
