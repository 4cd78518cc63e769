// `mergemu run --main-flow/--ramp-flow` against a real sumo: the run's own route file carries the
// rates, SUMO inserts at that rate, the summary records the demand beside the served figures,
// and the same seed and rates give the same run.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/runs_csv.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kDuration = 240.0;  // s.
constexpr double kMainRate = 0.4;    // veh/s, peak.
constexpr double kRampRate = 0.08;   // veh/s.
constexpr double kExact = 1e-9;
// Poisson counts over the run: within 4 standard deviations of the mean (about 1 in 16,000
// draws falls outside; the seed is fixed, so the test is deterministic).
constexpr double kPoissonSigmas = 4.0;

std::string Text(const fs::path& file) {
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

class DemandRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-demand-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  Outcome Run(const std::string& out, double duration_s) {
    return RunWith({"run", "--config",
                    std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json",
                    "--policy", "fixed", "--duration", std::to_string(duration_s), "--seed", "3",
                    "--main-flow", "0.4", "--ramp-flow", "0.08", "--out", (dir_ / out).string(),
                    "--quiet", "--no-trajectories"});
  }
  json Summary(const std::string& out) const {
    return testing::ReadSummary(dir_ / out / "summary.json");
  }
  fs::path dir_;
};

TEST_F(DemandRunTest, PeakDemandRunsFromItsOwnRouteFileAndRecordsTheDemand) {
  const fs::path scenario_routes =
      fs::path(MERGEMU_SCENARIO_DIR) / "bronx_river_parkway" / "bronx_river_parkway.rou.xml";
  const std::string scenario_before = Text(scenario_routes);
  const Outcome o = Run("peak", kDuration);
  ASSERT_EQ(o.code, kExitOk) << o.err;
  EXPECT_EQ(Text(scenario_routes), scenario_before) << "the scenario's folder is only read";
  const std::string routes = Text(dir_ / "peak" / "routes.rou.xml");
  EXPECT_NE(routes.find("period=\"exp(0.4)\""), std::string::npos) << routes;
  EXPECT_NE(routes.find("period=\"exp(0.08)\""), std::string::npos) << routes;

  const json s = Summary("peak");
  EXPECT_EQ(s["meta"]["config"]["demand"]["main_flow_vps"], kMainRate);  // The config echo.
  EXPECT_EQ(s["demand"]["main"]["rate_vps"], kMainRate);
  EXPECT_EQ(s["demand"]["rewritten"], true);
  const json& m = s["metrics"];
  EXPECT_EQ(m["main_flow_vps"], kMainRate);
  EXPECT_EQ(m["ramp_flow_vps"], kRampRate);
  EXPECT_NEAR(m["ramp_due"].get<double>(), kRampRate * kDuration, kExact);
  EXPECT_NEAR(m["main_due"].get<double>(), kMainRate * kDuration, kExact);
  EXPECT_NEAR(m["ramp_served_fraction"].get<double>(),
              m["ramp_merged"].get<double>() / m["ramp_due"].get<double>(), kExact);
  // SUMO inserted at the configured rate, not the scenario's 0.2 (48 +- 7 in 240 s).
  int main_vehicles = 0;
  for (const json& v : s["vehicles"]) main_vehicles += v["first_road"] == "main" ? 1 : 0;
  const double due = kMainRate * kDuration;
  EXPECT_NEAR(main_vehicles, due, kPoissonSigmas * std::sqrt(due)) << main_vehicles;
  // The served figures' identities at this demand.
  EXPECT_EQ(m["ramp_merged"].get<int>() + m["ramp_unserved"].get<int>(),
            m["ramp_entered"].get<int>());
  EXPECT_LE(m["ramp_entered"].get<double>(),
            m["ramp_due"].get<double>() + kPoissonSigmas * std::sqrt(kRampRate * kDuration));
  EXPECT_GT(m["throughput_vph"].get<double>(), 0.0);
  EXPECT_EQ(m["collisions"].get<int>(), 0);
}

