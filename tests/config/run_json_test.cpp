#include "mergemu/config/run_json.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

TEST(RunMetricsJson, MergedPeaksAreNullWithoutAMerge) {
  runtime::RunMetrics m;
  m.steps = 10;
  const nlohmann::json j = ToJson(m);
  EXPECT_TRUE(j.at("merged_peak_abs_accel_mean").is_null());
  EXPECT_TRUE(j.at("merged_peak_abs_accel_max").is_null());
  // No spacing measured is null too, never infinity.
  EXPECT_TRUE(j.at("min_spacing_m").is_null());
}

TEST(RunMetricsJson, MergedPeaksAreNumbersOnceAVehicleMerged) {
  runtime::RunMetrics m;
  m.steps = 10;
  m.merges = 2;
  m.merged_peak_abs_accel_mean_mps2 = 0.75;
  m.merged_peak_abs_accel_max_mps2 = 1.25;
  const nlohmann::json j = ToJson(m);
  EXPECT_EQ(j.at("merged_peak_abs_accel_mean").get<double>(), 0.75);
  EXPECT_EQ(j.at("merged_peak_abs_accel_max").get<double>(), 1.25);
  EXPECT_EQ(j.at("merges").get<int>(), 2);
}

TEST(RunMetricsJson, TripFiguresAreNullWithoutSettledMergesOrArrivals) {
  runtime::RunMetrics m;
  m.trips.unsettled_left = 2;
  const nlohmann::json j = ToJson(m);
  EXPECT_EQ(j.at("settled_merges").get<int>(), 0);
  EXPECT_EQ(j.at("unsettled_left").get<int>(), 2);
  EXPECT_EQ(j.at("unsettled_at_end").get<int>(), 0);
  EXPECT_TRUE(j.at("settle_time_median_s").is_null());
  EXPECT_TRUE(j.at("settle_time_max_s").is_null());
  EXPECT_EQ(j.at("time_loss_vehicles").get<int>(), 0);
  EXPECT_TRUE(j.at("time_loss_mean_s").is_null());
  m.trips = runtime::SummariseTrips({});
  m.trips.settle_time_median_s = 4.5;
  m.trips.settle_time_max_s = 9.0;
  m.trips.time_loss_mean_s = -1.25;
  const nlohmann::json k = ToJson(m);
  EXPECT_EQ(k.at("settle_time_median_s").get<double>(), 4.5);
  EXPECT_EQ(k.at("settle_time_max_s").get<double>(), 9.0);
  EXPECT_EQ(k.at("time_loss_mean_s").get<double>(), -1.25);
}

TEST(VehicleMetricsJson, AMergedVehicleSaysHowItSettled) {
  runtime::VehicleMetrics v;
  v.id = "ramp.0";
  EXPECT_FALSE(ToJson(v).contains("settle"));  // Never merged.
  EXPECT_TRUE(ToJson(v).at("time_loss_s").is_null());
  v.merged = true;
  runtime::StartSettling(v.settle, 10.0);
  runtime::AddSettleReading(v.settle, 30.0, 10.1, 25.0);
  v.left = true;
  v.arrived = true;
  v.time_loss_s = 0.5;
  nlohmann::json j = ToJson(v);
  EXPECT_EQ(j.at("settle"), "left_unsettled");
  EXPECT_TRUE(j.at("settle_time_s").is_null());
  EXPECT_EQ(j.at("merge_time_s").get<double>(), 10.0);
  EXPECT_EQ(j.at("time_loss_s").get<double>(), 0.5);
  EXPECT_TRUE(j.at("arrived").get<bool>());
  runtime::AddSettleReading(v.settle, 30.0, 10.2, 30.0);
  j = ToJson(v);
  EXPECT_EQ(j.at("settle"), "settled");
  EXPECT_GT(j.at("settle_time_s").get<double>(), 0.0);
  EXPECT_LT(j.at("settle_time_s").get<double>(), 0.2);
}

// Per decision kind: the count, and the mean and worst wall time in microseconds.
TEST(RunMetricsJson, GainDecisionsAreCountedByKindWithTheirTimes) {
  runtime::RunMetrics m;
  m.steps = 10;
  EXPECT_TRUE(ToJson(m).at("gain_decisions").empty());
  m.gain_decisions["network"] = {3, 3e-4, 1.5e-4};
  m.gain_decisions["optimiser"] = {1, 4e-3, 4e-3};
  const nlohmann::json j = ToJson(m).at("gain_decisions");
  EXPECT_EQ(j.at("network").at("count").get<int>(), 3);
  EXPECT_NEAR(j.at("network").at("mean_us").get<double>(), 100.0, 1e-9);
  EXPECT_NEAR(j.at("network").at("max_us").get<double>(), 150.0, 1e-9);
  EXPECT_EQ(j.at("optimiser").at("count").get<int>(), 1);
  EXPECT_FALSE(j.contains("refined"));
}

// The path of the ConfigError MergeRecordFromJson throws for `j`; empty when it reads.
std::string MergeError(const nlohmann::json& j) {
  try {
    (void)MergeRecordFromJson(j, "merges.jsonl:4");
  } catch (const ConfigError& e) {
    return e.path();
  }
  return {};
}

