// Against a real SUMO 1.15, launched here (not mocked), through every backend. Every test is
// its own ctest entry and so its own process: libsumo holds one simulation per process.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "mergemu/sumo/road_path.hpp"
#include "mergemu/sumo/simulation.hpp"
#include "process.hpp"

namespace mergemu::sumo {
namespace {

constexpr double kDt = 0.1;
// setSpeed(v + a dt) under the ballistic update: SUMO stores speeds as doubles and derives the
// acceleration as (v' - v) / dt, so only rounding separates it from a.
constexpr double kAccelTolerance = 1e-6;     // m/s^2
constexpr double kPositionTolerance = 1e-6;  // m

std::string ScenarioConfig(const std::string& name) {
  return std::string(MERGEMU_SCENARIO_DIR) + "/" + name + "/" + name + ".sumocfg";
}

std::string TempPath(const std::string& stem) {
  return testing::TempDir() + "/mergemu_" + stem + "_" + std::to_string(::getpid()) + ".xml";
}

}  // namespace

// Readable ctest names and messages for the parameter and the status codes.
void PrintTo(Backend backend, std::ostream* out) { *out << ToString(backend); }
void PrintTo(StatusCode code, std::ostream* out) { *out << ToString(code); }
void PrintTo(CommandStatus status, std::ostream* out) { *out << ToString(status); }

namespace {

const VehicleState* Find(const StepData& step, const std::string& id) {
  for (const VehicleState& v : step.vehicles) {
    if (v.id == id) return &v;
  }
  return nullptr;
}

class SumoTest : public testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    ASSERT_FALSE(FindProgram("sumo").empty())
        << "`sumo` is not on PATH: install Debian's sumo package (setup.sh does) to run the "
           "SUMO integration tests";
  }

  std::unique_ptr<Simulation> Open(const std::string& scenario,
                                   const std::function<void(LaunchOptions&)>& adjust = {}) {
    LaunchOptions options;
    options.config_file = ScenarioConfig(scenario);
    options.step_length_s = kDt;
    options.seed = 42;
    // Speed mode 32 lets test vehicles overlap; SUMO's line per collision would flood the log.
    options.sumo_warnings = false;
    if (adjust) adjust(options);
    OpenResult opened = Launch(GetParam(), options);
    EXPECT_TRUE(opened.status.Ok())
        << ToString(opened.status.code) << ": " << opened.status.message;
    return std::move(opened.simulation);
  }

  // The main road and the ramp of a scenario as RoadPaths, and the merge point on each.
  struct Roads {
    RoadPath main;
    RoadPath ramp;
    double main_merge_m{0.0};
    double ramp_merge_m{0.0};
  };
  static Roads Describe(Simulation& sim, const std::vector<std::string>& main,
                        const std::vector<std::string>& ramp, const std::string& after_merge) {
    Roads roads;
    std::vector<PathSegment> segments;
    std::string message;
    Status status = sim.DescribeRoute(main, &segments);
    EXPECT_TRUE(status.Ok()) << status.message;
    roads.main = RoadPath::Make(segments, &message).value_or(RoadPath{});
    status = sim.DescribeRoute(ramp, &segments);
    EXPECT_TRUE(status.Ok()) << status.message;
    roads.ramp = RoadPath::Make(segments, &message).value_or(RoadPath{});
    roads.main_merge_m = roads.main.EdgeStart(after_merge).value_or(NAN);
    roads.ramp_merge_m = roads.ramp.EdgeStart(after_merge).value_or(NAN);
    return roads;
  }
};

