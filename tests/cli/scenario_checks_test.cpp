// The scenario checks end to end: networks the loop cannot control are refused before the run
// (exit 2, one line naming the edge), against networks built here by netconvert from the Bronx
// scenario's plain XML with one thing changed, and the runs that pass are counted for commands
// outside the acceleration bounds.
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

std::string Slurp(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

class ScenarioChecksTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-checks-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A copy of the Bronx scenario with `edit` applied to the text of its file ending in `ext`
  // (".edg.xml", ".rou.xml"), the network built by netconvert; the path of its .sumocfg.
  std::string BronxVariant(const std::string& name, const std::string& ext,
                           const std::function<void(std::string&)>& edit) {
    const fs::path src = fs::path(MERGEMU_SOURCE_DIR) / "scenarios" / "bronx_river_parkway";
    const fs::path out = dir_ / name;
    fs::create_directories(out);
    for (const char* e : {".nod.xml", ".edg.xml", ".rou.xml", ".sumocfg", ".netccfg"}) {
      const std::string file = std::string("bronx_river_parkway") + e;
      std::string text = Slurp(src / file);
      if (ext == e) edit(text);
      std::ofstream(out / file) << text;
    }
    const std::string command =
        "netconvert -c '" + (out / "bronx_river_parkway.netccfg").string() + "' --output-file '" +
        (out / "bronx_river_parkway.net.xml").string() + "' >/dev/null 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return (out / "bronx_river_parkway.sumocfg").string();
  }
  std::string TwoLaneBronx() {
    return BronxVariant("two_lanes", ".edg.xml", [](std::string& edges) {
      edges = std::regex_replace(edges, std::regex(R"re((id="main_up"[^>]*numLanes=)"1")re"),
                                 "$1\"2\"");
    });
  }

  // The config with the shipped weights unless it names its own (check-scenario checks them).
  std::string WriteConfig(nlohmann::json config) {
    nlohmann::json& gain = config["coordinator"]["gain"];
    if (!gain.contains("weights")) {
      gain["weights"] = std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
    }
    const fs::path file = dir_ / "config.json";
    std::ofstream(file) << config.dump(1);
    return file.string();
  }

  Outcome Run(const std::string& config, const std::string& out) {
    return RunWith({"run", "--config", config, "--policy", "fixed", "--duration", "20", "--quiet",
                    "--no-trajectories", "--out", (dir_ / out).string()});
  }

  fs::path dir_;
};

TEST_F(ScenarioChecksTest, RefusesATwoLaneMainRoadNamingTheEdge) {
  const Outcome o =
      Run(WriteConfig({{"scenario", {{"sumocfg", TwoLaneBronx()}}}}), "two_lanes_run");
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("scenario.road.main_edges[0] = \"main_up\": 2 lanes; expected 1"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "two_lanes_run" / "summary.json"));
}

TEST_F(ScenarioChecksTest, RefusesTheRampListedAsTheMainRoad) {
  const Outcome o = Run(WriteConfig({{"scenario",
                                      {{"road",
                                        {{"main_edges", {"ramp", "main_down"}},
                                         {"ramp_edges", {"main_up"}},
                                         {"merge_edge", "main_down"}}}}}}),
                        "swapped");
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("scenario.road.main_edges: \"ramp\" turns 15.0 deg into merge_edge "
                       "\"main_down\""),
            std::string::npos)
      << o.err;
  EXPECT_NE(o.err.find("swapped"), std::string::npos) << o.err;
}

TEST_F(ScenarioChecksTest, RefusesMainEdgesThatDoNotChain) {
  // generic_onramp's main road without main_b: main_a does not lead to main_c.
  const Outcome o = Run(WriteConfig({{"scenario",
                                      {{"name", "generic_onramp"},
                                       {"road",
                                        {{"main_edges", {"main_a", "main_c", "main_d", "main_e"}},
                                         {"ramp_edges", {"ramp_a", "ramp_b"}},
                                         {"merge_edge", "main_d"}}}}}}),
                        "gap");
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("scenario.road.main_edges"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("\"main_c\": expected an edge reached from \"main_a\""), std::string::npos)
      << o.err;
}

TEST_F(ScenarioChecksTest, ACleanRunCountsNoCommandOutsideTheBounds) {
  const Outcome o = RunWith({"run", "--policy", "fixed", "--duration", "60", "--no-trajectories",
                             "--out", (dir_ / "clean").string()});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = testing::ReadSummary(dir_ / "clean" / "summary.json");
  EXPECT_EQ(s["metrics"]["accel_bound_violations"], 0);
  EXPECT_TRUE(s["metrics"]["accel_bound_worst"].is_null());
  EXPECT_NE(o.out.find("commands outside the acceleration bounds: 0"), std::string::npos) << o.out;
  EXPECT_EQ(o.err.find("warning"), std::string::npos) << o.err;
}

