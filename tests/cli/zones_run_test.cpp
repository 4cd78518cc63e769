// `mergemu run --record-zones FILE` against a real sumo: one zone line per merge whose gain was
// assigned, the same vehicles and gain as merges.jsonl, states inside the model's state space;
// and `mergemu dataset --from` labels that file.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::cli {
namespace {

using nlohmann::json;
using testing::Lines;
using testing::RunWith;
namespace fs = std::filesystem;

constexpr int kExitBadInput = 2;

std::string Text(const fs::path& file) {
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

class ZonesRunTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-zonesrun-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  testing::Outcome Run(const std::string& zones) {
    return RunWith(
        {"run", "--config", std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json",
         "--policy", "fixed", "--mu", "0.5", "--duration", "150", "--seed", "5", "--out",
         (dir_ / "run").string(), "--quiet", "--no-trajectories", "--record-zones", zones});
  }
  fs::path dir_;
};

TEST_F(ZonesRunTest, AZonesFileInAMissingFolderStopsBeforeSumoStarts) {
  const auto r = Run((dir_ / "missing" / "zones.jsonl").string());
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("--record-zones"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "run" / "summary.json"));
}

TEST_F(ZonesRunTest, EveryAssignedGainHasItsZoneAndTheZonesLabel) {
  const fs::path zones = dir_ / "zones.jsonl";
  const auto r = Run(zones.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::vector<json> lines = Lines(Text(zones));
  ASSERT_GE(lines.size(), 2u);
  EXPECT_EQ(lines[0]["mergemu_zones"], 1);
  EXPECT_EQ(lines[0]["seed"], 5);
  EXPECT_TRUE(lines[0]["complete"].get<bool>());
  // The merges whose gain was assigned, by merged vehicle.
  std::map<std::string, json> assigned;
  for (const json& m : Lines(Text(dir_ / "run" / "merges.jsonl"))) {
    if (!m["assigned_vehicles"].empty()) assigned[m["vehicle"].get<std::string>()] = m;
  }
  ASSERT_EQ(lines.size() - 1, assigned.size());
  const model::ControllerParams p;
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const json& z = lines[k];
    const json& m = assigned.at(z["merged_vehicle"].get<std::string>());
    EXPECT_EQ(z["vehicles"], m["assigned_vehicles"]);
    EXPECT_DOUBLE_EQ(z["mu"].get<double>(), 0.5);
    const auto& x = z["position_m"];
    const auto& v = z["speed_mps"];
    ASSERT_EQ(x.size(), v.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      EXPECT_GE(v[i].get<double>(), 0.0);
      EXPECT_LE(v[i].get<double>(), p.max_speed_mps);
      if (i > 0) {
        EXPECT_GT(x[i - 1].get<double>() - x[i].get<double>(), p.min_spacing_m);
      }
    }
  }
  const fs::path data = dir_ / "on_policy.jsonl";
  const auto d = RunWith({"dataset", "--from", zones.string(), "--out", data.string()});
  ASSERT_EQ(d.code, 0) << d.err;
  const std::vector<json> records = Lines(Text(data));
  ASSERT_EQ(records.size(), lines.size());  // The recipe, then one record per zone.
  for (std::size_t k = 1; k < records.size(); ++k) {
    EXPECT_EQ(records[k]["positions"].size(), lines[k]["position_m"].size());
    EXPECT_GE(records[k]["mu_star"].get<double>(), 0.05);
    EXPECT_LE(records[k]["mu_star"].get<double>(), 2.0);
  }
}

}  // namespace
}  // namespace mergemu::cli
