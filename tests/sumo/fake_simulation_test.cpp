#include "mergemu/sumo/fake_simulation.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace mergemu::sumo {
namespace {

constexpr double kDt = 0.1;
constexpr double kTolerance = 1e-9;

// Main road "up" (600 m) -> internal ":m_1" (15 m) -> "down" (1000 m); ramp "ramp" (250 m)
// -> ":m_0" (15 m) -> "down".
FakeNetwork Merge() {
  FakeNetwork network;
  network.edges = {{"up", 600.0, false}, {"ramp", 250.0, false}, {"down", 1000.0, false}};
  network.vias = {{"up", "down", {":m_1", 15.0, true}}, {"ramp", "down", {":m_0", 15.0, true}}};
  return network;
}

FakeVehicleSpec Car(const std::string& id, double depart_s, double speed, double pos = 0.0) {
  FakeVehicleSpec spec;
  spec.id = id;
  spec.route_id = "main";
  spec.edges = {"up", "down"};
  spec.depart_time_s = depart_s;
  spec.depart_position_m = pos;
  spec.depart_speed_mps = speed;
  return spec;
}

const VehicleState* Find(const StepData& step, const std::string& id) {
  for (const VehicleState& v : step.vehicles) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

TEST(FakeSimulation, RejectsBadVehicles) {
  FakeSimulation sim(Merge(), kDt);
  FakeVehicleSpec spec = Car("a", 0.0, 10.0);
  spec.edges = {"up", "nowhere"};
  EXPECT_EQ(sim.AddVehicle(spec).code, StatusCode::kInvalidArgument);
  spec = Car("a", 0.0, -1.0);
  EXPECT_EQ(sim.AddVehicle(spec).code, StatusCode::kInvalidArgument);
  spec = Car("a", 0.0, 10.0, 700.0);  // Beyond the first edge.
  EXPECT_EQ(sim.AddVehicle(spec).code, StatusCode::kInvalidArgument);
  ASSERT_TRUE(sim.AddVehicle(Car("a", 0.0, 10.0)).Ok());
  EXPECT_EQ(sim.AddVehicle(Car("a", 1.0, 10.0)).code, StatusCode::kInvalidArgument);
}

TEST(FakeSimulation, RejectsNonFiniteOrNegativeSpeedsWithoutSending) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 10.0)).Ok());
  ASSERT_TRUE(sim.Step().Ok());
  EXPECT_EQ(sim.SetSpeed("a", std::numeric_limits<double>::quiet_NaN()),
            CommandStatus::kInvalidArgument);
  EXPECT_EQ(sim.SetSpeed("a", -0.5), CommandStatus::kInvalidArgument);
  EXPECT_TRUE(sim.commands().empty());
}

TEST(FakeSimulation, DescribeRouteIncludesInternalLanes) {
  FakeSimulation sim(Merge(), kDt);
  std::vector<PathSegment> segments;
  ASSERT_TRUE(sim.DescribeRoute({"ramp", "down"}, &segments).Ok());
  ASSERT_EQ(segments.size(), 3u);
  EXPECT_EQ(segments[1].edge_id, ":m_0");
  EXPECT_TRUE(segments[1].internal);
  EXPECT_EQ(sim.DescribeRoute({"ramp", "nowhere"}, &segments).code, StatusCode::kInvalidArgument);
}

TEST(FakeSimulation, RealisesCommandedAccelerationExactlyWithBallisticPositions) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 20.0)).Ok());
  ASSERT_TRUE(sim.Step().Ok());
  ASSERT_EQ(sim.Current().departed, std::vector<std::string>{"a"});
  EXPECT_EQ(sim.SetSpeedMode("a", kSpeedModeAllChecksOff), CommandStatus::kOk);
  EXPECT_EQ(sim.SpeedModeOf("a"), kSpeedModeAllChecksOff);
  for (int k = 0; k < 50; ++k) {
    const VehicleState before = *Find(sim.Current(), "a");
    const double a = 2.0 * std::sin(0.7 * k);
    ASSERT_EQ(sim.SetSpeed("a", SpeedForAcceleration(before.speed_mps, a, kDt)),
              CommandStatus::kOk);
    ASSERT_TRUE(sim.Step().Ok());
    const VehicleState after = *Find(sim.Current(), "a");
    EXPECT_NEAR(after.accel_mps2, a, kTolerance);
    EXPECT_NEAR(after.lane_position_m - before.lane_position_m,
                0.5 * (before.speed_mps + after.speed_mps) * kDt, kTolerance);
  }
}

