// What the batch report decides: wall-clock metrics, reconciling copies of runs from shards, the
// plotted merge and the sentence of a paired difference.
#include "mergemu/batch/report.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace mergemu::batch {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(IsWallClockMetric, TimingsOfTheMachineOnly) {
  for (const char* name : {"wall_s", "simulation_wall_s", "controller_us_per_step",
                           "controller_max_us_per_step", "steps_per_second"})
    EXPECT_TRUE(IsWallClockMetric(name)) << name;
  for (const char* name : {"merges", "min_spacing_m", "integral_sq_accel", "simulated_s",
                           "merged_peak_abs_accel_mean", "steps"})
    EXPECT_FALSE(IsWallClockMetric(name)) << name;
}

TEST(Deduplicate, DifferentResultsOfOneRunAreRefusedWithBothValuesAndSources) {
  const std::vector<RunResult> runs = {{1, "fixed:0.5", true, {{"merges", 4.0}}},
                                       {1, "fixed:0.5", true, {{"merges", 5.0}}}};
  std::string message;
  EXPECT_FALSE(Deduplicate(runs, {"a", "b"}, {"fixed:0.5"}, &message));
  EXPECT_NE(message.find("seed 1 policy fixed:0.5"), std::string::npos) << message;
  EXPECT_NE(message.find("merges = 4 in a, 5 in b"), std::string::npos) << message;
}

TEST(Deduplicate, AMetricOnlyOneCopyHasIsADifference) {
  const std::vector<RunResult> runs = {{1, "learned", true, {{"merges", 4.0}}},
                                       {1, "learned", true, {{"merges", 4.0}, {"plans", 2.0}}}};
  std::string message;
  EXPECT_FALSE(Deduplicate(runs, {"a", "b"}, {"learned"}, &message));
  EXPECT_NE(message.find("plans = absent in a"), std::string::npos) << message;
}

TEST(Deduplicate, WallClockDifferencesAreSameResultsAndCompleteCopiesWin) {
  const std::vector<RunResult> runs = {
      {2, "learned", false, {}},                                 // 0: incomplete copy.
      {1, "learned", true, {{"merges", 4.0}, {"wall_s", 1.0}}},  // 1
      {2, "learned", true, {{"merges", 3.0}}},                   // 2: beats 0.
      {1, "learned", true, {{"merges", 4.0}, {"wall_s", 2.0}}},  // 3: same result as 1.
      {1, "fixed:0.5", true, {{"merges", 6.0}}},                 // 4
      {2, "fixed:0.5", false, {}},                               // 5
      {2, "fixed:0.5", false, {}},                               // 6: the first is kept.
  };
  std::string message;
  const auto kept =
      Deduplicate(runs, {"a", "a", "b", "b", "a", "a", "b"}, {"fixed:0.5", "learned"}, &message);
  ASSERT_TRUE(kept) << message;
  // Seed-major, policies in the given order.
  EXPECT_EQ(*kept, (std::vector<std::size_t>{4, 1, 5, 2}));
}

TEST(LargestPeakMerge, SkipsNonFiniteAndTakesTheEarliestOfEqualPeaks) {
  EXPECT_FALSE(LargestPeakMerge({}));
  EXPECT_FALSE(LargestPeakMerge({kNaN, kNaN}));
  EXPECT_EQ(LargestPeakMerge({0.7, kNaN, 2.5, 1.0, 2.5}), 2u);
  EXPECT_EQ(LargestPeakMerge({kNaN, 0.1}), 1u);
}

PairedDifference Difference(double base_mean, double treat_mean, double rel_lo, double rel_hi,
                            std::size_t pairs) {
  PairedDifference d;
  d.status = PairedStatus::kOk;
  d.pairs = pairs;
  d.baseline_mean = base_mean;
  d.treatment_mean = treat_mean;
  d.mean_difference = treat_mean - base_mean;
  d.relative_difference = d.mean_difference / base_mean;
  d.relative_ci_low = rel_lo;
  d.relative_ci_high = rel_hi;
  return d;
}

TEST(ChangeSentence, MissingComparisonIsSaid) {
  PairedDifference d;
  d.status = PairedStatus::kNoPairs;
  d.message = "no seed completed under both policies";
  const std::string s = ChangeSentence("learned", "the peak", d, 0.95);
  EXPECT_NE(s.find("cannot be stated: no seed completed under both policies"), std::string::npos)
      << s;
}

