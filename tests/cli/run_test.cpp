// `mergemu run` end to end against a real sumo (launched by the daemon, not mocked): the Bronx
// scenario, the swap of scenarios through config alone, both backends, and bad configs.
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

// What the run's acceptance rests on, with the tolerances stated.
constexpr double kRealisedTolerance = 1e-6;  // m/s^2: commanded vs realised acceleration.
// s: merges are planned exactly t_min from the main road's *predicted* crossings; a merge
// ahead of a main-road vehicle changes that vehicle's crossing a little.
constexpr double kMergeGapTolerance = 0.05;
constexpr double kMinTimeGap = 2.0;  // The coordinator's default t_min.

class RunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-run-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Config(const std::string& name) const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/" + name + ".json";
  }
  nlohmann::json Summary(const std::string& out) const {
    return testing::ReadSummary(dir_ / out / "summary.json");
  }
  std::vector<nlohmann::json> Merges(const std::string& out) const {
    std::vector<nlohmann::json> lines;
    std::ifstream in(dir_ / out / "merges.jsonl");
    for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
    return lines;
  }
  std::string Out(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

TEST_F(RunTest, RejectsUnknownPolicyBackendAndScenario) {
  EXPECT_EQ(RunWith({"run", "--config", Config("bronx_river_parkway"), "--policy", "best"}).code,
            kExitBadInput);
  EXPECT_EQ(RunWith({"run", "--config", Config("bronx_river_parkway"), "--backend", "tcp"}).code,
            kExitBadInput);
  const auto bad = (dir_ / "bad.json").string();
  std::ofstream(bad) << R"({"scenario": {"name": "atlantis"}})";
  const Outcome o = RunWith({"run", "--config", bad, "--policy", "fixed", "--out", Out("x")});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("scenario.name = \"atlantis\""), std::string::npos) << o.err;
  std::ofstream(bad) << R"({"run": {"duration": 5}})";
  const Outcome unknown = RunWith({"run", "--config", bad});
  EXPECT_EQ(unknown.code, kExitBadInput);
  EXPECT_NE(unknown.err.find("run.duration"), std::string::npos) << unknown.err;
}

TEST_F(RunTest, RejectsWeightsTrainedForOtherParameters) {
  // The shipped network was trained for v* = 30 m/s; a run at v* = 22 m/s must not use it.
  const auto file = (dir_ / "posted.json").string();
  std::ofstream(file) << R"({"controller": {"desired_speed_mps": 22.0},
    "coordinator": {"gain": {"policy": "learned", "weights": ")"
                      << MERGEMU_SOURCE_DIR << R"(/net/weights/mu_net.json"}}})";
  const Outcome o = RunWith({"run", "--config", file, "--duration", "5", "--out", Out("w")});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("desired_speed_mps"), std::string::npos) << o.err;
}

