// Mixed traffic and actuation lag through `mergemu run` against a real sumo: --penetration P
// controls a seeded share of the vehicles and leaves the rest to SUMO's car-following model;
// with P = 1 and no lag the run is the default run byte for byte; bad values stop before SUMO
// starts with the flag or JSON path named.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"
#include "mergemu/runtime/mixed_traffic.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

class MixedTrafficTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-mixed-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A 60 s fixed-gain run of the Bronx scenario with `extra` flags, into dir_/name.
  Outcome Run(const std::string& name, std::vector<std::string> extra) {
    std::vector<std::string> argv{"run", "--config", Bronx(), "--policy", "fixed", "--duration",
                                  "60",  "--seed",   "7",     "--quiet",  "--out", Out(name)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return RunWith(argv);
  }
  std::string Out(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Bronx() {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  static std::string Text(const fs::path& file) {
    std::ostringstream text;
    text << std::ifstream(file).rdbuf();
    return text.str();
  }
  nlohmann::json Summary(const std::string& name) const {
    return testing::ReadSummary(dir_ / name / "summary.json");
  }
  std::string WriteConfig(const std::string& name, const nlohmann::json& loop) const {
    nlohmann::json config = nlohmann::json::parse(std::ifstream(Bronx()));
    for (const auto& [key, value] : loop.items()) config["loop"][key] = value;
    const fs::path file = dir_ / (name + ".json");
    std::ofstream(file) << config.dump(1);
    return file.string();
  }
  fs::path dir_;
};

TEST_F(MixedTrafficTest, BadValuesStopBeforeSumoStartsNamingTheFlagOrPath) {
  const Outcome flag = Run("bad_flag", {"--penetration", "1.5"});
  EXPECT_EQ(flag.code, kExitBadInput) << flag.err;
  // The flag and its key (loop.penetration, "a share in [0, 1]") say the same.
  EXPECT_EQ(
      flag.err,
      "mergemu run: --penetration = 1.5: expected a share in [0, 1] (see mergemu run --help)\n");
  const Outcome lag = RunWith({"run", "--config", WriteConfig("lag", {{"actuation_lag_s", -0.5}}),
                               "--policy", "fixed", "--out", Out("bad_lag")});
  EXPECT_EQ(lag.code, kExitBadInput) << lag.err;
  EXPECT_NE(lag.err.find("loop.actuation_lag_s = -0.5"), std::string::npos) << lag.err;
  EXPECT_FALSE(fs::exists(dir_ / "bad_flag" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "bad_lag" / "summary.json"));
}

TEST_F(MixedTrafficTest, DefaultsLeaveTheRunUnchanged) {
  ASSERT_EQ(Run("default", {}).code, kExitOk);
  const Outcome off = RunWith(
      {"run", "--config", WriteConfig("off", {{"penetration", 1.0}, {"actuation_lag_s", 0.0}}),
       "--policy", "fixed", "--duration", "60", "--seed", "7", "--quiet", "--out", Out("off")});
  ASSERT_EQ(off.code, kExitOk) << off.err;
  const std::string a = Text(dir_ / "default" / "trajectories.csv");
  EXPECT_GT(a.size(), 10000u);
  EXPECT_EQ(a, Text(dir_ / "off" / "trajectories.csv"));
  EXPECT_EQ(Text(dir_ / "default" / "merges.jsonl"), Text(dir_ / "off" / "merges.jsonl"));
  const nlohmann::json m = Summary("default")["metrics"];
  EXPECT_EQ(m["uncontrolled_vehicles"], 0);
  EXPECT_EQ(m["controlled_vehicles"], m["vehicles_seen"]);
}

TEST_F(MixedTrafficTest, HalfPenetrationLeavesTheDrawnVehiclesToSumo) {
  const Outcome o = Run("half", {"--penetration", "0.5"});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("half");
  const nlohmann::json& m = s["metrics"];
  EXPECT_TRUE(s["complete"].get<bool>());
  EXPECT_EQ(s["meta"]["config"]["loop"]["penetration"], 0.5);
  const int controlled = m["controlled_vehicles"], uncontrolled = m["uncontrolled_vehicles"];
  EXPECT_EQ(controlled + uncontrolled, m["vehicles_seen"].get<int>());
  EXPECT_GT(controlled, 0);
  EXPECT_GT(uncontrolled, 0);
  // Commands outside the bounds (mixed traffic is not safe yet: docs/daemon.md) are said on the
  // terminal even with --quiet, with the summary's count; a run without any says nothing.
  const int outside = m["accel_bound_violations"];
  const std::string warning = "mergemu run: warning: " + std::to_string(outside) +
                              " commanded accelerations outside the coordinator's bounds (worst ";
  if (outside > 0) {
    EXPECT_EQ(o.err.rfind(warning, 0), 0U) << o.err;
  } else {
    EXPECT_EQ(o.err, "") << o.err;
  }
  // Every row's vehicle is commanded exactly when the seed's draw controls it.
  std::set<std::string> commanded, left;
  for (const runtime::TrajectoryRow& row :
       config::ReadTrajectories((dir_ / "half" / "trajectories.csv").string())) {
    const bool drawn = runtime::DrawnControlled(0.5, 7, row.vehicle);
    if (!drawn) {
      // No command, no gain.
      EXPECT_TRUE(std::isnan(row.accel_cmd_mps2) && std::isnan(row.mu))
          << row.vehicle << " at " << row.time_s;
      left.insert(row.vehicle);
    } else if (!std::isnan(row.accel_cmd_mps2)) {
      commanded.insert(row.vehicle);
    }
  }
  EXPECT_FALSE(commanded.empty());
  EXPECT_FALSE(left.empty());
}

TEST_F(MixedTrafficTest, AnActuationLagRunsAndIsRecorded) {
  const Outcome o =
      RunWith({"run", "--config", WriteConfig("lagged", {{"actuation_lag_s", 0.5}}), "--policy",
               "fixed", "--duration", "60", "--seed", "7", "--quiet", "--out", Out("lagged")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("lagged");
  EXPECT_EQ(s["meta"]["config"]["loop"]["actuation_lag_s"], 0.5);
  EXPECT_GT(s["metrics"]["merges"].get<int>(), 0);
  // The lag changes what is commanded: not the default run's trajectories.
  ASSERT_EQ(Run("default", {}).code, kExitOk);
  EXPECT_NE(Text(dir_ / "lagged" / "trajectories.csv"),
            Text(dir_ / "default" / "trajectories.csv"));
}

}  // namespace
}  // namespace mergemu::cli
