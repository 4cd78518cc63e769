// `mergemu run --main-flow/--ramp-flow` against a real sumo: bad rates stop before SUMO starts
// with exit 2 naming the flag or key; a peak-demand run serves the ramp with cooperation.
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

// s: merges are planned t_min + check_margin (0.1 s) from the predicted crossings; SUMO's
// realisation differs from the model's prediction by the 0.1 s step.
constexpr double kMergeGapTolerance = 0.05;
constexpr double kMinTimeGap = 2.0;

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
  std::string Config() const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  std::string Out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(DemandRunTest, BadRatesStopBeforeSumoWithExit2NamingTheFlag) {
  struct Case {
    std::vector<std::string> flags;
    std::string named;
  };
  const std::vector<Case> cases = {
      {{"--main-flow", "0.7"}, "--main-flow"},   // Above 0.566 veh/s.
      {{"--ramp-flow", "-0.1"}, "--ramp-flow"},  // Negative.
      {{"--main-flow", "nan"}, "--main-flow"},   // Not finite.
      {{"--ramp-flow", "inf"}, "--ramp-flow"},
      {{"--main-flow", "0.3x"}, "--main-flow"},  // Not a number.
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"run", "--config", Config(), "--out", Out("bad"), "--quiet"};
    args.insert(args.end(), c.flags.begin(), c.flags.end());
    const Outcome o = RunWith(args);
    EXPECT_EQ(o.code, kExitBadInput) << c.flags[1] << ": " << o.err;
    EXPECT_NE(o.err.find(c.named), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "bad")) << "nothing may start before the check";
  }
  // The config key, named as such.
  std::ofstream(dir_ / "peak.json") << R"({"scenario": {"name": "bronx_river_parkway"},
                                          "demand": {"main_flow_vps": 0.9}})";
  const Outcome o =
      RunWith({"run", "--config", (dir_ / "peak.json").string(), "--out", Out("bad"), "--quiet"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("demand.main_flow_vps = 0.9"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("0.566"), std::string::npos) << o.err;
}

TEST_F(DemandRunTest, PeakDemandRunRecordsItsRatesAndServesTheRamp) {
  const Outcome o = RunWith({"run", "--config", Config(), "--policy", "fixed", "--duration", "240",
                             "--seed", "3", "--main-flow", "0.4", "--ramp-flow", "0.08", "--out",
                             Out("peak"), "--quiet", "--no-trajectories"});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = nlohmann::json::parse(std::ifstream(dir_ / "peak" / "summary.json"));
  EXPECT_EQ(s["demand"]["main"]["rate_vps"], 0.4);
  EXPECT_EQ(s["demand"]["ramp"]["rate_vps"], 0.08);
  std::ostringstream routes;
  routes << std::ifstream(dir_ / "peak" / "routes.rou.xml").rdbuf();
  EXPECT_NE(routes.str().find("period=\"exp(0.4)\""), std::string::npos);
  const nlohmann::json& m = s["metrics"];
  EXPECT_NEAR(m["ramp_due"].get<double>(), 0.08 * 240.0, 1e-9);
  EXPECT_EQ(m["collisions"].get<int>(), 0);
  EXPECT_EQ(m["unplanned_merges"].get<int>(), 0);
  EXPECT_GT(m["min_spacing_m"].get<double>(), 5.0);
  EXPECT_GE(m["min_merge_time_gap_s"].get<double>(), kMinTimeGap - kMergeGapTolerance);
  EXPECT_GT(m["cooperative_plans"].get<int>(), 0);  // The main road made room at least once.
  // Every ramp vehicle that entered more than 30 s before the end merged.
  EXPECT_GE(m["ramp_merged"].get<int>(), m["ramp_entered"].get<int>() - 3);
  EXPECT_GT(m["throughput_vph"].get<double>(), 0.0);
  EXPECT_FALSE(m["ramp_delay_median_s"].is_null());
}

}  // namespace
}  // namespace mergemu::cli