TEST_P(SumoTest, AMissingScenarioFailsToLaunchWithItsName) {
  LaunchOptions options;
  options.config_file = ScenarioConfig("no_such_scenario");
  const OpenResult opened = Launch(GetParam(), options);
  EXPECT_EQ(opened.status.code, StatusCode::kLaunchFailed);
  EXPECT_NE(opened.status.message.find("no_such_scenario"), std::string::npos)
      << opened.status.message;
  EXPECT_EQ(opened.simulation, nullptr);
  if (GetParam() != Backend::kLibsumo) {
    // sumo's own last lines, read back from its log, which has no name in TMPDIR
    // (process.hpp, UnnamedFile): quoted although nothing of it is left behind.
    EXPECT_NE(opened.status.message.find("Error: Could not access configuration"),
              std::string::npos)
        << opened.status.message;
  }
}

TEST(UnnamedFile, LeavesNoNameInTheTemporaryDirectoryAndIsReadThroughItsPath) {
  const std::string dir = testing::TempDir() + "/mergemu_unnamed_" + std::to_string(::getpid());
  ASSERT_EQ(::mkdir(dir.c_str(), 0700), 0);
  const char* saved = std::getenv("TMPDIR");
  const std::string before = saved != nullptr ? saved : "";
  ::setenv("TMPDIR", dir.c_str(), 1);
  {
    detail::UnnamedFile file;
    std::string message;
    ASSERT_TRUE(file.Create(&message)) << message;
    std::ofstream(file.path(), std::ios::app) << "line one\nline two\n";
    EXPECT_EQ(detail::Tail(file.path(), 1), "line two");
    EXPECT_EQ(::rmdir(dir.c_str()), 0) << "a name was left in " << dir;  // Only when empty.
  }
  if (saved != nullptr) {
    ::setenv("TMPDIR", before.c_str(), 1);
  } else {
    ::unsetenv("TMPDIR");
  }
}

TEST_P(SumoTest, StepsAtTheStepLength) {
  auto sim = Open("bronx_river_parkway");
  ASSERT_TRUE(sim);
  EXPECT_EQ(sim->backend(), GetParam());
  EXPECT_NE(sim->Version().find("SUMO"), std::string::npos) << sim->Version();
  EXPECT_NEAR(sim->StepLength(), kDt, 1e-12);
  // The first state is stamped with the begin time (0), as SUMO's outputs stamp it.
  for (int k = 1; k <= 50; ++k) {
    ASSERT_TRUE(sim->Step().Ok());
    EXPECT_NEAR(sim->Current().time_s, (k - 1) * kDt, 1e-9);
  }
  EXPECT_EQ(sim->counters().steps, 50);
  EXPECT_TRUE(sim->Close().Ok());
  EXPECT_EQ(sim->Step().code, StatusCode::kClosed);
  EXPECT_EQ(sim->SetSpeed("main.0", 1.0), CommandStatus::kNotRunning);
}

// The vehicles read each step are the ones SUMO counts as running in its own summary output.
TEST_P(SumoTest, ReadsEveryVehicleSumoCountsRunning) {
  const std::string summary = TempPath("summary");
  auto sim = Open("bronx_river_parkway", [&](LaunchOptions& o) {
    o.extra_args = {"--summary-output", summary};
  });
  ASSERT_TRUE(sim);
  std::map<long, std::size_t> read;  // Step index -> vehicles read.
  std::set<std::string> present;
  for (int k = 0; k < 1200; ++k) {  // 120 s.
    ASSERT_TRUE(sim->Step().Ok());
    const StepData& step = sim->Current();
    for (const std::string& id : step.departed) present.insert(id);
    for (const std::string& id : step.arrived) present.erase(id);
    for (const std::string& id : step.vanished) present.erase(id);
    std::set<std::string> ids;
    for (const VehicleState& v : step.vehicles) {
      ids.insert(v.id);
      EXPECT_TRUE(v.on_road) << v.id;
      EXPECT_GT(v.length_m, 0.0);
      EXPECT_FALSE(v.route_id.empty());
    }
    ASSERT_EQ(ids, present) << "t = " << step.time_s;
    read[std::lround(step.time_s / kDt)] = step.vehicles.size();
  }
  sim->Close();
  std::ifstream in(summary);
  ASSERT_TRUE(in) << summary;
  const std::regex line(R"re(<step time="([0-9.]+)".*running="([0-9]+)")re");
  std::string text;
  int compared = 0;
  std::size_t most = 0;
  while (std::getline(in, text)) {
    std::smatch m;
    if (!std::regex_search(text, m, line)) continue;
    // The state read after a step carries the time SUMO's outputs stamp it with.
    const long index = std::lround(std::stod(m[1]) / kDt);
    const auto it = read.find(index);
    if (it == read.end()) continue;
    EXPECT_EQ(it->second, std::stoul(m[2])) << "t = " << m[1];
    most = std::max(most, it->second);
    ++compared;
  }
  std::remove(summary.c_str());
  EXPECT_GE(compared, 1000);
  EXPECT_GE(most, 5u);  // The demand put several vehicles on the road at once.
}

