// The JSON of a batch's statistics: every field, non-finite values as null, numbers unrounded.
#include "mergemu/config/batch_json.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace mergemu::config {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(BatchJson, EmptySampleIsNullButItsCount) {
  const nlohmann::json j = ToJson(batch::Describe({}));
  EXPECT_EQ(j["count"], 0);
  for (const char* key : {"mean", "median", "sd", "q1", "q3", "iqr", "min", "max"})
    EXPECT_TRUE(j[key].is_null()) << key;
}

TEST(BatchJson, SampleStatsRoundTripExactly) {
  // 0.1 + 0.2 is not 0.3 in binary; the JSON must carry the double as computed, not rounded.
  const batch::SampleStats s = batch::Describe({0.1, 0.2, 0.1 + 0.2});
  const nlohmann::json j = nlohmann::json::parse(ToJson(s).dump());
  EXPECT_EQ(j["count"], 3);
  EXPECT_EQ(j["mean"].get<double>(), s.mean);
  EXPECT_EQ(j["median"].get<double>(), 0.2);
  EXPECT_EQ(j["sd"].get<double>(), s.sd);
  EXPECT_EQ(j["q1"].get<double>(), s.q1);
  EXPECT_EQ(j["q3"].get<double>(), s.q3);
  EXPECT_EQ(j["iqr"].get<double>(), s.iqr);
  EXPECT_EQ(j["min"].get<double>(), 0.1);
  EXPECT_EQ(j["max"].get<double>(), 0.1 + 0.2);
}

TEST(BatchJson, PairedDifferenceFieldsAndNullRelativeInterval) {
  batch::PairedDifference d;
  d.status = batch::PairedStatus::kOk;
  d.pairs = 4;
  d.baseline_mean = 1.0 / 3.0;
  d.treatment_mean = 0.25;
  d.mean_difference = 0.25 - 1.0 / 3.0;
  d.ci_low = -0.2;
  d.ci_high = 0.05;
  d.relative_difference = -0.25;
  d.relative_ci_low = kNaN;
  d.relative_ci_high = kNaN;
  const nlohmann::json j = nlohmann::json::parse(ToJson(d).dump());
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["pairs"], 4);
  EXPECT_EQ(j["baseline_mean"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j["policy_mean"].get<double>(), 0.25);
  EXPECT_EQ(j["mean_difference"].get<double>(), 0.25 - 1.0 / 3.0);
  EXPECT_EQ(j["ci_low"].get<double>(), -0.2);
  EXPECT_EQ(j["ci_high"].get<double>(), 0.05);
  EXPECT_EQ(j["relative_difference"].get<double>(), -0.25);
  EXPECT_TRUE(j["relative_ci_low"].is_null());
  EXPECT_TRUE(j["relative_ci_high"].is_null());
  EXPECT_FALSE(j.contains("message"));
}

TEST(BatchJson, ComparisonNestsMetricsByNameAndPolicy) {
  const std::vector<batch::RunResult> runs = {{1, "fixed:0.5", true, {{"peak", 2.0}}},
                                              {1, "learned", true, {{"peak", 1.5}}},
                                              {2, "fixed:0.5", true, {{"peak", 4.0}}},
                                              {2, "learned", true, {{"peak", 3.5}}}};
  const batch::Comparison c = batch::Compare(runs, {"fixed:0.5", "learned"}, {});
  const nlohmann::json j = ToJson(c);
  EXPECT_EQ(j["baseline"], "fixed:0.5");
  EXPECT_EQ(j["policies"], nlohmann::json({"fixed:0.5", "learned"}));
  EXPECT_EQ(j["metrics"]["peak"]["per_policy"]["learned"]["mean"].get<double>(), 2.5);
  EXPECT_EQ(j["metrics"]["peak"]["vs_baseline"]["learned"]["mean_difference"].get<double>(), -0.5);
  EXPECT_FALSE(j["metrics"]["peak"]["vs_baseline"].contains("fixed:0.5"));
  const nlohmann::json p = ToJson(batch::BootstrapParams{});
  EXPECT_EQ(p["resamples"], 10000);
  EXPECT_EQ(p["seed"], 20260613);
  EXPECT_EQ(p["confidence"].get<double>(), 0.95);
}

}  // namespace
}  // namespace mergemu::config
