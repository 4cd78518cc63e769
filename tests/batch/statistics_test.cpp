// The batch's statistics against values computed by hand.
#include "mergemu/batch/statistics.hpp"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace mergemu::batch {
namespace {

constexpr double kTolerance = 1e-12;

TEST(Describe, EmptySampleIsNaN) {
  const SampleStats s = Describe({});
  EXPECT_EQ(s.count, 0u);
  EXPECT_TRUE(std::isnan(s.mean));
  EXPECT_TRUE(std::isnan(s.median));
  EXPECT_TRUE(std::isnan(s.sd));
  EXPECT_TRUE(std::isnan(s.iqr));
}

TEST(Describe, SingleValueHasNoStandardDeviation) {
  const SampleStats s = Describe({3.5});
  EXPECT_EQ(s.count, 1u);
  EXPECT_NEAR(s.mean, 3.5, kTolerance);
  EXPECT_NEAR(s.median, 3.5, kTolerance);
  EXPECT_TRUE(std::isnan(s.sd));
  EXPECT_NEAR(s.iqr, 0.0, kTolerance);
}

TEST(Describe, KnownVector) {
  // Sorted 2 4 4 4 5 5 7 9: sum 40, squared deviations 9+1+1+1+0+0+4+16 = 32.
  // Type 7 quartiles: h = 0.25 * 7 = 1.75 -> 4 + 0.75 (4 - 4) = 4; h = 5.25 -> 5 + 0.25 (7 - 5).
  const SampleStats s = Describe({9, 4, 2, 5, 4, 7, 4, 5});
  EXPECT_EQ(s.count, 8u);
  EXPECT_NEAR(s.mean, 5.0, kTolerance);
  EXPECT_NEAR(s.median, 4.5, kTolerance);
  EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), kTolerance);
  EXPECT_NEAR(s.q1, 4.0, kTolerance);
  EXPECT_NEAR(s.q3, 5.5, kTolerance);
  EXPECT_NEAR(s.iqr, 1.5, kTolerance);
  EXPECT_NEAR(s.min, 2.0, kTolerance);
  EXPECT_NEAR(s.max, 9.0, kTolerance);
}

TEST(BootstrapParams, RejectsZeroResamplesAndConfidenceOutsideUnitInterval) {
  std::string message;
  BootstrapParams p;
  EXPECT_FALSE(p.Validate().has_value()) << p.Validate()->Message();
  p.resamples = 0;
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_NE(message.find("resamples = 0"), std::string::npos) << message;
  p = BootstrapParams{};
  p.confidence = 1.0;
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_NE(message.find("confidence = 1"), std::string::npos) << message;
}

TEST(PairedBootstrap, MismatchedLengthsThrow) {
  EXPECT_THROW((void)PairedBootstrap({1.0, 2.0}, {1.0}, {}, 0), std::invalid_argument);
}

TEST(PairedBootstrap, NoPairsIsReportedNotComputed) {
  const PairedDifference d = PairedBootstrap({}, {}, {}, 0);
  EXPECT_EQ(d.status, PairedStatus::kNoPairs);
  EXPECT_FALSE(d.message.empty());
  EXPECT_TRUE(std::isnan(d.ci_low));
}

TEST(PairedBootstrap, ConstantDifferenceGivesZeroWidthInterval) {
  // Every resample of d_s = 3 has mean 3; with a constant baseline 2 every ratio is 3 / 2.
  const std::vector<double> base = {2.0, 2.0, 2.0, 2.0, 2.0};
  const std::vector<double> treat = {5.0, 5.0, 5.0, 5.0, 5.0};
  const PairedDifference d = PairedBootstrap(base, treat, {}, 7);
  EXPECT_EQ(d.status, PairedStatus::kOk);
  EXPECT_EQ(d.pairs, 5u);
  EXPECT_NEAR(d.mean_difference, 3.0, kTolerance);
  EXPECT_NEAR(d.ci_low, 3.0, kTolerance);
  EXPECT_NEAR(d.ci_high, 3.0, kTolerance);
  EXPECT_NEAR(d.relative_difference, 1.5, kTolerance);
  EXPECT_NEAR(d.relative_ci_low, 1.5, kTolerance);
  EXPECT_NEAR(d.relative_ci_high, 1.5, kTolerance);
}