// Every vehicle under speed mode 32 is commanded a_i(t) through setSpeed(v + a dt); the
// acceleration SUMO reports after the step equals a_i, and the front moved by the ballistic
// (v + v') dt / 2 along its road, through the merge junction.
TEST_P(SumoTest, RealisesTheCommandedAccelerationAlongTheRoad) {
  auto sim = Open("bronx_river_parkway");
  ASSERT_TRUE(sim);
  const Roads roads = Describe(*sim, {"main_up", "main_down"}, {"ramp", "main_down"}, "main_down");
  struct Sent {
    double accel_mps2;
    double speed_mps;
    double position_m;
  };
  std::map<std::string, Sent> sent;
  double worst_accel = 0.0;
  double worst_position = 0.0;
  long checked = 0;
  for (int k = 0; k < 1500; ++k) {  // 150 s.
    ASSERT_TRUE(sim->Step().Ok());
    const StepData& step = sim->Current();
    std::map<std::string, Sent> next;
    for (const VehicleState& v : step.vehicles) {
      const RoadPath& road = v.route_id == "ramp" ? roads.ramp : roads.main;
      const std::optional<double> x = road.PositionAlong(v.road_id, v.lane_position_m);
      ASSERT_TRUE(x) << v.id << " on " << v.road_id;
      const auto before = sent.find(v.id);
      if (before != sent.end()) {
        worst_accel = std::max(worst_accel, std::abs(v.accel_mps2 - before->second.accel_mps2));
        const double moved = 0.5 * (before->second.speed_mps + v.speed_mps) * kDt;
        worst_position = std::max(worst_position, std::abs(*x - before->second.position_m - moved));
        ++checked;
      }
      if (std::find(step.departed.begin(), step.departed.end(), v.id) != step.departed.end()) {
        ASSERT_EQ(sim->SetSpeedMode(v.id, kSpeedModeAllChecksOff), CommandStatus::kOk);
      }
      // A smooth, vehicle-specific profile within +-1.5 m/s^2; speeds stay in (0, 40) m/s.
      const double phase = static_cast<double>(std::hash<std::string>{}(v.id) % 628) / 100.0;
      const double a = 1.5 * std::sin(0.4 * step.time_s + phase);
      ASSERT_EQ(sim->SetSpeed(v.id, SpeedForAcceleration(v.speed_mps, a, kDt)), CommandStatus::kOk);
      next[v.id] = {a, v.speed_mps, *x};
    }
    sent = std::move(next);
  }
  EXPECT_GE(checked, 2000);
  EXPECT_LE(worst_accel, kAccelTolerance);
  EXPECT_LE(worst_position, kPositionTolerance);
  std::ostringstream worst;
  worst << std::scientific << worst_accel;
  RecordProperty("worst_accel_error_mps2", worst.str());
}

