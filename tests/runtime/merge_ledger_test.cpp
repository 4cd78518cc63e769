// The ledger's count of gain decisions by kind, as summary.json and /metrics report them.
#include "mergemu/runtime/merge_ledger.hpp"

#include <gtest/gtest.h>

namespace mergemu::runtime {
namespace {

constexpr double kTolerance = 1e-15;

TEST(MergeLedger, CountsTheWrittenGainDecisionsByKindWithTheirTimes) {
  RunMetrics metrics;
  MergeLedger ledger(10.0, 5.0, metrics, nullptr);
  const coordinator::RampPlanState schedule;
  const struct {
    const char* decision;
    double latency_s;
  } merges[] = {{"network", 1e-4}, {"optimiser", 3e-3}, {"network", 2e-4}, {"", 0.0}};
  double t = 1.0;
  for (const auto& m : merges) {
    const MergeLedger::Handle h = ledger.OnCrossing("ramp", t, true, schedule, 30.0, "learned");
    MergeRecord* r = ledger.Find(h);
    ASSERT_NE(r, nullptr);
    r->gain_decision = m.decision;
    r->policy_latency_s = m.latency_s;
    t += 3.0;
  }
  // Nothing is counted before its record is written.
  EXPECT_TRUE(metrics.gain_decisions.empty());
  ledger.Flush(t);
  ASSERT_EQ(metrics.gain_decisions.size(), 2u);  // A record without a zone has no decision.
  const GainDecisionStats& network = metrics.gain_decisions.at("network");
  EXPECT_EQ(network.count, 2);
  EXPECT_NEAR(network.total_s, 3e-4, kTolerance);
  EXPECT_NEAR(network.max_s, 2e-4, kTolerance);
  EXPECT_EQ(metrics.gain_decisions.at("optimiser").count, 1);
}

}  // namespace
}  // namespace mergemu::runtime
