// Mixed traffic and actuation lag through `mergemu run` against a real sumo: --penetration P
// controls a seeded share of the vehicles and leaves the rest to SUMO's car-following model;
// with P = 1 and no lag the run is the default run byte for byte; bad values stop before SUMO
// starts with the flag or JSON path named; a command delay of k steps sends each command k steps
// late.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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

TEST_F(MixedTrafficTest, BadCommandDelaysStopBeforeSumoStartsNamingTheFlagOrPath) {
  // The flag and its key say the same: a whole number of steps in [0, 1000].
  for (const std::string text : {"-1", "2.5", "1001", "99999999999999999999", "three"}) {
    const Outcome o = Run("bad_delay_flag", {"--command-delay", text});
    EXPECT_EQ(o.code, kExitBadInput) << text;
    EXPECT_EQ(o.err, "mergemu run: --command-delay = " + text +
                         ": expected an integer in [0, 1000] (see mergemu run --help)\n");
  }
  const std::vector<std::pair<nlohmann::json, std::string>> keys{
      {-1, "loop.command_delay_steps = -1: expected an integer in [0, 1000]"},
      {1001, "loop.command_delay_steps = 1001: expected an integer in [0, 1000]"},
      {2.5, "loop.command_delay_steps = 2.5: expected an integer"},
      {1e12, "loop.command_delay_steps = 1000000000000: expected an integer that fits"},
      {"3", "loop.command_delay_steps"}};
  for (const auto& [value, message] : keys) {
    const Outcome o =
        RunWith({"run", "--config", WriteConfig("delay", {{"command_delay_steps", value}}),
                 "--policy", "fixed", "--out", Out("bad_delay_key")});
    EXPECT_EQ(o.code, kExitBadInput) << value;
    EXPECT_NE(o.err.find(message), std::string::npos) << o.err;
    EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;  // One line.
  }
  EXPECT_FALSE(fs::exists(dir_ / "bad_delay_flag" / "summary.json"));
  EXPECT_FALSE(fs::exists(dir_ / "bad_delay_key" / "summary.json"));
}