TEST_P(SumoTest, ReportsAndSkipsAVanishedVehicle) {
  auto sim = Open("bronx_river_parkway");
  ASSERT_TRUE(sim);
  for (int k = 0; k < 200 && sim->Current().vehicles.size() < 2; ++k) {
    ASSERT_TRUE(sim->Step().Ok());
  }
  ASSERT_GE(sim->Current().vehicles.size(), 2u);
  const std::string gone = sim->Current().vehicles.front().id;
  const std::string kept = sim->Current().vehicles.back().id;
  EXPECT_EQ(sim->SetSpeed("no_such_vehicle", 10.0), CommandStatus::kVanished);
  EXPECT_EQ(sim->Remove(gone), CommandStatus::kOk);
  // Between this step's read and its commands the vehicle is gone: skipped, counted.
  EXPECT_EQ(sim->SetSpeed(gone, 10.0), CommandStatus::kVanished);
  EXPECT_EQ(sim->SetSpeed(kept, 10.0), CommandStatus::kOk);
  EXPECT_EQ(sim->counters().vanished_commands, 2);
  ASSERT_TRUE(sim->Step().Ok());
  EXPECT_EQ(Find(sim->Current(), gone), nullptr);
  EXPECT_NE(Find(sim->Current(), kept), nullptr);
  const std::vector<std::string>& vanished = sim->Current().vanished;
  const std::vector<std::string>& arrived = sim->Current().arrived;
  EXPECT_TRUE(std::find(vanished.begin(), vanished.end(), gone) != vanished.end());
  EXPECT_TRUE(std::find(arrived.begin(), arrived.end(), gone) == arrived.end());
  EXPECT_EQ(sim->counters().vanished_vehicles, 1);
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(sim->Step().Ok());
}

// A vehicle held at a standstill on its last edge is teleported beyond its route and removed by
// SUMO itself: the boundary reports it and goes on.
TEST_P(SumoTest, SurvivesAVehicleTeleportedOffItsRoute) {
  auto sim = Open("bronx_river_parkway", [](LaunchOptions& o) { o.time_to_teleport_s = 1.0; });
  ASSERT_TRUE(sim);
  std::string held;
  bool teleported = false;
  bool gone = false;
  for (int k = 0; k < 1200 && !gone; ++k) {
    ASSERT_TRUE(sim->Step().Ok());
    const StepData& step = sim->Current();
    for (const std::string& id : step.teleport_started) teleported = teleported || id == held;
    for (const std::string& id : step.vanished) gone = gone || id == held;
    for (const std::string& id : step.arrived) gone = gone || id == held;
    if (held.empty()) {
      for (const VehicleState& v : step.vehicles) {
        if (v.road_id == "main_down" && v.lane_position_m > 500.0) {
          held = v.id;
          ASSERT_EQ(sim->SetSpeedMode(held, kSpeedModeAllChecksOff), CommandStatus::kOk);
          break;
        }
      }
    }
    if (!held.empty() && !gone && Find(step, held) != nullptr) {
      const CommandStatus s = sim->SetSpeed(held, 0.0);
      EXPECT_TRUE(s == CommandStatus::kOk || s == CommandStatus::kVanished);
    }
  }
  ASSERT_FALSE(held.empty());
  const std::vector<std::string>& vanished = sim->Current().vanished;
  RecordProperty("reported_as", std::find(vanished.begin(), vanished.end(), held) != vanished.end()
                                    ? "vanished"
                                    : "arrived");
  EXPECT_TRUE(teleported);
  EXPECT_TRUE(gone);
  EXPECT_EQ(Find(sim->Current(), held), nullptr);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(sim->Step().Ok());
}