TEST(FakeSimulation, HoldsACommandedSpeedUntilReleased) {
  FakeSimulation sim(Merge(), kDt);
  FakeVehicleSpec spec = Car("a", kDt, 20.0);
  spec.free_accel_mps2 = 1.0;
  ASSERT_TRUE(sim.AddVehicle(spec).Ok());
  ASSERT_TRUE(sim.Step().Ok());
  ASSERT_EQ(sim.SetSpeed("a", 25.0), CommandStatus::kOk);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(sim.Step().Ok());
  EXPECT_NEAR(Find(sim.Current(), "a")->speed_mps, 25.0, kTolerance);
  ASSERT_EQ(sim.ReleaseSpeed("a"), CommandStatus::kOk);
  ASSERT_TRUE(sim.Step().Ok());
  EXPECT_NEAR(Find(sim.Current(), "a")->accel_mps2, 1.0, kTolerance);
}

TEST(FakeSimulation, CrossesEdgesThroughInternalLanesAndArrives) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 30.0, 590.0)).Ok());
  std::vector<PathSegment> segments;
  ASSERT_TRUE(sim.DescribeRoute({"up", "down"}, &segments).Ok());
  std::string message;
  const auto path = RoadPath::Make(segments, &message);
  ASSERT_TRUE(path) << message;
  ASSERT_TRUE(sim.Step().Ok());
  double last = *path->PositionAlong("up", 590.0);
  std::vector<std::string> roads;
  bool arrived = false;
  for (int k = 0; k < 400 && !arrived; ++k) {
    ASSERT_TRUE(sim.Step().Ok());
    for (const std::string& id : sim.Current().arrived) arrived = arrived || id == "a";
    if (arrived) break;
    const VehicleState* v = Find(sim.Current(), "a");
    ASSERT_NE(v, nullptr);
    const double x = *path->PositionAlong(v->road_id, v->lane_position_m);
    EXPECT_NEAR(x - last, 30.0 * kDt, kTolerance) << v->road_id;
    last = x;
    if (roads.empty() || roads.back() != v->road_id) roads.push_back(v->road_id);
  }
  EXPECT_TRUE(arrived);
  EXPECT_EQ(roads, (std::vector<std::string>{"up", ":m_1", "down"}));
  EXPECT_TRUE(sim.Current().vehicles.empty());
  EXPECT_EQ(sim.Current().expected_vehicles, 0);
}

TEST(FakeSimulation, ReportsAVanishedVehicleAndSkipsCommandsToIt) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 20.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Car("b", kDt, 20.0, 100.0)).Ok());
  sim.ScheduleVanish("a", 1.0);
  bool seen = false;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(sim.Step().Ok());
    for (const std::string& id : sim.Current().vanished) seen = seen || id == "a";
    if (seen) break;
  }
  ASSERT_TRUE(seen);
  EXPECT_NEAR(sim.Current().time_s, 1.0, kTolerance);
  EXPECT_EQ(Find(sim.Current(), "a"), nullptr);
  EXPECT_NE(Find(sim.Current(), "b"), nullptr);
  EXPECT_TRUE(sim.Current().arrived.empty());
  EXPECT_EQ(sim.SetSpeed("a", 20.0), CommandStatus::kVanished);
  EXPECT_EQ(sim.SetSpeed("b", 20.0), CommandStatus::kOk);
  EXPECT_EQ(sim.counters().vanished_commands, 1);
  EXPECT_EQ(sim.counters().vanished_vehicles, 1);
}

TEST(FakeSimulation, RemoveTakesTheVehicleOutAtOnce) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 20.0)).Ok());
  ASSERT_TRUE(sim.Step().Ok());
  EXPECT_EQ(sim.Remove("a"), CommandStatus::kOk);
  EXPECT_EQ(sim.SetSpeed("a", 3.0), CommandStatus::kVanished);
  ASSERT_TRUE(sim.Step().Ok());
  EXPECT_EQ(sim.Current().vanished, std::vector<std::string>{"a"});
  EXPECT_TRUE(sim.Current().vehicles.empty());
}