TEST(PairedBootstrap, VaryingBaselineWithConstantShiftKeepsDifferenceIntervalZeroWidth) {
  const PairedDifference d = PairedBootstrap({1.0, 4.0, 9.0}, {0.5, 3.5, 8.5}, {}, 1);
  EXPECT_NEAR(d.mean_difference, -0.5, kTolerance);
  EXPECT_NEAR(d.ci_low, -0.5, kTolerance);
  EXPECT_NEAR(d.ci_high, -0.5, kTolerance);
  EXPECT_NEAR(d.relative_difference, -0.5 / (14.0 / 3.0), kTolerance);
  // The ratio varies with the resampled baseline: -0.5/9 (all seed 3) to -0.5/1 (all seed 1).
  EXPECT_LT(d.relative_ci_low, d.relative_ci_high);
  EXPECT_GE(d.relative_ci_low, -0.5 - kTolerance);
  EXPECT_LE(d.relative_ci_high, -0.5 / 9.0 + kTolerance);
}

TEST(PairedBootstrap, TwoPairsSpanBothDifferences) {
  // d = {0, 1}: a resample's mean is 0, 1/2 or 1 with probabilities 1/4, 1/2, 1/4. Of 10000
  // resamples about 2500 are 0 and 2500 are 1, far more than the 250 each 2.5 % tail holds, so
  // the percentile interval is [0, 1].
  const PairedDifference d = PairedBootstrap({1.0, 1.0}, {1.0, 2.0}, {}, 3);
  EXPECT_NEAR(d.mean_difference, 0.5, kTolerance);
  EXPECT_NEAR(d.ci_low, 0.0, kTolerance);
  EXPECT_NEAR(d.ci_high, 1.0, kTolerance);
}

TEST(PairedBootstrap, ThreePairsIntervalFromTheExactResamplingDistribution) {
  // d = {0, 0, 3}: a resample's mean is k (3 / 3) = k, k ~ Binomial(3, 1/3) the times seed 3 is
  // drawn. P(k = 0) = 8/27 = 0.296 and P(k = 3) = 1/27 = 0.037 both exceed the 2.5 % tails, so
  // the interval is [0, 3]; with the baseline 1 everywhere the relative one is the same.
  const PairedDifference d = PairedBootstrap({1.0, 1.0, 1.0}, {1.0, 1.0, 4.0}, {}, 5);
  EXPECT_NEAR(d.mean_difference, 1.0, kTolerance);
  EXPECT_NEAR(d.ci_low, 0.0, kTolerance);
  EXPECT_NEAR(d.ci_high, 3.0, kTolerance);
  EXPECT_NEAR(d.relative_difference, 1.0, kTolerance);
  EXPECT_NEAR(d.relative_ci_low, 0.0, kTolerance);
  EXPECT_NEAR(d.relative_ci_high, 3.0, kTolerance);
  // At 90 % the tails are 5 %: still inside P(k = 0), but P(k = 3) = 3.7 % < 5 %, so the upper
  // end is the k = 2 mean, 2.
  BootstrapParams p;
  p.confidence = 0.9;
  const PairedDifference d90 = PairedBootstrap({1.0, 1.0, 1.0}, {1.0, 1.0, 4.0}, p, 5);
  EXPECT_NEAR(d90.ci_low, 0.0, kTolerance);
  EXPECT_NEAR(d90.ci_high, 2.0, kTolerance);
}

TEST(PairedBootstrap, SinglePairIntervalIsItsDifference) {
  const PairedDifference d = PairedBootstrap({2.0}, {1.25}, {}, 0);
  EXPECT_NEAR(d.ci_low, -0.75, kTolerance);
  EXPECT_NEAR(d.ci_high, -0.75, kTolerance);
}

TEST(PairedBootstrap, DeterministicPerSeedAndStreamAndContainsTheMean) {
  const std::vector<double> base = {1.0, 2.5, 0.3, 4.1, 2.2, 3.3, 0.9, 1.7};
  const std::vector<double> treat = {0.8, 2.9, 0.1, 3.0, 2.0, 3.5, 0.2, 1.1};
  const BootstrapParams p;
  const PairedDifference a = PairedBootstrap(base, treat, p, 11);
  const PairedDifference b = PairedBootstrap(base, treat, p, 11);
  EXPECT_EQ(a.ci_low, b.ci_low);
  EXPECT_EQ(a.ci_high, b.ci_high);
  const PairedDifference c = PairedBootstrap(base, treat, p, 12);
  EXPECT_NE(a.ci_low, c.ci_low);
  EXPECT_LT(a.ci_low, a.mean_difference);
  EXPECT_GT(a.ci_high, a.mean_difference);
  // The bootstrap means lie between the smallest and largest paired difference.
  EXPECT_GE(a.ci_low, -1.1 - kTolerance);
  EXPECT_LE(a.ci_high, 0.4 + kTolerance);
}

