// `mergemu dataset --from FILE...`: recorded zones labelled by the optimiser, as drawn ones are;
// bad inputs named by flag, file, line and key.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/model/optimizer.hpp"

namespace mergemu::cli {
namespace {

using nlohmann::json;
using testing::Lines;
using testing::RunWith;
namespace fs = std::filesystem;

constexpr int kExitBadInput = 2;

json Header() {
  return {{"mergemu_zones", 1}, {"scenario", "bronx_river_parkway"},
          {"seed", 4},          {"policy", "fixed:0.5"},
          {"complete", true},   {"controller", config::ToJson(model::ControllerParams{})}};
}

json Zone(std::vector<double> x, std::vector<double> v) {
  return {{"scenario", "bronx_river_parkway"},
          {"seed", 4},
          {"time_s", 10.0},
          {"merged_vehicle", "ramp.0"},
          {"vehicles", json::array()},
          {"position_m", x},
          {"speed_mps", v},
          {"policy", "fixed:0.5"},
          {"mu", 0.5}};
}

class DatasetFromTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mergemu-dsfrom-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::vector<json>& lines) const {
    const fs::path file = dir_ / name;
    std::ofstream out(file);
    for (const json& j : lines) out << j.dump() << "\n";
    return file.string();
  }
  fs::path dir_;
};

TEST_F(DatasetFromTest, ADrawFlagBesideFromIsRefused) {
  const std::string zones = Write("z.jsonl", {Header(), Zone({0.0, -30.0}, {30.0, 29.0})});
  const auto r = RunWith(
      {"dataset", "--from", zones, "--samples", "10", "--out", (dir_ / "d.jsonl").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("--samples"), std::string::npos) << r.err;
}

TEST_F(DatasetFromTest, ZonesOfDifferentSizesNeedJsonLinesOut) {
  const std::string zones = Write("z.jsonl", {Header(), Zone({0.0, -30.0}, {30.0, 29.0}),
                                              Zone({5.0, -25.0, -60.0}, {30.0, 29.0, 31.0})});
  const auto r = RunWith({"dataset", "--from", zones, "--out", (dir_ / "d.csv").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "d.csv"));
}

TEST_F(DatasetFromTest, AMalformedZoneInTheSecondFileNamesThatFileAndLine) {
  const std::string good = Write("a.jsonl", {Header(), Zone({0.0, -30.0}, {30.0, 29.0})});
  const std::string bad = Write(
      "b.jsonl", {Header(), Zone({0.0, -30.0}, {30.0, 29.0}), Zone({0.0, -2.0}, {30.0, 29.0})});
  const auto r =
      RunWith({"dataset", "--from", good + "," + bad, "--out", (dir_ / "d.jsonl").string()});
  EXPECT_EQ(r.code, kExitBadInput);
  EXPECT_NE(r.err.find(bad + ":3 position_m[1]"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "d.jsonl"));
}

TEST_F(DatasetFromTest, RecordedZonesAreLabelledAsTheOptimiserLabelsThem) {
  const std::vector<json> zones = {Zone({40.0, 12.0, -30.0}, {30.0, 26.5, 29.0}),
                                   Zone({-10.0, -45.0}, {31.0, 28.0})};
  const std::string a = Write("a.jsonl", {Header(), zones[0]});
  const std::string b = Write("b.jsonl", {Header(), zones[1]});
  const fs::path out = dir_ / "d.jsonl";
  const auto r = RunWith({"dataset", "--from", a + "," + b, "--out", out.string(), "--jobs", "1"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(out);
  std::ostringstream text;
  text << in.rdbuf();
  const std::vector<json> lines = Lines(text.str());
  ASSERT_EQ(lines.size(), 3u);  // The recipe, then one record per zone in file order.
  ASSERT_EQ(lines[0]["recipe"]["sources"].size(), 2u);
  EXPECT_EQ(lines[0]["recipe"]["sources"][1]["file"], b);
  for (std::size_t k = 0; k < zones.size(); ++k) {
    const json& record = lines[k + 1];
    // The leader is moved to 0 (J depends on spacings only); the label is the optimiser's
    // answer for that state.
    model::PlatoonState state;
    const auto& x = zones[k]["position_m"];
    const auto& v = zones[k]["speed_mps"];
    state.position_m.resize(static_cast<Eigen::Index>(x.size()));
    state.speed_mps.resize(static_cast<Eigen::Index>(v.size()));
    for (std::size_t i = 0; i < x.size(); ++i) {
      state.position_m(static_cast<Eigen::Index>(i)) = x[i].get<double>();
      state.speed_mps(static_cast<Eigen::Index>(i)) = v[i].get<double>();
    }
    state.position_m.array() -= state.position_m(0);
    EXPECT_DOUBLE_EQ(record["positions"][0].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(record["positions"][1].get<double>(), x[1].get<double>() - x[0].get<double>());
    const model::MuSearchResult expected = model::OptimizeMu({}, {}, {}, {}, state);
    EXPECT_NEAR(record["mu_star"].get<double>(), expected.best.mu, 1e-12) << "zone " << k;
    EXPECT_EQ(record["feasible"].get<bool>(), expected.status == model::MuStatus::kOptimal);
  }
}

}  // namespace
}  // namespace mergemu::cli
