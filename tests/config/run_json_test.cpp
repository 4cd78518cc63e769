#include "mergemu/config/run_json.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

TEST(RunMetricsJson, MergedPeaksAreNullWithoutAMerge) {
  runtime::RunMetrics m;
  m.steps = 10;
  const nlohmann::json j = ToJson(m);
  EXPECT_TRUE(j.at("merged_peak_abs_accel_mean_mps2").is_null());
  EXPECT_TRUE(j.at("merged_peak_abs_accel_max_mps2").is_null());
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
  EXPECT_EQ(j.at("merged_peak_abs_accel_mean_mps2").get<double>(), 0.75);
  EXPECT_EQ(j.at("merged_peak_abs_accel_max_mps2").get<double>(), 1.25);
  EXPECT_EQ(j.at("merges").get<int>(), 2);
}

// --- The output files read back through the readers next to their writers. ---

class RunOutputsRead : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("mergemu-run-json-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) const {
    const auto file = (dir_ / name).string();
    std::ofstream(file) << text;
    return file;
  }
  std::filesystem::path dir_;
};

runtime::MergeRecord SampleRecord() {
  runtime::MergeRecord r;
  r.vehicle = "ramp.3";
  r.planned = true;
  r.plan_time_s = 12.5;
  r.planned_merge_time_s = 20.25;
  r.actual_merge_time_s = 20.3;
  r.planned_terminal_speed_mps = 27.0;
  r.drawn_terminal_speed_mps = 28.0;
  r.actual_merge_speed_mps = 26.9;
  r.gap_to_leader_s = 2.1;
  r.leader = "main.7";
  r.follower = "";  // None yet: the gap stays empty.
  r.policy = "fixed:0.5";
  r.gain_status = "assigned";
  r.assigned_vehicles = {"main.7", "ramp.3"};
  r.assigned_mu = {0.5, 0.5};
  r.policy_latency_s = 3e-6;
  r.peak_abs_accel_after_mps2 = 1.75;
  r.max_accel_after_mps2 = 0.5;
  r.min_accel_after_mps2 = -1.75;
  r.window_s = 30.0;
  return r;
}

TEST_F(RunOutputsRead, RefusesARecordOfTheUnversionedFormat) {
  nlohmann::json old = ToJson(SampleRecord());
  old.erase("format_version");
  try {
    (void)MergeRecordFromJson(old, "merges.jsonl:1");
    FAIL() << "accepted a record without format_version";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "merges.jsonl:1.format_version");
    EXPECT_EQ(e.value(), "absent");
  }
}

TEST_F(RunOutputsRead, RefusesUnknownAndMissingKeysNamingThem) {
  nlohmann::json extra = ToJson(SampleRecord());
  extra["actual_t_f"] = 20.3;  // The old name of actual_merge_time_s.
  EXPECT_THROW((void)MergeRecordFromJson(extra, "m"), ConfigError);
  nlohmann::json missing = ToJson(SampleRecord());
  missing.erase("peak_abs_accel_after_mps2");
  try {
    (void)MergeRecordFromJson(missing, "m");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "m.peak_abs_accel_after_mps2");
  }
}

TEST_F(RunOutputsRead, MergeRecordKeysAreItsFieldNamesAndRoundTrip) {
  const runtime::MergeRecord r = SampleRecord();
  const nlohmann::json j = ToJson(r);
  EXPECT_EQ(j.at("format_version"), kMergesFormatVersion);
  for (const char* key : {"actual_merge_time_s", "planned_merge_time_s", "plan_time_s",
                          "peak_abs_accel_after_mps2", "policy_latency_s", "window_s"})
    EXPECT_TRUE(j.contains(key)) << key;
  const runtime::MergeRecord back = MergeRecordFromJson(j, "m");
  EXPECT_EQ(back.vehicle, r.vehicle);
  EXPECT_EQ(back.actual_merge_time_s, r.actual_merge_time_s);
  EXPECT_EQ(back.gap_to_leader_s, r.gap_to_leader_s);
  EXPECT_FALSE(back.gap_to_follower_s.has_value());
  EXPECT_EQ(back.assigned_mu, r.assigned_mu);
  EXPECT_EQ(back.policy_latency_s, r.policy_latency_s);
  EXPECT_EQ(back.min_accel_after_mps2, r.min_accel_after_mps2);
}

TEST_F(RunOutputsRead, MergesFileLosesOnlyATornLastLine) {
  const std::string line = ToJson(SampleRecord()).dump();
  const auto file = Write("merges.jsonl", line + "\n" + line + "\n" + line.substr(0, 30));
  EXPECT_EQ(ReadMergeRecords(file).size(), 2u);
  const auto bad = Write("bad.jsonl", line.substr(0, 30) + "\n" + line + "\n");
  EXPECT_THROW((void)ReadMergeRecords(bad), ConfigError);
}

TEST_F(RunOutputsRead, TrajectoryRowsRoundTripThroughTheWriter) {
  std::ostringstream csv;
  csv << kTrajectoryHeader << "\n" << std::setprecision(9);
  runtime::TrajectoryRow a{0.1, "main.0", runtime::Road::kMain, 12.5, 29.75, 0.25, 0.5};
  runtime::TrajectoryRow b{0.1,  "ramp.1",       runtime::Road::kRamp, -80.0,
                           20.0, runtime::kNone, runtime::kNone};
  WriteTrajectoryRow(csv, a);
  WriteTrajectoryRow(csv, b);
  const auto rows = ReadTrajectoryCsv(Write("t.csv", csv.str()));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].vehicle, "main.0");
  EXPECT_EQ(rows[0].road, runtime::Road::kMain);
  EXPECT_EQ(rows[0].position_m, 12.5);
  EXPECT_EQ(rows[0].accel_cmd_mps2, 0.25);
  EXPECT_EQ(rows[1].road, runtime::Road::kRamp);
  EXPECT_TRUE(std::isnan(rows[1].accel_cmd_mps2));
  EXPECT_TRUE(std::isnan(rows[1].mu));
  const auto ramp = ReadTrajectoryCsv(Write("t2.csv", csv.str()),
                                      [](std::string_view v) { return v == "ramp.1"; });
  ASSERT_EQ(ramp.size(), 1u);
  EXPECT_EQ(ramp[0].position_m, -80.0);
}

TEST_F(RunOutputsRead, TrajectoryReaderNamesTheOldHeaderAndABadCell) {
  try {
    (void)ReadTrajectoryCsv(Write("old.csv", "t,vehicle,road,position,speed,accel_cmd,mu\n"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("time_s"), std::string::npos) << e.what();
  }
  try {
    (void)ReadTrajectoryCsv(
        Write("bad.csv", std::string(kTrajectoryHeader) + "\n0.1,v,main,abc,1,,\n"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(e.path().find(":2 position_m"), std::string::npos) << e.what();
  }
}

TEST(RunSummaryJson, CarriesItsFormatVersionAndTheTrajectoriesOne) {
  RunSummary s;
  s.complete = true;
  s.metrics.steps = 3;
  const nlohmann::json j = ToJson(s);
  EXPECT_EQ(j.at("format_version"), kSummaryFormatVersion);
  EXPECT_EQ(j.at("trajectories_format_version"), kTrajectoriesFormatVersion);
  EXPECT_TRUE(j.at("metrics").contains("collision_reports"));
  EXPECT_FALSE(j.at("metrics").contains("collisions"));
}

}  // namespace
}  // namespace mergemu::config
