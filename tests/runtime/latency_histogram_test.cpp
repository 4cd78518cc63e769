// The step-latency histogram: bucket edges, percentiles against values computed by hand, the
// Prometheus counts, and the clock that feeds it.
#include "mergemu/runtime/latency_histogram.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "mergemu/runtime/step_clock.hpp"

namespace mergemu::runtime {
namespace {

constexpr double kEdge = 1e-15;  // s: 2^(i/16) us evaluated two ways.

// 2^(i/16) us, the upper edge of bucket i.
double Edge(int i) { return 1e-6 * std::pow(2.0, i / 16.0); }

TEST(LatencyHistogram, EmptyGivesZeros) {
  const LatencyHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.Quantile(0.5), 0.0);
  EXPECT_EQ(h.max_s(), 0.0);
}

TEST(LatencyHistogram, BucketsAreSixteenPerOctaveFromOneMicrosecond) {
  EXPECT_EQ(LatencyHistogram::BucketOf(0.5e-6), 0u);
  EXPECT_EQ(LatencyHistogram::BucketOf(1e-6), 1u);
  EXPECT_EQ(LatencyHistogram::BucketOf(2e-6), 17u);  // log2(2) * 16 = 16: the 17th bucket.
  // 10 us: log2(10) * 16 = 53.15, so bucket 54, [9.94, 10.37) us.
  EXPECT_EQ(LatencyHistogram::BucketOf(10e-6), 54u);
  EXPECT_NEAR(LatencyHistogram::UpperEdgeS(54), Edge(54), kEdge);
  EXPECT_NEAR(LatencyHistogram::UpperEdgeS(54), 10.3747e-6, 1e-10);
  EXPECT_EQ(LatencyHistogram::BucketOf(1e3), LatencyHistogram::kBuckets - 1);  // Above 33 s.
  EXPECT_TRUE(std::isinf(LatencyHistogram::UpperEdgeS(LatencyHistogram::kBuckets - 1)));
}

// 100 samples of 10 us and one of 1 ms: ranks ceil(0.5 * 101) = 51 and ceil(0.99 * 101) = 100
// fall in 10 us's bucket (upper edge 10.37 us), rank ceil(0.999 * 101) = 101 is the 1 ms one,
// whose bucket edge (1024 us... 2^(160/16) = 1024 us for bucket 160) is capped at the max.
TEST(LatencyHistogram, PercentilesAreTheUpperEdgeOfTheRanksBucketCappedAtTheMax) {
  LatencyHistogram h;
  for (int i = 0; i < 100; ++i) h.Record(10e-6);
  h.Record(1e-3);
  EXPECT_EQ(h.count(), 101u);
  EXPECT_NEAR(h.Quantile(0.5), Edge(54), kEdge);
  EXPECT_NEAR(h.Quantile(0.99), Edge(54), kEdge);
  EXPECT_EQ(h.Quantile(0.999), 1e-3);
  EXPECT_EQ(h.Quantile(1.0), 1e-3);
  EXPECT_EQ(h.max_s(), 1e-3);
  EXPECT_NEAR(h.sum_s(), 100 * 10e-6 + 1e-3, 1e-15);
}

// 1000 samples 1, 2, ..., 1000 us: p50 is rank 500 (500 us, bucket 144 = [490.4, 512) us
// since log2(500) * 16 = 143.45), p99 rank 990 (990 us: log2(990) * 16 = 159.22, bucket 160,
// edge 1024 us, capped at the max 1000 us), p999 rank 999, likewise 1000 us.
TEST(LatencyHistogram, PercentilesOfAnEvenRamp) {
  LatencyHistogram h;
  for (int i = 1; i <= 1000; ++i) h.Record(i * 1e-6);
  EXPECT_NEAR(h.Quantile(0.5), Edge(144), kEdge);
  EXPECT_NEAR(h.Quantile(0.5), 512e-6, 1e-15);  // 2^(144/16) = 2^9 us.
  EXPECT_EQ(h.Quantile(0.99), 1000e-6);
  EXPECT_EQ(h.Quantile(0.999), 1000e-6);
  // An exact rank: 0.99 * 100 must be rank 99, not 100.
  LatencyHistogram hundred;
  for (int i = 0; i < 99; ++i) hundred.Record(10e-6);
  hundred.Record(5e-3);
  EXPECT_NEAR(hundred.Quantile(0.99), Edge(54), kEdge);
}

TEST(LatencyHistogram, CountsBelowTheOctaveEdges) {
  LatencyHistogram h;
  h.Record(0.5e-6);
  h.Record(1.5e-6);
  h.Record(3e-6);
  h.Record(3.9e-6);
  EXPECT_EQ(h.CountBelowEdge(1e-6), 1u);
  EXPECT_EQ(h.CountBelowEdge(2e-6), 2u);
  EXPECT_EQ(h.CountBelowEdge(4e-6), 4u);
}

TEST(StepLatency, TheWorstStepKeepsItsTimeAndPhase) {
  StepLatency l;
  l.Add(20e-6, "observe", 0.1);
  l.Add(900e-6, "planning", 0.2);
  l.Add(30e-6, "outputs", 0.3);
  l.Add(900e-6, "actuate", 0.4);  // Ties keep the first.
  EXPECT_EQ(l.histogram.count(), 4u);
  EXPECT_STREQ(l.worst_phase, "planning");
  EXPECT_EQ(l.worst_time_s, 0.2);
}

TEST(StepClock, AStepsTimeIsTheSumOfItsPhasesAndNamesTheLongest) {
  StepClock clock;
  constexpr auto kBusy = std::chrono::milliseconds(5);
  for (int step = 0; step < 3; ++step) {
    clock.BeginStep();
    { const StepClock::Scope timer(clock, Phase::kObserve); }
    if (step == 1) {
      const StepClock::Scope timer(clock, Phase::kPlanning);
      const auto until = StepClock::Clock::now() + kBusy;
      while (StepClock::Clock::now() < until) {
      }
    }
    const StepClock::StepTime t = clock.EndStep();
    if (step == 1) {
      EXPECT_EQ(t.longest, Phase::kPlanning);
      EXPECT_GE(t.total_s, 5e-3);
      EXPECT_EQ(t.control_s, t.total_s);  // No simulation phase here.
    }
  }
  EXPECT_GE(clock.total_s(Phase::kPlanning), 5e-3);
  EXPECT_GE(clock.max_control_s(), 5e-3);
  EXPECT_STREQ(ToString(Phase::kPlanning), "planning");
}

}  // namespace
}  // namespace mergemu::runtime
