// `coordinator.gain.comfort_mps2` against a real sumo: every merge's record says whether its gain
// held the merged vehicle to the comfort bound ("met"), could not ("relaxed") or had none
// ("off"), and a run without the bound says "off" throughout.
#include <unistd.h>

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

std::string Text(const fs::path& file) {
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

class ComfortRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-comfortrun-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // The shipped config with the comfort bound set; the outcome counts of merges.jsonl.
  std::map<std::string, int> Run(double comfort_mps2, const std::string& name) {
    json cfg = json::parse(
        std::ifstream(std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json"));
    cfg["coordinator"]["gain"]["comfort_mps2"] = comfort_mps2;
    const fs::path file = dir_ / (name + ".json");
    std::ofstream(file) << cfg.dump();
    const auto r = RunWith({"run", "--config", file.string(), "--policy", "optimal",
                            "--duration", "150", "--seed", "5", "--out", (dir_ / name).string(),
                            "--quiet", "--no-trajectories"});
    EXPECT_EQ(r.code, 0) << r.err;
    std::map<std::string, int> outcomes;
    for (const json& m : Lines(Text(dir_ / name / "merges.jsonl"))) {
      if (!m["assigned_vehicles"].empty()) ++outcomes[m["gain_comfort"].get<std::string>()];
    }
    return outcomes;
  }
  fs::path dir_;
};

TEST_F(ComfortRunTest, EveryGainSaysWhetherItHeldTheMergedVehicleToTheComfortBound) {
  const std::map<std::string, int> off = Run(0.0, "off");
  ASSERT_EQ(off.size(), 1u);
  EXPECT_GE(off.at("off"), 2);
  // 0.3 m/s^2 is tighter than many merges' gains keep: some are met, and nothing else is said.
  const std::map<std::string, int> held = Run(0.3, "held");
  int total = 0;
  for (const auto& [outcome, count] : held) {
    EXPECT_TRUE(outcome == "met" || outcome == "relaxed") << outcome;
    total += count;
  }
  EXPECT_EQ(total, off.at("off"));
  EXPECT_GE(held.count("met"), 1u);
}

}  // namespace
}  // namespace mergemu::cli
