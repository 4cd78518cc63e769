#include "mergemu/runtime/served_demand.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace mergemu::runtime {
namespace {

constexpr double kExact = 1e-12;
constexpr double kQuantile = 1e-9;  // Interpolated quantiles: a few roundings.

// Error paths first: with nothing seen the figures are counts of zero and undefined delays.
TEST(ServedDemand, NothingSeenLeavesTheDelaysUndefined) {
  const ServedDemand d(30.0, 300.0);
  const ServedDemandFigures f = d.Figures(600.0);
  EXPECT_EQ(f.ramp_entered, 0);
  EXPECT_EQ(f.ramp_departed, 0);
  EXPECT_TRUE(std::isnan(f.ramp_delay_median_s));
  EXPECT_TRUE(std::isnan(f.main_delay_mean_s));
  EXPECT_EQ(f.throughput_vph, 0.0);
  EXPECT_EQ(d.Figures(0.0).throughput_vph, 0.0);  // No time simulated: no rate.
}

TEST(ServedDemand, RampDelayIsTimeInZoneMinusFreeFlow) {
  ServedDemand d(30.0, 300.0);
  // Delays 0, 1, 2, ..., 19 s: median 9.5, p95 (linear interpolation) 18.05.
  for (int k = 0; k < 20; ++k) {
    const std::string id = "r" + std::to_string(k);
    d.OnRampEntered(id, 10.0 * k, 8.0);
    d.OnRampEntered(id, 10.0 * k + 5.0, 99.0);  // Seen again: the first entry counts.
    d.OnCrossing(id, 10.0 * k + 8.0 + k, true);
  }
  d.OnRampEntered("early", 400.0, 8.0);
  d.OnCrossing("early", 405.0, true);  // Faster than free flow: no delay, not a negative one.
  d.OnRampEntered("stuck", 500.0, 8.0);
  d.OnRampEntered("gone", 500.0, 8.0);
  d.OnLeft("gone");  // Left without merging (a teleport, a vanished vehicle).
  for (int k = 0; k < 24; ++k) d.OnRampDeparted();  // One more still upstream of the zone.
  const ServedDemandFigures f = d.Figures(600.0);
  EXPECT_EQ(f.ramp_departed, 24);
  EXPECT_EQ(f.ramp_entered, 23);
  EXPECT_EQ(f.ramp_merged, 21);
  EXPECT_EQ(f.ramp_unserved, 2);
  EXPECT_NEAR(f.ramp_delay_median_s, 9.0, kExact);
  EXPECT_NEAR(f.ramp_delay_max_s, 19.0, kExact);
  EXPECT_EQ(f.crossings, 21);
  EXPECT_NEAR(f.throughput_vph, 126.0, kExact);  // 21 crossings in 600 s.
}

TEST(ServedDemand, RampDelayQuantiles) {
  ServedDemand d(30.0, 300.0);
  for (int k = 0; k < 20; ++k) {
    const std::string id = "r" + std::to_string(k);
    d.OnRampEntered(id, 0.0, 0.0);
    d.OnCrossing(id, k, true);
  }
  const ServedDemandFigures f = d.Figures(600.0);
  EXPECT_NEAR(f.ramp_delay_median_s, 9.5, kQuantile);
  EXPECT_NEAR(f.ramp_delay_p95_s, 18.05, kQuantile);
}

TEST(ServedDemand, MainDelayIsLostTimeAgainstTheDesiredSpeed) {
  ServedDemand d(30.0, 300.0);
  // 10 s at 15 m/s loses 5 s; readings past 300 m do not count.
  for (int k = 0; k < 100; ++k) d.OnMainStep("m", -100.0 + 1.5 * k, 15.0, 0.1);
  d.OnMainStep("m", 301.0, 0.0, 100.0);
  d.OnLeft("m");                          // Final; counted once.
  d.OnMainStep("fast", 0.0, 30.0, 10.0);  // At v*: no delay, still present at the end.
  const ServedDemandFigures f = d.Figures(600.0);
  EXPECT_EQ(f.main_vehicles, 2);
  EXPECT_NEAR(f.main_delay_mean_s, 2.5, kQuantile);
  EXPECT_EQ(f.crossings, 0);  // Steps are not crossings.
}

TEST(ServedDemand, QueueIsTheHeldVehiclesPerStep) {
  ServedDemand d(30.0, 300.0);
  for (int k = 0; k < 10; ++k) d.OnQueue(k % 2 == 0 ? 0 : 3);
  const ServedDemandFigures f = d.Figures(1.0);
  EXPECT_NEAR(f.ramp_queue_mean, 1.5, kExact);
  EXPECT_EQ(f.ramp_queue_max, 3);
}

}  // namespace
}  // namespace mergemu::runtime
