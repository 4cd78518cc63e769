// `coordinator.gain.comfort_mps2` against a real sumo: every merge's record says whether its gain
// held the merged vehicle to the comfort bound ("met"), could not ("relaxed") or had none
// ("off"), and a run without the bound says "off" throughout.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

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
  // A shipped config, the gain's comfort bound set to comfort_mps2 (NaN: as shipped); the
  // outcome counts of merges.jsonl.
  std::map<std::string, int> Run(const std::string& config, double comfort_mps2,
                                 const std::string& name) {
    json cfg = json::parse(std::ifstream(std::string(MERGEMU_SOURCE_DIR) + "/config/" + config));
    if (!std::isnan(comfort_mps2)) cfg["coordinator"]["gain"]["comfort_mps2"] = comfort_mps2;
    // The network file is named relative to the shipped config's folder.
    cfg["coordinator"]["gain"]["weights"] =
        std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
    const fs::path file = dir_ / (name + ".json");
    std::ofstream(file) << cfg.dump();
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

}  // namespace
}  // namespace mergemu::cli