TEST_F(RunTest, LearnedPolicyRecordsItsWeights) {
  const Outcome o =
      RunWith({"run", "--config", Config("bronx_river_parkway"), "--backend", "libsumo",
               "--duration", "120", "--no-trajectories", "--quiet", "--out", Out("learned")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("learned");
  EXPECT_EQ(s["meta"]["policy"], "learned");
  EXPECT_EQ(s["meta"]["weights_hash"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(s["metrics"]["collisions"].get<int>(), 0);
  for (const auto& r : Merges("learned")) {
    EXPECT_EQ(r["gain_status"], "assigned");
    for (const auto& mu : r["assigned_mu"]) {
      EXPECT_GE(mu.get<double>(), 0.05);
      EXPECT_LE(mu.get<double>(), 2.0);
    }
  }
}

TEST_F(RunTest, BronxRunMergesSafelyAndRealisesTheCommands) {
  const Outcome o = RunWith({"run", "--config", Config("bronx_river_parkway"), "--policy", "fixed",
                             "--duration", "240", "--seed", "7", "--out", Out("bronx")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("bronx");
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["meta"]["seed"], 7);
  EXPECT_EQ(s["meta"]["backend"], "libtraci");
  EXPECT_NE(s["meta"]["sumo_version"].get<std::string>().find("1."), std::string::npos);
  const nlohmann::json& m = s["metrics"];
  EXPECT_GT(m["merges"].get<int>(), 3);
  EXPECT_EQ(m["collisions"].get<int>(), 0);
  EXPECT_EQ(m["teleports"].get<int>(), 0);
  EXPECT_EQ(m["unplanned_merges"].get<int>(), 0);
  EXPECT_LE(m["max_command_error"].get<double>(), kRealisedTolerance);
  EXPECT_GT(m["min_spacing_m"].get<double>(), 5.0);
  EXPECT_GE(m["min_merge_time_gap_s"].get<double>(), kMinTimeGap - kMergeGapTolerance);
  // Served demand: every merge is a ramp vehicle that entered the zone; the rest are unserved;
  // the throughput counts both roads' crossings over the simulated time.
  EXPECT_EQ(m["ramp_merged"], m["merges"]);
  EXPECT_EQ(m["ramp_entered"].get<int>(),
            m["ramp_merged"].get<int>() + m["ramp_unserved"].get<int>());
  // Every vehicle inserted on the ramp is counted once; those in the zone are among them.
  int ramp_vehicles = 0;
  for (const nlohmann::json& v : s["vehicles"]) ramp_vehicles += v["first_road"] == "ramp";
  EXPECT_EQ(m["ramp_departed"].get<int>(), ramp_vehicles);
  EXPECT_LE(m["ramp_entered"].get<int>(), m["ramp_departed"].get<int>());
  EXPECT_GE(m["merge_crossings"].get<int>(), m["merges"].get<int>());
  EXPECT_NEAR(m["throughput_vph"].get<double>(),
              3600.0 * m["merge_crossings"].get<double>() / m["simulated_s"].get<double>(), 1e-9);
  EXPECT_GE(m["ramp_delay_median_s"].get<double>(), 0.0);
  EXPECT_LE(m["ramp_delay_median_s"].get<double>(), m["ramp_delay_max_s"].get<double>());
  const auto merges = Merges("bronx");
  EXPECT_EQ(merges.size(), m["merges"].get<std::size_t>());
  for (const auto& r : merges) {
    EXPECT_TRUE(r["planned"].get<bool>());
    for (const char* key : {"gap_to_leader_s", "gap_to_follower_s"}) {
      if (!r[key].is_null()) {
        EXPECT_GE(r[key].get<double>(), kMinTimeGap - kMergeGapTolerance) << r.dump();
      }
    }
    EXPECT_FALSE(r["assigned_vehicles"].empty());
  }
  // Trajectories: main and ramp rows, positions negative before the merge point.
  // Read by the reader the plots use (which checks the version and column lines).
  bool saw_ramp = false, saw_main_after = false;
  for (const runtime::TrajectoryRow& row :
       config::ReadTrajectories((dir_ / "bronx" / "trajectories.csv").string())) {
    if (row.road == runtime::Road::kRamp) {
      saw_ramp = true;
      ASSERT_LT(row.position_m, 0.0) << row.vehicle << " at " << row.time_s;
    }
    if (row.road == runtime::Road::kMain && row.position_m > 0.0) saw_main_after = true;
  }
  EXPECT_TRUE(saw_ramp && saw_main_after);
}

// The step latency in summary.json: every percentile present, in order, none above the max,
// and the worst step named by its phase and simulation time within the run.
TEST_F(RunTest, SummaryReportsTheStepLatencyPercentilesInOrder) {
  const Outcome o =
      RunWith({"run", "--config", Config("bronx_river_parkway"), "--policy", "fixed", "--backend",
               "libsumo", "--duration", "60", "--no-trajectories", "--out", Out("latency")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("latency");
  const nlohmann::json& l = s["metrics"]["step_latency_us"];
  for (const char* key : {"p50", "p99", "p999", "max", "worst_time_s"}) {
    ASSERT_TRUE(l.contains(key) && l[key].is_number()) << key << " in " << l.dump();
  }
  EXPECT_GT(l["p50"].get<double>(), 0.0);
  EXPECT_LE(l["p50"].get<double>(), l["p99"].get<double>());
  EXPECT_LE(l["p99"].get<double>(), l["p999"].get<double>());
  EXPECT_LE(l["p999"].get<double>(), l["max"].get<double>());
  EXPECT_GT(l["worst_time_s"].get<double>(), 0.0);
  EXPECT_LE(l["worst_time_s"].get<double>(), 60.0 + 1e-9);
  const std::string phase = l["worst_phase"].get<std::string>();
  EXPECT_TRUE(phase == "simulation" || phase == "observe" || phase == "merges" ||
              phase == "planning" || phase == "control" || phase == "actuate" || phase == "outputs")
      << phase;
}

TEST_F(RunTest, SwappingTheScenarioIsAConfigChange) {
  const Outcome o =
      RunWith({"run", "--config", Config("generic_onramp"), "--policy", "fixed", "--duration",
               "240", "--no-trajectories", "--quiet", "--out", Out("generic")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("generic");
  EXPECT_EQ(s["meta"]["scenario"], "generic_onramp");
  EXPECT_NE(s["meta"]["sumocfg"].get<std::string>().find("generic_onramp.sumocfg"),
            std::string::npos);
  EXPECT_GT(s["metrics"]["merges"].get<int>(), 3);
  EXPECT_EQ(s["metrics"]["collisions"].get<int>(), 0);
  EXPECT_FALSE(fs::exists(dir_ / "generic" / "trajectories.csv"));
}

TEST_F(RunTest, LibsumoAndLibtraciGiveTheSameRun) {
  for (const char* backend : {"libtraci", "libsumo"}) {
    const Outcome o =
        RunWith({"run", "--config", Config("bronx_river_parkway"), "--policy", "fixed", "--backend",
                 backend, "--duration", "120", "--quiet", "--out", Out(backend)});
    ASSERT_EQ(o.code, kExitOk) << backend << ": " << o.err;
  }
  auto a = Merges("libtraci");
  auto b = Merges("libsumo");
  ASSERT_FALSE(a.empty());
  for (auto* list : {&a, &b}) {
    for (auto& r : *list) r.erase("policy_latency_s");
  }
  EXPECT_EQ(a, b);
  std::ifstream ta(dir_ / "libtraci" / "trajectories.csv"),
      tb(dir_ / "libsumo" / "trajectories.csv");
  std::stringstream sa, sb;
  sa << ta.rdbuf();
  sb << tb.rdbuf();
  EXPECT_EQ(sa.str(), sb.str());
}

}  // namespace
}  // namespace mergemu::cli