TEST(FakeSimulation, ReportsTeleportsWithTheVehicleOffTheRoad) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 20.0)).Ok());
  sim.ScheduleTeleport("a", 0.5, 1.0);
  bool started = false;
  bool ended = false;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(sim.Step().Ok());
    const VehicleState* v = Find(sim.Current(), "a");
    ASSERT_NE(v, nullptr);
    if (!sim.Current().teleport_started.empty()) started = true;
    if (!sim.Current().teleport_ended.empty()) ended = true;
    if (started && !ended) {
      EXPECT_FALSE(v->on_road);
      EXPECT_TRUE(v->road_id.empty());
    }
  }
  EXPECT_TRUE(started);
  EXPECT_TRUE(ended);
  EXPECT_TRUE(Find(sim.Current(), "a")->on_road);
}

TEST(FakeSimulation, ALostConnectionStopsInOrder) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 20.0)).Ok());
  sim.ScheduleConnectionLoss(0.5);
  Status status;
  int steps = 0;
  while ((status = sim.Step()).Ok()) ++steps;
  EXPECT_EQ(status.code, StatusCode::kConnectionLost);
  EXPECT_EQ(steps, 4);
  // The last good step stays readable; later calls say the simulation is not running.
  EXPECT_NEAR(sim.Current().time_s, 0.4, kTolerance);
  EXPECT_EQ(sim.SetSpeed("a", 20.0), CommandStatus::kNotRunning);
  EXPECT_EQ(sim.Step().code, StatusCode::kConnectionLost);
  sim.Close();
  EXPECT_EQ(sim.Step().code, StatusCode::kClosed);
}

TEST(FakeSimulation, EndsAtItsEndTime) {
  FakeSimulation sim(Merge(), kDt);
  sim.SetEndTime(1.0);
  int steps = 0;
  Status status;
  while ((status = sim.Step()).Ok()) ++steps;
  EXPECT_EQ(status.code, StatusCode::kSimulationEnded);
  EXPECT_EQ(steps, 10);
}

TEST(FakeSimulation, ListsVehiclesInDepartureOrder) {
  FakeSimulation sim(Merge(), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("late", 0.5, 20.0)).Ok());
  FakeVehicleSpec early = Car("early", kDt, 20.0);
  early.edges = {"ramp", "down"};
  ASSERT_TRUE(sim.AddVehicle(early).Ok());
  for (int k = 0; k < 6; ++k) ASSERT_TRUE(sim.Step().Ok());
  ASSERT_EQ(sim.Current().vehicles.size(), 2u);
  EXPECT_EQ(sim.Current().vehicles[0].id, "early");
  EXPECT_EQ(sim.Current().vehicles[0].road_id, "ramp");
  EXPECT_EQ(sim.Current().vehicles[1].id, "late");
}

// Every lane is lane 0; x, y lie on the straight lane from the edge's origin along its start
// heading: "up" runs north from (10, -600), so a car 50 m along it is at (10, -550).
TEST(FakeSimulation, PlacesVehiclesInNetworkCoordinates) {
  FakeNetwork network = Merge();
  network.edges[0].start_heading_deg = 90.0;
  network.origins_m["up"] = {10.0, -600.0};
  FakeSimulation sim(std::move(network), kDt);
  ASSERT_TRUE(sim.AddVehicle(Car("a", kDt, 0.0, 50.0)).Ok());
  ASSERT_TRUE(sim.Step().Ok());
  const VehicleState* v = Find(sim.Current(), "a");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->lane_index, 0);
  EXPECT_NEAR(v->x_m, 10.0, kTolerance);
  EXPECT_NEAR(v->y_m, -550.0, kTolerance);
  // An edge without an origin starts at (0, 0), heading 0: x is the lane position.
  FakeSimulation plain(Merge(), kDt);
  FakeVehicleSpec ramp = Car("r", kDt, 0.0, 30.0);
  ramp.edges = {"ramp", "down"};
  ASSERT_TRUE(plain.AddVehicle(ramp).Ok());
  ASSERT_TRUE(plain.Step().Ok());
  const VehicleState* r = Find(plain.Current(), "r");
  ASSERT_NE(r, nullptr);
  EXPECT_NEAR(r->x_m, 30.0, kTolerance);
  EXPECT_NEAR(r->y_m, 0.0, kTolerance);
}

}  // namespace
}  // namespace mergemu::sumo