// Distance along the main road and the ramp, through every edge and junction, runs without a
// jump: each step it grows by the ballistic (v + v') dt / 2 of SUMO's own driving.
void ExpectContinuousDistance(Simulation& sim, const RoadPath& main, const RoadPath& ramp,
                              double main_merge_m, double ramp_merge_m, int steps,
                              std::set<std::string>* roads_seen) {
  std::map<std::string, std::pair<double, double>> last;  // id -> (distance to merge, speed)
  long checked = 0;
  for (int k = 0; k < steps; ++k) {
    ASSERT_TRUE(sim.Step().Ok());
    std::map<std::string, std::pair<double, double>> now;
    for (const VehicleState& v : sim.Current().vehicles) {
      const bool on_ramp = v.route_id == "ramp";
      const RoadPath& road = on_ramp ? ramp : main;
      const std::optional<double> x =
          road.PositionFrom(v.road_id, v.lane_position_m, on_ramp ? ramp_merge_m : main_merge_m);
      ASSERT_TRUE(x) << v.id << " on " << v.road_id;
      roads_seen->insert(v.road_id);
      const double to_merge = -*x;
      const auto before = last.find(v.id);
      if (before != last.end() && v.speed_mps > 0.0) {
        const double moved = 0.5 * (before->second.second + v.speed_mps) * kDt;
        EXPECT_NEAR(before->second.first - to_merge, moved, kPositionTolerance)
            << v.id << " on " << v.road_id << " at t = " << sim.Current().time_s;
        EXPECT_LE(to_merge, before->second.first) << v.id;
        ++checked;
      }
      now[v.id] = {to_merge, v.speed_mps};
    }
    last = std::move(now);
  }
  EXPECT_GE(checked, 1000);
}

TEST_P(SumoTest, RouteDistanceRunsThroughTheParkwayMerge) {
  auto sim = Open("bronx_river_parkway");
  ASSERT_TRUE(sim);
  const Roads roads = Describe(*sim, {"main_up", "main_down"}, {"ramp", "main_down"}, "main_down");
  // No internal links: the merge point is 600 m along the main road and 250 m along the ramp.
  EXPECT_NEAR(roads.main_merge_m, 600.0, 1e-9);
  EXPECT_NEAR(roads.ramp_merge_m, 250.0, 1e-9);
  std::set<std::string> roads_seen;
  ExpectContinuousDistance(*sim, roads.main, roads.ramp, roads.main_merge_m, roads.ramp_merge_m,
                           1200, &roads_seen);
  EXPECT_EQ(roads_seen, (std::set<std::string>{"main_up", "ramp", "main_down"}));
}

// The second network loads by changing only the .sumocfg, and its internal lanes count.
TEST_P(SumoTest, RouteDistanceRunsThroughTheGenericOnRampsJunctions) {
  auto sim = Open("generic_onramp");
  ASSERT_TRUE(sim);
  const Roads roads = Describe(*sim, {"main_a", "main_b", "main_c", "main_d", "main_e"},
                               {"ramp_a", "ramp_b", "main_d", "main_e"}, "main_d");
  int internal = 0;
  for (const PathSegment& s : roads.main.segments()) internal += s.internal ? 1 : 0;
  EXPECT_EQ(internal, 4);  // m1, m2, merge, d1.
  EXPECT_GT(roads.main_merge_m, 1400.0);
  EXPECT_GT(roads.ramp_merge_m, 650.0);
  std::set<std::string> roads_seen;
  ExpectContinuousDistance(*sim, roads.main, roads.ramp, roads.main_merge_m, roads.ramp_merge_m,
                           1800, &roads_seen);
  EXPECT_TRUE(roads_seen.count(":merge_0") + roads_seen.count(":merge_1") > 0);
  EXPECT_TRUE(roads_seen.count("main_d"));
}

TEST_P(SumoTest, EndsInOrderAtTheEndTime) {
  auto sim = Open("bronx_river_parkway", [](LaunchOptions& o) { o.end_time_s = 2.0; });
  ASSERT_TRUE(sim);
  Status status;
  int steps = 0;
  while ((status = sim->Step()).Ok() && steps < 100) ++steps;
  EXPECT_EQ(status.code, StatusCode::kSimulationEnded) << status.message;
  // The last state of --end 2, as plain sumo's last FCD time step: 1.9 s.
  EXPECT_NEAR(sim->Current().time_s, 2.0 - kDt, 1e-9);
  EXPECT_EQ(sim->SetSpeed("main.0", 1.0), CommandStatus::kNotRunning);
  EXPECT_TRUE(sim->Close().Ok());
}