TEST_F(ScenarioChecksTest, CheckScenarioRefusesWhatRunRefuses) {
  const Outcome lanes = RunWith(
      {"check-scenario", "--config", WriteConfig({{"scenario", {{"sumocfg", TwoLaneBronx()}}}})});
  EXPECT_EQ(lanes.code, kExitBadInput) << lanes.err;
  EXPECT_NE(lanes.err.find("scenario.road.main_edges[0] = \"main_up\": 2 lanes"), std::string::npos)
      << lanes.err;
  // What it found before the refusal is printed: the main road with its two lanes.
  EXPECT_NE(lanes.out.find("main_up (600.00 m, 2 lanes)"), std::string::npos) << lanes.out;

  const Outcome swapped = RunWith({"check-scenario", "--config",
                                   WriteConfig({{"scenario",
                                                 {{"road",
                                                   {{"main_edges", {"ramp", "main_down"}},
                                                    {"ramp_edges", {"main_up"}},
                                                    {"merge_edge", "main_down"}}}}}})});
  EXPECT_EQ(swapped.code, kExitBadInput) << swapped.err;
  EXPECT_NE(swapped.err.find("swapped"), std::string::npos) << swapped.err;
}

TEST_F(ScenarioChecksTest, CheckScenarioRefusesVehiclesLongerThanL) {
  const std::string sumocfg = BronxVariant("long_cars", ".rou.xml", [](std::string& routes) {
    routes = std::regex_replace(routes, std::regex(R"re((id="ramp_car" length=)"5.00")re"),
                                "$1\"6.50\"");
  });
  const Outcome o =
      RunWith({"check-scenario", "--config", WriteConfig({{"scenario", {{"sumocfg", sumocfg}}}})});
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("vType \"ramp_car\" length = 6.5: expected at most "
                       "controller.min_spacing_m = L = 5.00 m"),
            std::string::npos)
      << o.err;
}

TEST_F(ScenarioChecksTest, CheckScenarioRefusesADesiredSpeedTheWeightsWereNotTrainedFor) {
  const Outcome o = RunWith(
      {"check-scenario", "--config",
       WriteConfig(
           {{"controller", {{"desired_speed_mps", 22.0}}},
            {"coordinator",
             {{"gain",
               {{"policy", "learned"},
                {"weights", std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json"}}}}}})});
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  EXPECT_NE(o.err.find("desired_speed_mps"), std::string::npos) << o.err;
}

TEST_F(ScenarioChecksTest, CheckScenarioDescribesTheShippedScenarios) {
  for (const char* name : {"bronx_river_parkway", "generic_onramp", "curved_left_onramp"}) {
    const Outcome o = RunWith({"check-scenario", "--config",
                               std::string(MERGEMU_SOURCE_DIR) + "/config/" + name + ".json"});
    EXPECT_EQ(o.code, kExitOk) << name << ": " << o.err << o.out;
    EXPECT_NE(o.out.find("ok: the loop can run this scenario"), std::string::npos) << o.out;
    EXPECT_NE(o.out.find("gain      learned"), std::string::npos) << o.out;
  }
  const Outcome bronx =
      RunWith({"check-scenario", "--config",
               std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json"});
  // The hand-drawn figures of scenarios/bronx_river_parkway/README.md, as SUMO loaded them.
  EXPECT_NE(bronx.out.find("main road main_up (600.00 m, 1 lane) -> main_down (1000.00 m, 1 lane)"),
            std::string::npos)
      << bronx.out;
  EXPECT_NE(bronx.out.find("600.00 m along the main road, 250.00 m along the ramp; the main road "
                           "turns 0.0 deg into it, the ramp 15.0 deg"),
            std::string::npos)
      << bronx.out;
  EXPECT_NE(bronx.out.find("vType     main_car: length 5.00 m"), std::string::npos) << bronx.out;
}

// The worked example of docs/scenarios.md, end to end: the curved network with its ramp from
// the left runs, merges, and stays inside the model's bounds.
TEST_F(ScenarioChecksTest, TheWorkedExampleNetworkRunsEndToEnd) {
  const Outcome o = RunWith(
      {"run", "--config", std::string(MERGEMU_SOURCE_DIR) + "/config/curved_left_onramp.json",
       "--policy", "fixed", "--duration", "180", "--quiet", "--out", (dir_ / "curved").string()});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = testing::ReadSummary(dir_ / "curved" / "summary.json");
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["meta"]["scenario"], "curved_left_onramp");
  const nlohmann::json& m = s["metrics"];
  EXPECT_GE(m["merges"].get<int>(), 5);
  EXPECT_EQ(m["collisions"].get<int>(), 0);
  EXPECT_EQ(m["teleports"].get<int>(), 0);
  EXPECT_EQ(m["unplanned_merges"].get<int>(), 0);
  EXPECT_EQ(m["accel_bound_violations"].get<int>(), 0);
  EXPECT_GT(m["min_spacing_m"].get<double>(), 5.0);
  // Rows on the arc carry SUMO's edges, including the junction's internal lane.
  std::set<std::string> edges;
  for (const runtime::TrajectoryRow& row :
       config::ReadTrajectories((dir_ / "curved" / "trajectories.csv").string())) {
    edges.insert(row.edge);
  }
  EXPECT_TRUE(edges.count("arc_in") && edges.count("left_ramp") && edges.count("arc_out"));
}

}  // namespace
}  // namespace mergemu::cli
