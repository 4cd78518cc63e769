// The trip figures of a real run (docs/daemon.md, "Trips"), against a real sumo on the Bronx
// scenario: every merged vehicle settled or counted unsettled, settle times within the run, and
// each arrived vehicle's time loss equal to what SUMO's own tripinfo output writes for it, on
// every backend.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct Trip {
  double duration_s;
  double time_loss_s;
  double speed_factor;
};

// tripinfo's <tripinfo id=... duration=... timeLoss=... speedFactor=.../> by vehicle.
std::map<std::string, Trip> ReadTripinfo(const fs::path& file) {
  std::map<std::string, Trip> trips;
  std::ifstream in(file);
  const auto attribute = [](const std::string& line, const std::string& name) {
    std::smatch m;
    const std::regex re(" " + name + "=\"([^\"]*)\"");
    return std::regex_search(line, m, re) ? m[1].str() : std::string();
  };
  for (std::string line; std::getline(in, line);) {
    if (line.find("<tripinfo ") == std::string::npos) continue;
    trips[attribute(line, "id")] = {std::stod(attribute(line, "duration")),
                                    std::stod(attribute(line, "timeLoss")),
                                    std::stod(attribute(line, "speedFactor"))};
  }
  return trips;
}

class TripMetricsRunTest : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-trips-" + std::string(GetParam()) + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

constexpr double kDurationS = 150.0;
constexpr double kStepS = 0.1;        // The Bronx config's step length.
constexpr double kLaneMinMps = 25.0;  // The slowest lane of the Bronx network (the ramp).
constexpr double kVMaxMps = 35.0;     // controller.max_speed_mps: no vehicle is faster.
// The daemon reads a vehicle's time loss one step before it leaves; SUMO's tripinfo adds that
// last step's share, dt (v_max,i - v) / v_max,i, within [-0.75 dt, dt] at speed factors >= 0.8,
// and rounds to 0.01 s.
constexpr double kLastStepShareS = kStepS + 0.005;

TEST_P(TripMetricsRunTest, MergedVehiclesSettleOrAreCountedAndTimeLossIsTripinfos) {
  const fs::path tripinfo = dir_ / "tripinfo.xml";
  const testing::Outcome o = testing::RunWith(
      {"run", "--config", std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json",
       "--backend", GetParam(), "--policy", "fixed", "--mu", "0.5", "--seed", "42", "--duration",
       std::to_string(kDurationS), "--no-trajectories", "--quiet", "--tripinfo-output",
       tripinfo.string(), "--out", (dir_ / "run").string()});
  ASSERT_EQ(o.code, 0) << o.err;
  const json s = testing::ReadSummary(dir_ / "run" / "summary.json");
  const json& m = s["metrics"];

  // Settling: every merged vehicle is settled or counted unsettled, none dropped.
  const std::int64_t merges = m["merges"].get<std::int64_t>();
  ASSERT_GE(merges, 3);
  EXPECT_EQ(m["settled_merges"].get<std::int64_t>() + m["unsettled_left"].get<std::int64_t>() +
                m["unsettled_at_end"].get<std::int64_t>(),
            merges);
  ASSERT_GE(m["settled_merges"].get<std::int64_t>(), 1);
  const double median_s = m["settle_time_median_s"].get<double>();
  const double max_s = m["settle_time_max_s"].get<double>();
  EXPECT_GE(median_s, 0.0);
  EXPECT_LE(median_s, max_s);
  EXPECT_LE(max_s, kDurationS);
  const double end_s = s["reached_time_s"].get<double>();
  std::int64_t merged = 0;
  for (const json& v : s["vehicles"]) {
    if (!v["merged"].get<bool>()) continue;
    ++merged;
    const double merge_s = v["merge_time_s"].get<double>();
    if (v["settle"] == "settled") {
      // Within [0, the time the vehicle was observed after its merge].
      EXPECT_GE(v["settle_time_s"].get<double>(), 0.0) << v.dump();
      EXPECT_LE(v["settle_time_s"].get<double>(), v["last_seen"].get<double>() - merge_s)
          << v.dump();
    } else {
      EXPECT_TRUE(v["settle_time_s"].is_null()) << v.dump();
      EXPECT_EQ(v["settle"], v["arrived"].get<bool>() ? "left_unsettled" : "unsettled_at_end")
          << v.dump();
    }
    EXPECT_LE(merge_s, end_s);
  }
  EXPECT_EQ(merged, merges);

  // Time loss: SUMO's own, vehicle by vehicle, over the vehicles that arrived.
  const std::map<std::string, Trip> trips = ReadTripinfo(tripinfo);
  ASSERT_GE(trips.size(), 10u);
  double sum_s = 0.0;
  std::size_t arrived = 0;
  for (const json& v : s["vehicles"]) {
    const auto it = trips.find(v["id"].get<std::string>());
    EXPECT_EQ(v["arrived"].get<bool>(), it != trips.end()) << v.dump();
    if (it == trips.end()) continue;
    ++arrived;
    const Trip& t = it->second;
    const double loss_s = v["time_loss_s"].get<double>();
    sum_s += loss_s;
    EXPECT_NEAR(loss_s, t.time_loss_s, kLastStepShareS) << v.dump();
    // Physically: no more than the trip's duration lost, and no more gained than driving at
    // v_max on the slowest lane allows against the vehicle's own speed factor.
    EXPECT_LE(t.time_loss_s, t.duration_s);
    EXPECT_GE(t.time_loss_s, -t.duration_s * (kVMaxMps / (t.speed_factor * kLaneMinMps) - 1.0));
  }
  EXPECT_EQ(arrived, trips.size());
  EXPECT_EQ(m["time_loss_vehicles"].get<std::size_t>(), trips.size());
  EXPECT_NEAR(m["time_loss_mean_s"].get<double>(), sum_s / static_cast<double>(arrived), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Backends, TripMetricsRunTest,
                         ::testing::Values("libtraci", "traci-batched", "libsumo"),
                         [](const ::testing::TestParamInfo<const char*>& info) {
                           std::string name = info.param;
                           name.erase(std::remove(name.begin(), name.end(), '-'), name.end());
                           return name;
                         });

}  // namespace
}  // namespace mergemu::cli
