// The trip figures on hand-made readings: settle times against closed forms, the unsettled
// counted by how they ended, SUMO's time loss averaged over the vehicles that arrived.
#include "mergemu/runtime/trip_metrics.hpp"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/runtime/records.hpp"

namespace mergemu::runtime {
namespace {

constexpr double kVStar = 30.0;  // m/s.
constexpr double kDt = 0.1;      // s, the readings' step.
// Piecewise-linear speeds are interpolated exactly: only round-off remains (s).
constexpr double kExactS = 1e-9;

// Readings every kDt from `first_s` of `speed(t - merge_s)` over `span_s`.
template <typename Speed>
SettleTrack Track(double merge_s, double first_s, double span_s, Speed speed) {
  SettleTrack track;
  StartSettling(track, merge_s);
  for (int k = 0; first_s + k * kDt <= first_s + span_s + 1e-9; ++k) {
    const double t = first_s + k * kDt;
    AddSettleReading(track, kVStar, t, speed(t - merge_s));
  }
  return track;
}

VehicleMetrics Merged(const SettleTrack& track, bool left) {
  VehicleMetrics v;
  v.merged = true;
  v.settle = track;
  v.left = left;
  return v;
}

TEST(Settling, ReadingsBeforeTheMergeNonFiniteOrOutOfOrderAreIgnored) {
  SettleTrack track;
  AddSettleReading(track, kVStar, 1.0, kVStar);  // Not merged yet.
  EXPECT_EQ(OutcomeOf(track, false), SettleOutcome::kNotMerged);
  EXPECT_TRUE(std::isnan(SettleTime(track)));
  StartSettling(track, 5.0);
  AddSettleReading(track, kVStar, 5.1, kVStar - 3.0);
  AddSettleReading(track, kVStar, 5.2, std::nan(""));  // No speed: skipped.
  AddSettleReading(track, kVStar, 5.1, kVStar);        // Not later than the last.
  AddSettleReading(track, kVStar, 5.0, kVStar);        // Earlier.
  EXPECT_EQ(OutcomeOf(track, false), SettleOutcome::kUnsettledAtEnd);
  EXPECT_TRUE(std::isnan(SettleTime(track)));
}

TEST(Settling, NeverWithinTheBandIsCountedByHowTheVehicleEnded) {
  const SettleTrack slow = Track(10.0, 10.05, 30.0, [](double) { return kVStar - 1.5; });
  EXPECT_EQ(OutcomeOf(slow, true), SettleOutcome::kLeftUnsettled);
  EXPECT_EQ(OutcomeOf(slow, false), SettleOutcome::kUnsettledAtEnd);
  EXPECT_STREQ(ToString(OutcomeOf(slow, true)), "left_unsettled");
  const std::vector<VehicleMetrics> vehicles = {Merged(slow, true), Merged(slow, false)};
  const TripFigures f = SummariseTrips(vehicles);
  EXPECT_EQ(f.settled_merges, 0);
  EXPECT_EQ(f.unsettled_left, 1);
  EXPECT_EQ(f.unsettled_at_end, 1);
  EXPECT_TRUE(std::isnan(f.settle_time_median_s));
  EXPECT_TRUE(std::isnan(f.settle_time_max_s));
}

TEST(Settling, LeavingTheBandAtTheLastReadingIsNotSettled) {
  // Within the band for 20 s, then 1.2 m/s above it at the last reading.
  const SettleTrack track =
      Track(0.0, 0.1, 20.0, [](double t) { return t < 19.95 ? kVStar : kVStar + 1.2; });
  EXPECT_EQ(OutcomeOf(track, true), SettleOutcome::kLeftUnsettled);
}

TEST(Settling, AtTheDesiredSpeedFromTheMergeOnSettlesAtZero) {
  const SettleTrack track = Track(12.34, 12.4, 25.0, [](double) { return kVStar; });
  EXPECT_EQ(OutcomeOf(track, true), SettleOutcome::kSettled);
  EXPECT_EQ(SettleTime(track), 0.0);
  // Anywhere within the band counts, its edges included.
  const SettleTrack edge = Track(3.0, 3.05, 10.0, [](double) { return kVStar - kSettleBandMps; });
  EXPECT_EQ(SettleTime(edge), 0.0);
}

TEST(Settling, ConstantAccelerationIntoTheBandSettlesWhenItCrossesTheEdge) {
  // v = v* - 4 + 1 m/s^2 (t - t_m) up to v*, then v*: within 1 m/s of v* from t_m + 3 s on,
  // between two readings (the merge falls between steps).
  const SettleTrack up =
      Track(10.03, 10.1, 20.0, [](double t) { return std::min(kVStar, kVStar - 4.0 + t); });
  EXPECT_EQ(OutcomeOf(up, false), SettleOutcome::kSettled);
  EXPECT_NEAR(SettleTime(up), 3.0, kExactS);
  // From above: v = v* + 2.5 - 0.5 (t - t_m) down to v*: the upper edge at t_m + 3 s.
  const SettleTrack down =
      Track(4.0, 4.07, 20.0, [](double t) { return std::max(kVStar, kVStar + 2.5 - 0.5 * t); });
  EXPECT_NEAR(SettleTime(down), 3.0, kExactS);
}

TEST(Settling, AnOvershootCountsFromTheLastEntryIntoTheBand) {
  // Up through the band at 1 m/s^2 from v* - 3 to v* + 2 (t_m + 5 s), back down at 1 m/s^2 to
  // v*: within the band again from t_m + 6 s on.
  const auto speed = [](double t) {
    return t < 5.0 ? kVStar - 3.0 + t : std::max(kVStar, kVStar + 2.0 - (t - 5.0));
  };
  const SettleTrack track = Track(0.0, 0.05, 30.0, speed);
  EXPECT_NEAR(SettleTime(track), 6.0, kExactS);
}

TEST(Settling, ExponentialApproachMatchesItsClosedForm) {
  // The settled tail of the controller (docs/model.md): v = v* + e exp(-k t), so |v - v*| = 1
  // m/s at t = ln(|e| / 1) / k. Linear interpolation between readings of the convex curve
  // errs by at most dt^2 |v''| / (8 |v'|) = 2.5e-4 s here.
  constexpr double kE = -5.0;
  constexpr double kK = 0.2;  // 1/s.
  constexpr double kInterpolationS = 1e-3;
  const SettleTrack track =
      Track(0.0, kDt, 40.0, [](double t) { return kVStar + kE * std::exp(-kK * t); });
  EXPECT_NEAR(SettleTime(track), std::log(std::abs(kE) / kSettleBandMps) / kK, kInterpolationS);
}

TEST(TripFigures, MedianAndMaxOverSettledMergesOnly) {
  std::vector<VehicleMetrics> vehicles;
  for (double settle_s : {0.0, 3.05, 1.05, 5.05}) {
    vehicles.push_back(
        Merged(Track(0.0, kDt, 20.0,
                     [settle_s](double t) { return t < settle_s ? kVStar - 2.0 : kVStar; }),
               true));
  }
  // Readings every 0.1 s jump from v* - 2 to v* around settle_s: the edge (v* - 1) half way.
  vehicles.push_back(Merged(Track(0.0, kDt, 20.0, [](double) { return kVStar + 3.0; }), false));
  vehicles.push_back(VehicleMetrics{});  // Never merged: in no count.
  const TripFigures f = SummariseTrips(vehicles);
  EXPECT_EQ(f.settled_merges, 4);
  EXPECT_EQ(f.unsettled_left, 0);
  EXPECT_EQ(f.unsettled_at_end, 1);
  // Settle times 0, 1.05, 3.05, 5.05 s: the median is the mean of the middle two.
  EXPECT_NEAR(f.settle_time_median_s, (1.05 + 3.05) / 2.0, kExactS);
  EXPECT_NEAR(f.settle_time_max_s, 5.05, kExactS);
}

TEST(TripFigures, TimeLossIsTheMeanOverTheArrivedVehiclesWithAReading) {
  const auto vehicle = [](bool arrived, double time_loss_s) {
    VehicleMetrics v;
    v.left = arrived;
    v.arrived = arrived;
    v.time_loss_s = time_loss_s;
    return v;
  };
  EXPECT_TRUE(std::isnan(SummariseTrips({}).time_loss_mean_s));
  const std::vector<VehicleMetrics> vehicles = {
      vehicle(true, 2.0), vehicle(true, -1.0),
      vehicle(false, 10.0),   // Still on the road: its trip is not over.
      vehicle(true, kNone)};  // Arrived without a reading (in and out within one step).
  const TripFigures f = SummariseTrips(vehicles);
  EXPECT_EQ(f.time_loss_vehicles, 2);
  EXPECT_DOUBLE_EQ(f.time_loss_mean_s, 0.5);
}

}  // namespace
}  // namespace mergemu::runtime
