#include "mergemu/config/run_json.hpp"

#include <limits>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace mergemu::config
