// The merge figure's choice and arithmetic, from records in memory: no files, no gnuplot.
#include "figure_merge.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "figure_metrics.hpp"
#include "figure_mu.hpp"
#include "gnuplot.hpp"

namespace mergemu::cli {
namespace {

constexpr double kExact = 1e-12;  // Sums and quotients of short decimals.

runtime::MergeRecord Merge(const std::string& vehicle, double t, double peak,
                           const std::string& leader, const std::string& follower) {
  runtime::MergeRecord r;
  r.vehicle = vehicle;
  r.actual_merge_time_s = t;
  r.peak_abs_accel_after_mps2 = peak;
  r.leader = leader;
  r.follower = follower;
  return r;
}

// A vehicle at constant acceleration a from (x0, v0) at t0, sampled every dt over [t0, t1].
void Drive(MergeFigureRun& run, const std::string& id, double t0, double t1, double dt, double x0,
           double v0, double a) {
  for (double t = t0; t <= t1 + 1e-9; t += dt) {
    const double s = t - t0;
    run.rows.push_back({t, id, runtime::Road::kMain, x0 + v0 * s + 0.5 * a * s * s, v0 + a * s,
                        runtime::kNone, runtime::kNone});
  }
}

MergeFigureRun PolicyRun(const std::string& policy) {
  MergeFigureRun run;
  run.policy = policy;
  run.dir_name = policy;
  run.complete = true;
  run.has_trajectories = true;
  return run;
}

TEST(SelectMergeFigure, NoCompleteRunOrNoPeakIsAnAbsentFigureWithTheReason) {
  MergeFigureRun incomplete = PolicyRun("fixed:0.5");
  incomplete.complete = false;
  EXPECT_EQ(SelectMergeFigure({incomplete}, 4).absent_reason, "no complete run of seed 4");
  MergeFigureRun no_peak = PolicyRun("fixed:0.5");
  no_peak.merges = {Merge("r1", 10.0, runtime::kNone, "", "")};
  EXPECT_EQ(SelectMergeFigure({no_peak}, 4).absent_reason,
            "no merge with a peak acceleration in seed 4 under fixed:0.5");
}

TEST(SelectMergeFigure, ChoosesTheBaselinesLargestPeakAndShowsThatVehicleEverywhere) {
  MergeFigureRun base = PolicyRun("fixed:0.5");
  base.merges = {Merge("r1", 10.0, 0.8, "m1", "m2"), Merge("r2", 30.0, 2.5, "m3", "m4")};
  MergeFigureRun other = PolicyRun("learned");
  // Under the other policy the same vehicle has its own neighbours; r1's bigger peak there
  // does not change the choice.
  other.merges = {Merge("r1", 10.0, 9.0, "m1", "m2"), Merge("r2", 31.0, 1.0, "m5", "")};
  MergeFigureRun missing = PolicyRun("optimal");
  missing.merges = {Merge("r1", 10.0, 1.0, "m1", "m2")};
  const auto ids = MergeFigureVehicles({base, other, missing});
  EXPECT_EQ(ids[0], (std::vector<std::string>{"r2", "m3", "m4"}));
  EXPECT_EQ(ids[1], (std::vector<std::string>{"r2", "m5"}));
  EXPECT_TRUE(ids[2].empty());

  Drive(base, "r2", 20.0, 60.0, 0.5, -100.0, 20.0, 0.5);
  Drive(other, "r2", 20.0, 60.0, 0.5, -100.0, 20.0, 0.25);
  const MergeSelection s = SelectMergeFigure({base, other, missing}, 4);
  ASSERT_TRUE(s.absent_reason.empty()) << s.absent_reason;
  EXPECT_EQ(s.vehicle, "r2");
  EXPECT_EQ(s.reference, 0u);
  ASSERT_EQ(s.panels.size(), 3u);
  EXPECT_TRUE(s.panels[1].found);
  EXPECT_EQ(s.panels[1].merge_time_s, 31.0);
  EXPECT_EQ(s.panels[1].roles.size(), 2u);  // merging, leader: no follower there.
  EXPECT_FALSE(s.panels[2].found);
  EXPECT_EQ(s.panels[2].reason, "r2 did not merge");
}

TEST(SelectMergeFigure, AccelerationIsTheSpeedDifferenceOverTheWindowOnly) {
  MergeFigureRun base = PolicyRun("fixed:0.5");
  base.merges = {Merge("r", 30.0, 1.0, "", "")};
  Drive(base, "r", 0.0, 100.0, 0.5, -300.0, 20.0, 0.2);
  const MergeSelection s = SelectMergeFigure({base}, 1);
  ASSERT_TRUE(s.absent_reason.empty());
  const MergeTrace& t = s.panels[0].traces.at(0);
  EXPECT_EQ(t.role, "merging");
  // t - t_merge in [-10, 30] s every 0.5 s: 81 samples.
  ASSERT_EQ(t.t_rel_s.size(), 81u);
  EXPECT_NEAR(t.t_rel_s.front(), -kMergeBeforeS, kExact);
  EXPECT_NEAR(t.t_rel_s.back(), kMergeAfterS, kExact);
  for (double a : t.accel_mps2) EXPECT_NEAR(a, 0.2, 1e-9);
}

TEST(SelectMergeFigure, SpacingIsFrontMinusBackAtCommonTimes) {
  MergeFigureRun base = PolicyRun("fixed:0.5");
  base.merges = {Merge("r", 30.0, 1.0, "lead", "back")};
  Drive(base, "r", 20.0, 40.0, 0.5, -200.0, 25.0, 0.0);
  Drive(base, "lead", 20.0, 40.0, 0.5, -150.0, 25.0, 0.0);  // 50 m ahead, same speed.
  Drive(base, "back", 20.0, 40.0, 0.5, -240.0, 26.0, 0.0);  // 40 m behind, closing 1 m/s.
  const MergeSelection s = SelectMergeFigure({base}, 1);
  ASSERT_EQ(s.panels[0].spacing.size(), 2u);
  const SpacingTrace& ahead = s.panels[0].spacing[0];
  const SpacingTrace& behind = s.panels[0].spacing[1];
  EXPECT_EQ(ahead.label, "leader - merging");
  for (double g : ahead.spacing_m) EXPECT_NEAR(g, 50.0, 1e-9);
  EXPECT_NEAR(behind.spacing_m.front(), 40.0, 1e-9);
  EXPECT_NEAR(behind.spacing_m.back(), 40.0 - 20.0, 1e-9);
  // The flat leader gap and the closing follower gap share one axis of at least 10 m.
  EXPECT_LE(s.spacing.lo, 20.0);
  EXPECT_GE(s.spacing.hi, 50.0);
}

TEST(SelectMergeFigure, NearConstantDataGetsAMinimumSpanNotAMagnifiedOne) {
  MergeFigureRun base = PolicyRun("fixed:0.5");
  base.merges = {Merge("r", 30.0, 1.0, "", "")};
  Drive(base, "r", 0.0, 60.0, 0.1, -300.0, 25.0, 0.0);  // Constant speed: a = 0.
  const MergeSelection s = SelectMergeFigure({base}, 1);
  EXPECT_GE(s.speed.hi - s.speed.lo, 2.0);
  EXPECT_GE(s.accel.hi - s.accel.lo, 1.0);
  EXPECT_LT(s.speed.lo, 25.0);
  EXPECT_GT(s.speed.hi, 25.0);
}

TEST(PaddedRange, WidensToTheMinimumSpanAroundTheDataThenPads) {
  const AxisRange r = PaddedRange(1.99974, 1.9999, 0.5, 0.0);
  EXPECT_NEAR(r.hi - r.lo, 0.5, kExact);
  EXPECT_NEAR(0.5 * (r.lo + r.hi), 0.5 * (1.99974 + 1.9999), kExact);
  const AxisRange wide = PaddedRange(0.0, 10.0, 1.0, 0.1);
  EXPECT_NEAR(wide.lo, -1.0, kExact);
  EXPECT_NEAR(wide.hi, 11.0, kExact);
  const AxisRange none = PaddedRange(NAN, 1.0, 2.0);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_EQ(none.hi, 2.0);
}

TEST(MetricRange, TheMergeGapOfTheIssueIsDrawnFlat) {
  const MainMetric gap{"min_merge_time_gap_s", "", "Smallest time gap at a merge", "s", 0.5};
  const AxisRange r = MetricRange(gap, {1.99974, 1.9999, NAN});
  EXPECT_GE(r.hi - r.lo, 0.5);
  // A relative floor for large values: 5 % of the magnitude.
  const MainMetric integral{"integral_sq_accel", "", "", "(m/s^2)^2 s", 0.0};
  const AxisRange big = MetricRange(integral, {1000.0, 1001.0});
  EXPECT_GE(big.hi - big.lo, 50.0);
}

TEST(LogRange, AFixedGainSpansAFactorOfFour) {
  const AxisRange r = LogRange(0.5, 0.5);
  EXPECT_NEAR(r.hi / r.lo, 4.0 * 1.15 * 1.15, 1e-9);
  EXPECT_NEAR(std::sqrt(r.lo * r.hi), 0.5, 1e-9);
  const AxisRange wide = LogRange(0.05, 2.0);
  EXPECT_NEAR(wide.lo, 0.05 / 1.15, 1e-12);
  EXPECT_NEAR(wide.hi, 2.0 * 1.15, 1e-12);
}

TEST(MergeFigureScript, ThreeRowsWithUnitsAndTheKeyOffThePlot) {
  MergeFigureRun base = PolicyRun("fixed:0.5");
  base.merges = {Merge("r", 30.0, 1.0, "lead", "")};
  Drive(base, "r", 20.0, 40.0, 0.5, -200.0, 25.0, 0.0);
  Drive(base, "lead", 20.0, 40.0, 0.5, -150.0, 25.0, 0.0);
  const std::string gp = MergeFigureScript(SelectMergeFigure({base}, 1), "title");
  EXPECT_NE(gp.find("set multiplot layout 3,1"), std::string::npos);
  EXPECT_NE(gp.find("set key outside below"), std::string::npos);
  for (const char* label : {"(m/s^2)", "speed (m/s)", "spacing along the road (m)"})
    EXPECT_NE(gp.find(label), std::string::npos) << label;
}

}  // namespace
}  // namespace mergemu::cli
