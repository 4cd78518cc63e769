// `mergemu run --main-flow/--ramp-flow` against a real sumo: the run's own route file carries the
// rates, SUMO inserts at that rate, the summary records the demand beside the served figures,
// and the same seed and rates give the same run.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"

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
    return json::parse(std::ifstream(dir_ / out / "summary.json"));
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

}  // namespace
}  // namespace mergemu::cli