TEST(Compare, PairsOnlyCompleteRunsOfTheSameSeed) {
  std::vector<RunResult> runs = {
      {1, "fixed:0.5", true, {{"peak", 2.0}}},
      {1, "learned", true, {{"peak", 1.0}}},
      {2, "fixed:0.5", true, {{"peak", 4.0}}},
      {2, "learned", false, {{"peak", 0.0}}},
      {3, "fixed:0.5", true, {{"peak", 6.0}}},
      {3, "learned", true, {{"peak", 5.0}}},
      {4, "learned", true, {{"peak", 9.0}, {"merges", 3.0}}},
  };
  const Comparison c = Compare(runs, {"fixed:0.5", "learned"}, {});
  ASSERT_EQ(c.metrics.size(), 2u);
  EXPECT_EQ(c.metrics[0].metric, "merges");
  const MetricComparison& peak = c.metrics[1];
  ASSERT_EQ(peak.per_policy.size(), 2u);
  EXPECT_EQ(peak.per_policy[0].stats.count, 3u);
  EXPECT_NEAR(peak.per_policy[0].stats.mean, 4.0, kTolerance);
  EXPECT_EQ(peak.per_policy[1].stats.count, 3u);  // Seeds 1, 3, 4; seed 2 is incomplete.
  EXPECT_NEAR(peak.per_policy[1].stats.mean, 5.0, kTolerance);
  ASSERT_EQ(peak.vs_baseline.size(), 1u);
  const PairedDifference& d = peak.vs_baseline[0].difference;
  EXPECT_EQ(d.pairs, 2u);  // Seeds 1 and 3.
  EXPECT_NEAR(d.mean_difference, -1.0, kTolerance);
  EXPECT_NEAR(d.ci_low, -1.0, kTolerance);
  EXPECT_NEAR(d.ci_high, -1.0, kTolerance);
  EXPECT_NEAR(d.relative_difference, -0.25, kTolerance);
  EXPECT_EQ(c.metrics[0].vs_baseline[0].difference.status, PairedStatus::kNoPairs);
}

TEST(Compare, EachPolicyAgainstItsOwnBaseline) {
  // A penetration sweep: b@0.5 against a@0.5 and b@1 against a@1, paired by seed.
  const std::vector<RunResult> runs = {
      {1, "a@0.5", true, {{"x", 1.0}}}, {1, "b@0.5", true, {{"x", 3.0}}},
      {2, "a@0.5", true, {{"x", 2.0}}}, {2, "b@0.5", true, {{"x", 4.0}}},
      {1, "a@1", true, {{"x", 10.0}}},  {1, "b@1", true, {{"x", 9.0}}},
      {2, "a@1", true, {{"x", 20.0}}},  {2, "b@1", true, {{"x", 19.0}}},
  };
  const Comparison c = Compare(runs, {"a@0.5", "b@0.5", "a@1", "b@1"}, {}, {0, 0, 2, 2});
  ASSERT_EQ(c.metrics.size(), 1u);
  const std::vector<PolicyDifference>& vs = c.metrics[0].vs_baseline;
  ASSERT_EQ(vs.size(), 2u);  // The baselines a@0.5 and a@1 are compared with none.
  EXPECT_EQ(vs[0].policy, "b@0.5");
  EXPECT_EQ(vs[0].baseline, "a@0.5");
  EXPECT_NEAR(vs[0].difference.mean_difference, 2.0, kTolerance);
  EXPECT_EQ(vs[1].policy, "b@1");
  EXPECT_EQ(vs[1].baseline, "a@1");
  EXPECT_NEAR(vs[1].difference.mean_difference, -1.0, kTolerance);
  EXPECT_EQ(vs[1].difference.pairs, 2u);
  // Without baselines, the first policy for every other: three comparisons.
  EXPECT_EQ(Compare(runs, {"a@0.5", "b@0.5", "a@1", "b@1"}, {}).metrics[0].vs_baseline.size(), 3u);
}

}  // namespace
}  // namespace mergemu::batch