TEST_F(DemandRunTest, TheSameSeedAndRatesGiveTheSameRun) {
  ASSERT_EQ(Run("a", 60.0).code, kExitOk);
  ASSERT_EQ(Run("b", 60.0).code, kExitOk);
  EXPECT_EQ(Text(dir_ / "a" / "merges.jsonl"), Text(dir_ / "b" / "merges.jsonl"));
  EXPECT_EQ(Summary("a")["vehicles"], Summary("b")["vehicles"]);
}

// Two batches of one config at two demand levels (distinct seeds) merge into one report whose
// demand figure has a row per run at its level; the batch table carries the demand and the
// served figures.
TEST_F(DemandRunTest, BatchesAtTwoDemandLevelsMergeIntoTheDemandFigure) {
  ::setenv("MERGEMU_BINARY", MERGEMU_BINARY, 1);
  const std::string config = std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  const auto batch = [&](const std::string& out, const std::string& seeds,
                         std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "batch",      "--config",    config,       "--seeds", seeds,
        "--policies", "fixed:0.5",   "--duration", "60",      "--jobs",
        "2",          "--resamples", "100",        "--out",   (dir_ / out).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunWith(args);
  };
  ASSERT_EQ(batch("sparse", "1-2", {}).code, kExitOk);
  ASSERT_EQ(batch("peak", "101-102", {"--main-flow", "0.4", "--ramp-flow", "0.1"}).code, kExitOk);
  const json peak = json::parse(std::ifstream(dir_ / "peak" / "comparison.json"));
  EXPECT_EQ(peak["meta"]["main_flow_vps"], kMainRate);
  EXPECT_EQ(peak["meta"]["ramp_flow_vps"], 0.1);
  EXPECT_NEAR(peak["metrics"]["ramp_due"]["per_policy"]["fixed:0.5"]["mean"].get<double>(),
              0.1 * 60.0, kExact);
  const std::vector<std::string> columns =
      config::ReadRunsCsv((dir_ / "peak" / "runs.csv").string()).metrics;
  for (const char* column : {"main_flow_vps", "ramp_due", "ramp_delay_median_s", "throughput_vph",
                             "ramp_served_fraction"}) {
    EXPECT_NE(std::find(columns.begin(), columns.end(), column), columns.end()) << column;
  }

  const Outcome r = RunWith({"report", (dir_ / "sparse").string(), (dir_ / "peak").string(),
                             "--out", (dir_ / "sweep").string(), "--resamples", "100"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  std::istringstream data(Text(dir_ / "sweep" / "plots" / "demand.dat"));
  std::map<double, int> runs_at;  // main_flow_vps -> rows
  for (std::string line; std::getline(data, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cells(line);
    int policy = 0;
    int seed = 0;
    double flow = 0.0;
    cells >> policy >> seed >> flow;
    ++runs_at[flow];
    EXPECT_EQ(flow, seed > 100 ? kMainRate : 0.2) << line;
  }
  EXPECT_EQ(runs_at, (std::map<double, int>{{0.2, 2}, {kMainRate, 2}}));
  EXPECT_NE(Text(dir_ / "sweep" / "report.md").find("plots/demand.png"), std::string::npos);
  EXPECT_GT(fs::file_size(dir_ / "sweep" / "plots" / "demand.png"), 0u);
}

// The shipped peak preset (config/bronx_river_parkway_peak.json: 0.4 main-road vehicles per
// second, cooperation on) against the same demand with the seed's coordinator alone, same seed:
// the main road makes room, so more of the ramp merges and sooner, with no collision, every merge
// t_min from its neighbours and spacing above L.
TEST_F(DemandRunTest, PeakPresetServesMoreOfTheRampSoonerWithoutACollision) {
  const std::string common = std::string(MERGEMU_SOURCE_DIR) + "/config/";
  const auto run = [&](const std::string& config, const std::string& out) {
    return RunWith({"run", "--config", common + config, "--policy", "fixed", "--duration", "240",
                    "--seed", "3", "--main-flow", "0.4", "--ramp-flow", "0.08", "--out",
                    (dir_ / out).string(), "--quiet", "--no-trajectories"});
  };
  const Outcome with = run("bronx_river_parkway_peak.json", "with");
  ASSERT_EQ(with.code, kExitOk) << with.err;
  const Outcome alone = run("bronx_river_parkway.json", "alone");
  ASSERT_EQ(alone.code, kExitOk) << alone.err;
  const json a = Summary("with")["metrics"];
  const json b = Summary("alone")["metrics"];
  EXPECT_EQ(Summary("with")["meta"]["config"]["demand"]["main_flow_vps"], kMainRate);
  EXPECT_GT(a["cooperative_plans"].get<int>(), 0);
  EXPECT_EQ(b["cooperative_plans"].get<int>(), 0);
  EXPECT_GT(a["ramp_merged"].get<int>(), b["ramp_merged"].get<int>());
  EXPECT_LT(a["ramp_delay_median_s"].get<double>(), b["ramp_delay_median_s"].get<double>());
  EXPECT_EQ(a["collisions"].get<int>(), 0);
  constexpr double kGapTolerance = 1e-3;  // s: crossings are interpolated within a 0.1 s step.
  EXPECT_GE(a["min_merge_time_gap_s"].get<double>(), 2.0 - kGapTolerance);
  EXPECT_GT(a["min_spacing_m"].get<double>(), 5.0);  // L.
}

TEST_F(DemandRunTest, AtPeakTheGainPoliciesSeeThePlannedRampVehiclesAndTheLoopsCuts) {
  // The peak preset (cooperation on, optimizer.infeasible_rule = cut_loop) with the optimal
  // policy: zones hold planned ramp vehicles that get no gain there, every zone stays in the
  // state space, and where no gain meets the bounds the cut loop's minimiser is the answer (in
  // this run from 400 s on, when the ramp queue has grown).
  const fs::path zones = dir_ / "zones.jsonl";
  const Outcome r = RunWith(
      {"run", "--config", std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway_peak.json",
       "--policy", "optimal", "--duration", "600", "--seed", "3", "--out", (dir_ / "run").string(),
       "--record-zones", zones.string(), "--quiet", "--no-trajectories"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  std::map<std::string, json> merges;
  int cut_answers = 0;
  std::istringstream ml(Text(dir_ / "run" / "merges.jsonl"));
  for (std::string line; std::getline(ml, line);) {
    const json m = json::parse(line);
    merges[m["vehicle"].get<std::string>()] = m;
    if (m["gain_message"].get<std::string>().find("cut at the bounds") != std::string::npos) {
      ++cut_answers;
    }
  }
  const model::ControllerParams p;
  int planned_members = 0;
  std::istringstream zl(Text(zones));
  std::string line;
  std::getline(zl, line);  // The header.
  for (; std::getline(zl, line);) {
    const json z = json::parse(line);
    const json& m = merges.at(z["merged_vehicle"].get<std::string>());
    const auto& assigned = m["assigned_vehicles"];
    const auto& x = z["position_m"];
    ASSERT_EQ(z["vehicles"].size(), x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      const std::string id = z["vehicles"][i].get<std::string>();
      const bool given = std::find(assigned.begin(), assigned.end(), id) != assigned.end();
      if (!given) {
        ++planned_members;
        EXPECT_EQ(id.rfind("ramp", 0), 0u) << id;  // Only a ramp vehicle goes without a gain.
      }
      EXPECT_GE(z["speed_mps"][i].get<double>(), 0.0);
      EXPECT_LE(z["speed_mps"][i].get<double>(), p.max_speed_mps);
      if (i > 0) {
        EXPECT_GT(x[i - 1].get<double>() - x[i].get<double>(), p.min_spacing_m);
      }
    }
  }
  EXPECT_GT(planned_members, 0);
  EXPECT_GT(cut_answers, 0);
  EXPECT_EQ(Summary("run")["metrics"]["collisions"].get<int>(), 0);
}

}  // namespace
}  // namespace mergemu::cli