// The scenario checks read lanes and headings from the network: Bronx's roads have one lane
// each, the main road runs north (90 degrees) straight through the merge junction, and the ramp
// joins it at 15 degrees from the east (its nodes: (64.70, -241.48) to (0, 0)).
TEST_P(SumoTest, DescribesLanesAndHeadings) {
  auto sim = Open("bronx_river_parkway");
  ASSERT_TRUE(sim);
  constexpr double kHeadingTolerance = 0.5;  // deg: netconvert trims edges at the junction.
  std::vector<PathSegment> main, ramp;
  ASSERT_TRUE(sim->DescribeRoute({"main_up", "main_down"}, &main).Ok());
  ASSERT_TRUE(sim->DescribeRoute({"ramp", "main_down"}, &ramp).Ok());
  ASSERT_EQ(main.size(), 2u);
  ASSERT_EQ(ramp.size(), 2u);
  for (const PathSegment& s : main) EXPECT_EQ(s.lanes, 1) << s.edge_id;
  EXPECT_EQ(ramp.front().lanes, 1);
  EXPECT_NEAR(main[0].end_heading_deg, 90.0, kHeadingTolerance);
  EXPECT_NEAR(main[1].start_heading_deg, 90.0, kHeadingTolerance);
  EXPECT_NEAR(ramp[0].end_heading_deg, 105.0, kHeadingTolerance);
  EXPECT_TRUE(sim->Close().Ok());
}

// Time stamps and positions equal SUMO's own FCD output for the same state (FCD at full
// precision): time, edge, lane, lane position and x, y of every vehicle in every step.
TEST_P(SumoTest, StateMatchesSumosFcdOutput) {
  const std::string fcd = TempPath("fcd");
  auto sim = Open("bronx_river_parkway", [&](LaunchOptions& o) {
    o.extra_args = {"--fcd-output", fcd, "--precision", "6"};
    o.end_time_s = 30.0;
  });
  ASSERT_TRUE(sim);
  std::map<std::pair<long, std::string>, VehicleState> read;
  while (sim->Step().Ok()) {
    for (const VehicleState& v : sim->Current().vehicles) {
      read[{std::lround(sim->Current().time_s / kDt), v.id}] = v;
    }
  }
  EXPECT_TRUE(sim->Close().Ok());
  std::ifstream in(fcd);
  ASSERT_TRUE(in) << fcd;
  const std::regex step(R"re(<timestep time="([0-9.]+)")re");
  const std::regex vehicle(
      R"re(<vehicle id="([^"]+)" x="([-0-9.]+)" y="([-0-9.]+)".* pos="([-0-9.]+)" lane="([^"]+)")re");
  constexpr double kFcdPrecision = 2e-6;  // m: FCD's 6 decimals.
  long index = -1;
  int compared = 0;
  for (std::string text; std::getline(in, text);) {
    std::smatch m;
    if (std::regex_search(text, m, step)) index = std::lround(std::stod(m[1]) / kDt);
    if (!std::regex_search(text, m, vehicle)) continue;
    const auto it = read.find({index, m[1]});
    ASSERT_NE(it, read.end()) << "FCD has " << m[1] << " at " << index * kDt << " s; not read";
    const VehicleState& v = it->second;
    EXPECT_NEAR(v.x_m, std::stod(m[2]), kFcdPrecision) << m[1];
    EXPECT_NEAR(v.y_m, std::stod(m[3]), kFcdPrecision) << m[1];
    EXPECT_NEAR(v.lane_position_m, std::stod(m[4]), kFcdPrecision) << m[1];
    EXPECT_EQ(v.road_id + "_" + std::to_string(v.lane_index), m[5].str()) << m[1];
    ++compared;
  }
  std::remove(fcd.c_str());
  EXPECT_GE(compared, 100);
  std::size_t total = 0;
  for (const auto& entry : read) total += entry.first.first >= 0 ? 1 : 0;
  EXPECT_EQ(static_cast<std::size_t>(compared), total);
}