runtime::MergeRecord AMerge() {
  runtime::MergeRecord r;
  r.vehicle = "ramp.2";
  r.planned = true;
  r.plan_time_s = 10.0;
  r.planned_merge_time_s = 18.5;
  r.actual_merge_time_s = 18.49;
  r.planned_terminal_speed_mps = 28.0;
  r.drawn_terminal_speed_mps = 29.0;
  r.actual_merge_speed_mps = 28.01;
  r.gap_to_leader_s = 2.5;
  r.leader = "main.4";
  r.policy = "learned";
  r.gain_status = "assigned";
  r.gain_decision = "refined";
  r.gain_spread = 0.125;
  r.gain_comfort = "met";
  r.assigned_vehicles = {"main.4", "ramp.2"};
  r.assigned_mu = {0.07, 0.07};
  r.policy_latency_s = 1.5e-5;
  r.peak_abs_accel_after_mps2 = 0.4;
  r.max_accel_after_mps2 = 0.4;
  r.min_accel_after_mps2 = -0.3;
  r.window_s = 30.0;
  return r;
}

TEST(MergeRecordJson, AnotherFormatOrAnUnknownKeyIsRefusedByPath) {
  nlohmann::json j = ToJson(AMerge());
  j.erase("format_version");
  EXPECT_EQ(MergeError(j), "merges.jsonl:4.format_version");
  j = ToJson(AMerge());
  j["format_version"] = 0;
  EXPECT_EQ(MergeError(j), "merges.jsonl:4.format_version");
  j = ToJson(AMerge());
  j["actual_t_f"] = 18.49;  // The key of an older build.
  EXPECT_NE(MergeError(j).find("actual_t_f"), std::string::npos) << MergeError(j);
  j = ToJson(AMerge());
  j["actual_merge_time_s"] = "late";
  EXPECT_EQ(MergeError(j), "merges.jsonl:4.actual_merge_time_s");
}

TEST(MergeRecordJson, KeysAreTheFieldNamesAndReadBackTheRecord) {
  const runtime::MergeRecord r = AMerge();
  const nlohmann::json j = ToJson(r);
  for (const char* key :
       {"actual_merge_time_s", "planned_merge_time_s", "plan_time_s", "planned_terminal_speed_mps",
        "peak_abs_accel_after_mps2", "policy_latency_s", "gain_decision", "gain_spread",
        "gain_comfort"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_TRUE(j.at("gap_to_follower_s").is_null());  // None after it (yet).
  const runtime::MergeRecord back = MergeRecordFromJson(j, "merges.jsonl:1");
  EXPECT_EQ(back.vehicle, r.vehicle);
  EXPECT_EQ(back.planned, r.planned);
  EXPECT_DOUBLE_EQ(back.actual_merge_time_s, r.actual_merge_time_s);
  EXPECT_DOUBLE_EQ(back.planned_merge_time_s, r.planned_merge_time_s);
  EXPECT_DOUBLE_EQ(back.drawn_terminal_speed_mps, r.drawn_terminal_speed_mps);
  ASSERT_TRUE(back.gap_to_leader_s.has_value());
  EXPECT_DOUBLE_EQ(*back.gap_to_leader_s, 2.5);
  EXPECT_FALSE(back.gap_to_follower_s.has_value());
  EXPECT_EQ(back.assigned_vehicles, r.assigned_vehicles);
  EXPECT_EQ(back.assigned_mu, r.assigned_mu);
  EXPECT_DOUBLE_EQ(back.policy_latency_s, r.policy_latency_s);
  EXPECT_EQ(back.gain_decision, "refined");
  EXPECT_EQ(back.gain_spread, 0.125);
  nlohmann::json earlier = j;  // A record of a build before the spread: unknown, not 0.
  earlier.erase("gain_spread");
  EXPECT_TRUE(std::isnan(MergeRecordFromJson(earlier, "x").gain_spread));
  EXPECT_EQ(back.gain_comfort, "met");
  earlier.erase("gain_comfort");  // Before the comfort bound: empty.
  EXPECT_EQ(MergeRecordFromJson(earlier, "x").gain_comfort, "");
  EXPECT_DOUBLE_EQ(back.peak_abs_accel_after_mps2, r.peak_abs_accel_after_mps2);
  EXPECT_DOUBLE_EQ(back.window_s, r.window_s);
  // A merge made without a plan has no plan time: null on the wire, NaN in the record.
  runtime::MergeRecord unplanned = r;
  unplanned.planned = false;
  unplanned.plan_time_s = runtime::kNone;
  EXPECT_TRUE(std::isnan(MergeRecordFromJson(ToJson(unplanned), "x").plan_time_s));
}

// summary.json: written with its format_version and read back through ReadRunSummary, which
// refuses another version by the file's name and reads an absent or torn file as no summary.
TEST(RunSummaryJson, ReadBackWithItsFormatVersionAnotherRefusedByFile) {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("mergemu-summary-" + std::to_string(::getpid()) + ".json");
  EXPECT_FALSE(ReadRunSummary(file.string()).has_value());  // Not run yet.
  RunSummary s;
  s.complete = true;
  s.stop_reason = "duration reached";
  const nlohmann::json written = ToJson(s);
  EXPECT_EQ(written.at("format_version"), kSummaryFormatVersion);
  std::ofstream(file) << written.dump(1);
  const std::optional<nlohmann::json> read = ReadRunSummary(file.string());
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(*read, written);

  std::ofstream(file) << written.dump().substr(0, 40);  // Torn.
  EXPECT_FALSE(ReadRunSummary(file.string()).has_value());
  for (const nlohmann::json& version : {nlohmann::json(2), nlohmann::json("1"), nlohmann::json()}) {
    nlohmann::json other = written;
    if (version.is_null()) {
      other.erase("format_version");
    } else {
      other["format_version"] = version;
    }
    std::ofstream(file) << other.dump();
    try {
      (void)ReadRunSummary(file.string());
      ADD_FAILURE() << "format_version " << version.dump() << " read";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.path(), file.string() + " format_version") << version.dump();
      EXPECT_EQ(e.expected(), "1 (summary.json as this build writes it)");
    }
  }
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace mergemu::config
