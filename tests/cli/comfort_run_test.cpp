// `coordinator.gain.comfort_mps2` against a real sumo: every merge's record says whether its gain
// held the merged vehicle to the comfort bound ("met"), could not ("relaxed") or had none
// ("off"), and a run without the bound says "off" throughout. And
// `coordinator.cooperation.merge_comfort_mps2`: no merged vehicle accelerates above it.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace mergemu::cli {
namespace {

using nlohmann::json;
using testing::Lines;
using testing::RunWith;
namespace fs = std::filesystem;

class ComfortRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = testing::FreshTestDir("mergemu-comfortrun");
  }
  void TearDown() override { fs::remove_all(dir_); }
  // A shipped config, as JSON.
  static json Shipped(const std::string& config) {
    return json::parse(std::ifstream(std::string(MERGEMU_SOURCE_DIR) + "/config/" + config));
  }
  // cfg written into the test folder as name.json; its path.
  fs::path Write(const json& cfg, const std::string& name) const {
    const fs::path file = dir_ / (name + ".json");
    std::ofstream(file) << cfg.dump();
    return file;
  }
  // A shipped config, the gain's comfort bound set to comfort_mps2 (NaN: as shipped); the
  // outcome counts of merges.jsonl.
  std::map<std::string, int> Run(const std::string& config, double comfort_mps2,
                                 const std::string& name) {
    json cfg = Shipped(config);
    if (!std::isnan(comfort_mps2)) cfg["coordinator"]["gain"]["comfort_mps2"] = comfort_mps2;
    // The network file is named relative to the shipped config's folder.
    cfg["coordinator"]["gain"]["weights"] =
        std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
    const fs::path file = Write(cfg, name);
    const auto r = RunWith({"run", "--config", file.string(), "--policy", "optimal",
                            "--duration", "150", "--seed", "5", "--out", (dir_ / name).string(),
                            "--quiet", "--no-trajectories"});
    EXPECT_EQ(r.code, 0) << r.err;
    const json summary = json::parse(testing::ReadText(dir_ / name / "summary.json"));
    EXPECT_EQ(summary["metrics"]["collisions"], 0) << name;
    std::map<std::string, int> outcomes;
    for (const json& m : Lines(testing::ReadText(dir_ / name / "merges.jsonl"))) {
      if (!m["assigned_vehicles"].empty()) ++outcomes[m["gain_comfort"].get<std::string>()];
    }
    return outcomes;
  }
  fs::path dir_;
};

TEST_F(ComfortRunTest, EveryGainSaysWhetherItHeldTheMergedVehicleToTheComfortBound) {
  const std::map<std::string, int> off = Run("bronx_river_parkway.json", 0.0, "off");
  ASSERT_EQ(off.size(), 1u);
  EXPECT_GE(off.at("off"), 2);
  // 0.3 m/s^2 is tighter than many merges' gains keep: some are met, and nothing else is said.
  const std::map<std::string, int> held = Run("bronx_river_parkway.json", 0.3, "held");
  int total = 0;
  for (const auto& [outcome, count] : held) {
    EXPECT_TRUE(outcome == "met" || outcome == "relaxed") << outcome;
    total += count;
  }
  EXPECT_EQ(total, off.at("off"));
  EXPECT_GE(held.count("met"), 1u);
}

// The shipped comfort preset (cooperation with the merge's comfort and the gain's) runs clean,
// and its gains say how they met the merged vehicle's bound.
TEST_F(ComfortRunTest, TheComfortPresetRunsAndEveryGainSaysHowItMetTheBound) {
  const std::map<std::string, int> held =
      Run("bronx_river_parkway_comfort.json", std::nan(""), "preset");
  int total = 0;
  for (const auto& [outcome, count] : held) {
    EXPECT_TRUE(outcome == "met" || outcome == "relaxed") << outcome;
    total += count;
  }
  EXPECT_GE(total, 2);
  EXPECT_GE(held.count("met"), 1u);
}

// The peak preset under fixed 0.5 at busy demand: ramp vehicles merge at the seed's drawn
// terminal speeds, many below v*, and the return to v* at k (v* - v_f) asks more than 2 m/s^2
// of them. With the merge's comfort at 2 m/s^2 none accelerates above it after its merge (SUMO's
// reported accelerations).
TEST_F(ComfortRunTest, WithTheMergesComfortNoMergedVehicleAcceleratesAboveIt) {
  constexpr double kSumoArithmetic = 1e-6;  // SUMO's (v' - v) / dt of a speed it was sent (m/s^2).
  const auto max_accels = [&](double comfort_mps2, const std::string& name) {
    json cfg = Shipped("bronx_river_parkway_peak.json");
    cfg["coordinator"]["cooperation"]["merge_comfort_mps2"] = comfort_mps2;
    const fs::path file = Write(cfg, name);
    const auto r = RunWith({"run", "--config", file.string(), "--policy", "fixed", "--mu", "0.5",
                            "--main-flow", "0.4", "--duration", "200", "--seed", "5", "--out",
                            (dir_ / name).string(), "--quiet", "--no-trajectories"});
    EXPECT_EQ(r.code, 0) << r.err;
    std::vector<double> out;
    for (const json& m : Lines(testing::ReadText(dir_ / name / "merges.jsonl"))) {
      if (m["max_accel_after_mps2"].is_number()) out.push_back(m["max_accel_after_mps2"]);
    }
    return out;
  };
  const std::vector<double> uncut = max_accels(0.0, "uncut");
  ASSERT_GE(uncut.size(), 3u);
  EXPECT_GT(*std::max_element(uncut.begin(), uncut.end()), 2.0 + 0.1);
  const std::vector<double> cut = max_accels(2.0, "cut");
  ASSERT_GE(cut.size(), 3u);
  for (double a : cut) EXPECT_LE(a, 2.0 + kSumoArithmetic);
}

}  // namespace
}  // namespace mergemu::cli