INSTANTIATE_TEST_SUITE_P(Backends, SumoTest,
                         testing::Values(Backend::kLibtraci, Backend::kLibsumo,
                                         Backend::kTraciBatched),
                         [](const testing::TestParamInfo<Backend>& info) {
                           std::string name = ToString(info.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

// Joining a sumo that was started separately, as a co-simulation client with its order.
TEST(LibtraciAttach, JoinsARunningSumoOnItsPort) {
  ASSERT_FALSE(FindProgram("sumo").empty()) << "`sumo` is not on PATH";
  std::string message;
  const int port = detail::FindFreePort(&message);
  ASSERT_GT(port, 0) << message;
  detail::ChildProcess sumo;
  ASSERT_TRUE(sumo.Start({"sumo", "-c", ScenarioConfig("bronx_river_parkway"), "--remote-port",
                          std::to_string(port), "--num-clients", "1", "--end", "30"},
                         "", &message))
      << message;
  AttachOptions options;
  options.port = port;
  options.retries = 200;
  options.retry_interval_s = 0.05;
  options.client_order = 1;
  OpenResult opened = Attach(options);
  ASSERT_TRUE(opened.status.Ok()) << opened.status.message;
  for (int k = 1; k <= 20; ++k) {
    ASSERT_TRUE(opened.simulation->Step().Ok());
    EXPECT_NEAR(opened.simulation->Current().time_s, (k - 1) * kDt, 1e-9);
  }
  EXPECT_TRUE(opened.simulation->Close().Ok());
  sumo.WaitOrKill(5.0);
  EXPECT_TRUE(sumo.ExitedCleanly()) << sumo.Describe();
}

// Two co-simulation clients on one sumo, ordered by setOrder: a second client (a forked process)
// removes a vehicle that the first has subscribed. SUMO 1.15 then answers the first client's
// subscription with an error; the boundary re-reads that step with getters and reports the
// vehicle as vanished.
TEST(LibtraciAttach, SecondClientRemovingAVehicleIsReportedAsVanished) {
  ASSERT_FALSE(FindProgram("sumo").empty()) << "`sumo` is not on PATH";
  std::string message;
  const int port = detail::FindFreePort(&message);
  ASSERT_GT(port, 0) << message;
  detail::ChildProcess sumo;
  ASSERT_TRUE(sumo.Start({"sumo", "-c", ScenarioConfig("bronx_river_parkway"), "--remote-port",
                          std::to_string(port), "--num-clients", "2", "--end", "60"},
                         "", &message))
      << message;
  constexpr int kSteps = 300;
  constexpr int kRemoveAtStep = 200;
  const pid_t other = ::fork();
  ASSERT_GE(other, 0);
  if (other == 0) {
    // The second client: order 2, removes the first vehicle on the road at kRemoveAtStep.
    AttachOptions options;
    options.port = port;
    options.retries = 200;
    options.retry_interval_s = 0.05;
    options.client_order = 2;
    OpenResult opened = Attach(options);
    int code = opened.status.Ok() ? 0 : 3;
    for (int k = 1; code == 0 && k <= kSteps; ++k) {
      if (!opened.simulation->Step().Ok()) code = 4;
      if (k == kRemoveAtStep && !opened.simulation->Current().vehicles.empty() &&
          opened.simulation->Remove(opened.simulation->Current().vehicles.front().id) !=
              CommandStatus::kOk) {
        code = 5;
      }
    }
    if (opened.simulation) opened.simulation->Close();
    ::_exit(code);
  }
  AttachOptions options;
  options.port = port;
  options.retries = 200;
  options.retry_interval_s = 0.05;
  options.client_order = 1;
  OpenResult opened = Attach(options);
  ASSERT_TRUE(opened.status.Ok()) << opened.status.message;
  Simulation& sim = *opened.simulation;
  std::vector<std::string> vanished;
  for (int k = 1; k <= kSteps; ++k) {
    const Status status = sim.Step();
    ASSERT_TRUE(status.Ok()) << status.message;
    for (const std::string& id : sim.Current().vanished) {
      vanished.push_back(id);
      EXPECT_EQ(Find(sim.Current(), id), nullptr);
      EXPECT_EQ(sim.SetSpeed(id, 10.0), CommandStatus::kVanished);
    }
  }
  EXPECT_EQ(vanished.size(), 1u);
  RecordProperty("recovered_steps", std::to_string(sim.counters().recovered_steps));
  sim.Close();
  int child_status = 0;
  ASSERT_EQ(::waitpid(other, &child_status, 0), other);
  EXPECT_TRUE(WIFEXITED(child_status) && WEXITSTATUS(child_status) == 0) << child_status;
  sumo.WaitOrKill(5.0);
}

// The demand's randomness comes from the seed the boundary passes: the same seed gives the same
// departures, another seed other ones.
TEST(LibtraciLaunch, TheSeedDecidesTheDemand) {
  ASSERT_FALSE(FindProgram("sumo").empty()) << "`sumo` is not on PATH";
  auto departures = [](std::uint64_t seed) {
    LaunchOptions options;
    options.config_file = ScenarioConfig("bronx_river_parkway");
    options.seed = seed;
    OpenResult opened = Launch(Backend::kLibtraci, options);
    EXPECT_TRUE(opened.status.Ok()) << opened.status.message;
    std::vector<std::pair<std::string, double>> out;
    for (int k = 0; opened.simulation && k < 600; ++k) {  // 60 s.
      if (!opened.simulation->Step().Ok()) break;
      for (const std::string& id : opened.simulation->Current().departed) {
        out.emplace_back(id, opened.simulation->Current().time_s);
      }
    }
    return out;
  };
  const auto first = departures(42);
  EXPECT_GE(first.size(), 8u);
  EXPECT_EQ(departures(42), first);
  EXPECT_NE(departures(43), first);
}

// libsumocpp.so is loaded only by the libsumo backend (libsumo_loader.cpp): a process that runs
// another backend never maps it; launching libsumo maps it and runs.
bool Mapped(const std::string& library) {
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find(library) != std::string::npos) return true;
  }
  return false;
}

TEST(LibsumoModule, IsLoadedOnlyWhenTheLibsumoBackendLaunches) {
  LaunchOptions options;
  options.config_file = ScenarioConfig("bronx_river_parkway");
  {
    OpenResult traci = Launch(Backend::kLibtraci, options);
    ASSERT_TRUE(traci.status.Ok()) << traci.status.message;
    ASSERT_TRUE(traci.simulation->Step().Ok());
  }
  EXPECT_FALSE(Mapped("libsumocpp.so"));
  OpenResult in_process = Launch(Backend::kLibsumo, options);
  ASSERT_TRUE(in_process.status.Ok()) << in_process.status.message;
  EXPECT_TRUE(Mapped("libsumocpp.so"));
  EXPECT_TRUE(Mapped("libmergemu_libsumo.so"));
  EXPECT_TRUE(in_process.simulation->Step().Ok());
}

TEST(LibtraciAttach, FailsClearlyWhenNobodyListens) {
  std::string message;
  const int port = detail::FindFreePort(&message);
  ASSERT_GT(port, 0) << message;
  AttachOptions options;
  options.port = port;
  options.retries = 2;
  options.retry_interval_s = 0.01;
  const OpenResult opened = Attach(options);
  EXPECT_EQ(opened.status.code, StatusCode::kLaunchFailed);
  EXPECT_NE(opened.status.message.find(std::to_string(port)), std::string::npos)
      << opened.status.message;
}

}  // namespace
}  // namespace mergemu::sumo