TEST_F(MixedTrafficTest, DefaultsLeaveTheRunUnchanged) {
  ASSERT_EQ(Run("default", {}).code, kExitOk);
  const Outcome off = RunWith(
      {"run", "--config",
       WriteConfig("off",
                   {{"penetration", 1.0}, {"actuation_lag_s", 0.0}, {"command_delay_steps", 0}}),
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
  // Commands outside the bounds (emergency braking the guards ask for: docs/daemon.md) are said
  // on the terminal even with --quiet, with the summary's count; a run without any says nothing.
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

TEST_F(MixedTrafficTest, AtEveryShareTheCommandsStayPhysicalAndNothingCollides) {
  // Ten simulated minutes on libsumo at each share, on seeds where the seed's laws alone (with
  // the two guards of before) collided or sent commands of hundreds of m/s^2 (docs/daemon.md,
  // "Mixed traffic"): no collision, and every command in [loop.fallback_decel_mps2, u_max].
  const std::pair<const char*, const char*> cases[] = {{"0.25", "3"}, {"0.25", "11"},
                                                       {"0.5", "12"}, {"0.75", "8"}};
  for (const auto& [share, seed] : cases) {
    const std::string name = std::string("p") + share + "_s" + seed;
    const Outcome o = RunWith({"run", "--config", Bronx(), "--backend", "libsumo", "--policy",
                               "fixed", "--duration", "600", "--seed", seed, "--penetration",
                               share, "--quiet", "--no-trajectories", "--out", Out(name)});
    ASSERT_EQ(o.code, kExitOk) << name << ": " << o.err;
    const nlohmann::json summary = Summary(name);
    const nlohmann::json& m = summary["metrics"];
    EXPECT_EQ(m["collisions"], 0) << name;
    EXPECT_GT(m["uncontrolled_vehicles"].get<int>(), 0) << name;
    if (m["accel_bound_violations"].get<int>() > 0) {
      const double worst = m["accel_bound_worst"];
      EXPECT_GE(worst, -9.0) << name;  // loop.fallback_decel_mps2's default.
      EXPECT_LT(worst, -4.0) << name;  // Only braking beyond u_min, none above u_max.
    }
  }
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

// Each vehicle's rows in time order.
std::map<std::string, std::vector<runtime::TrajectoryRow>> ByVehicle(const fs::path& csv) {
  std::map<std::string, std::vector<runtime::TrajectoryRow>> rows;
  for (runtime::TrajectoryRow& row : config::ReadTrajectories(csv.string())) {
    rows[row.vehicle].push_back(std::move(row));
  }
  return rows;
}

TEST_F(MixedTrafficTest, ACommandDelayOfKStepsShiftsTheRealisedCommandsByK) {
  constexpr std::size_t kDelay = 3;
  constexpr double kStep = 0.1;           // s: the Bronx scenario's.
  constexpr double kCsvTolerance = 1e-6;  // m/s^2: nine digits in trajectories.csv.
  ASSERT_EQ(Run("default", {}).code, kExitOk);
  const Outcome o = Run("delayed", {"--command-delay", std::to_string(kDelay)});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json s = Summary("delayed");
  EXPECT_EQ(s["meta"]["config"]["loop"]["command_delay_steps"], kDelay);
  // SUMO realises what is sent, the late command: the delay is the loop's, not SUMO's.
  EXPECT_LE(s["metrics"]["max_command_error"].get<double>(), kCsvTolerance);
  const auto delayed = ByVehicle(dir_ / "delayed" / "trajectories.csv");
  const auto plain = ByVehicle(dir_ / "default" / "trajectories.csv");
  // A vehicle entering on the main road is controlled from its first row (its gain is set) and
  // commanded from its (k+1)-th: its first k commands are in the line, SUMO drives it meanwhile.
  int entered = 0;
  for (const auto& [id, rows] : delayed) {
    if (rows.front().road != runtime::Road::kMain || rows.size() <= kDelay) continue;
    ++entered;
    EXPECT_FALSE(std::isnan(rows.front().mu)) << id;
    for (std::size_t k = 0; k < kDelay; ++k) EXPECT_TRUE(std::isnan(rows[k].accel_cmd_mps2)) << id;
    EXPECT_FALSE(std::isnan(rows[kDelay].accel_cmd_mps2)) << id;
    EXPECT_FALSE(std::isnan(plain.at(id).front().accel_cmd_mps2)) << id;  // At once without.
  }
  EXPECT_GT(entered, 3);
  // The run's first command is issued at the same state in both runs (nothing was commanded
  // before it): the delayed run sends it k steps later, and SUMO realises it over that step.
  const runtime::TrajectoryRow* first = nullptr;
  for (const auto& [id, rows] : plain) {
    for (const runtime::TrajectoryRow& r : rows) {
      if (std::isnan(r.accel_cmd_mps2)) continue;
      if (first == nullptr || r.time_s < first->time_s) first = &r;
      break;
    }
  }
  ASSERT_NE(first, nullptr);
  const std::vector<runtime::TrajectoryRow>& late = delayed.at(first->vehicle);
  std::size_t k = 0;
  while (k < late.size() && late[k].time_s < first->time_s + kDelay * kStep - 1e-6) ++k;
  ASSERT_LT(k + 1, late.size());
  EXPECT_NEAR(late[k].time_s, first->time_s + kDelay * kStep, 1e-6);
  EXPECT_NEAR(late[k].accel_cmd_mps2, first->accel_cmd_mps2, kCsvTolerance);
  EXPECT_NEAR((late[k + 1].speed_mps - late[k].speed_mps) / kStep, first->accel_cmd_mps2,
              1e-4);  // Speeds to nine digits over a 0.1 s step.
}

}  // namespace
}  // namespace mergemu::cli