TEST(ChangeSentence, ALoweringIsStatedAsAPositivePercentWithItsInterval) {
  // 1.78 -> 0.47: (0.47 - 1.78) / 1.78 = -73.6 %; the relative interval [-76 %, -70 %] is a
  // lowering by [70 %, 76 %].
  const PairedDifference d = Difference(1.78, 0.47, -0.76, -0.70, 10);
  EXPECT_EQ(ChangeSentence("learned", "the merging vehicles' mean peak |a|", d, 0.95),
            "learned lowers the merging vehicles' mean peak |a| by 73.6 % (95 % CI [70.0 %, "
            "76.0 %], 10 paired seeds).");
}

TEST(ChangeSentence, ARaiseWhoseIntervalIncludesZeroSaysSo) {
  const PairedDifference d = Difference(2.0, 2.1, -0.02, 0.12, 1);
  EXPECT_EQ(ChangeSentence("optimal", "the spacing", d, 0.9),
            "optimal raises the spacing by 5.0 % (90 % CI [-2.0 %, 12.0 %], 1 paired seed); the "
            "interval includes no change.");
}

TEST(ChangeSentence, NoDifferenceInAnySeedIsUnchangedAndNoNegativeZeroIsPrinted) {
  PairedDifference same = Difference(4.0, 4.0, 0.0, 0.0, 3);
  same.ci_low = same.ci_high = 0.0;
  EXPECT_EQ(ChangeSentence("learned", "the peak", same, 0.95),
            "learned leaves the peak unchanged (equal in each of 3 paired seeds).");
  // A relative interval ending at -1e-4 % rounds to 0.0, not -0.0.
  PairedDifference d = Difference(2.0, 1.8, -0.2, -1e-6, 5);
  d.ci_low = -0.4;
  d.ci_high = -2e-6;
  EXPECT_EQ(ChangeSentence("learned", "the peak", d, 0.95),
            "learned lowers the peak by 10.0 % (95 % CI [0.0 %, 20.0 %], 5 paired seeds).");
}

TEST(FewSeedsWarning, SaysHowManyIntervalsRestOnFewerThanTenSeeds) {
  // Three intervals over 2, 9 and 10 paired seeds, one comparison without pairs (not counted).
  PairedDifference none;
  none.status = PairedStatus::kNoPairs;
  const std::vector<PairedDifference> some{Difference(1.0, 2.0, 0.5, 1.5, 2),
                                           Difference(1.0, 2.0, 0.5, 1.5, 9),
                                           Difference(1.0, 2.0, 0.5, 1.5, 10), none};
  EXPECT_EQ(FewSeedsWarning(some).rfind("Warning: 2 of the 3 intervals rest on fewer than 10 "
                                        "paired seeds (the fewest: 2); ",
                                        0),
            0u)
      << FewSeedsWarning(some);
  // Ten seeds or more everywhere, or nothing with an interval: no warning.
  EXPECT_EQ(FewSeedsWarning({Difference(1.0, 2.0, 0.5, 1.5, 10), none}), "");
  EXPECT_EQ(FewSeedsWarning({}), "");
}

TEST(WidenedRange, ANegligibleSpanIsWidenedAroundTheDataAndAWideOneIsLeftToGnuplot) {
  // 1e-4 around 2 s: drawn over 10 % of 2 s, centred.
  const std::optional<AxisRange> narrow = WidenedRange(2.0 - 5e-5, 2.0 + 5e-5);
  ASSERT_TRUE(narrow.has_value());
  EXPECT_NEAR(narrow->lo, 1.9, 1e-5);  // 10 % of 2.00005.
  EXPECT_NEAR(narrow->hi, 2.1, 1e-5);
  // All zero: the absolute floor.
  const std::optional<AxisRange> zero = WidenedRange(0.0, 0.0);
  ASSERT_TRUE(zero.has_value());
  EXPECT_NEAR(zero->hi - zero->lo, kMinAbsoluteSpan, 1e-12);
  EXPECT_NEAR(zero->lo + zero->hi, 0.0, 1e-12);
  // A span that shows something, and no data: autoscale.
  EXPECT_FALSE(WidenedRange(1.5, 2.5).has_value());
  EXPECT_FALSE(WidenedRange(3500.0, 3900.0).has_value());
  EXPECT_FALSE(WidenedRange(std::nan(""), 1.0).has_value());
  EXPECT_FALSE(WidenedRange(2.0, 1.0).has_value());
}

}  // namespace
}  // namespace mergemu::batch
