#include "mergemu/net/distribution.hpp"

#include <gtest/gtest.h>

#include "mergemu/model/params.hpp"

namespace mergemu::net {
namespace {

constexpr double kTolerance = 1e-9;

TEST(MergeDistribution, RejectsInconsistentRanges) {
  std::string message;
  MergeDistribution d;
  d.vehicles = 1;
  ASSERT_TRUE(d.Validate().has_value());
  message = d.Validate()->Message();
  EXPECT_NE(message.find("vehicles = 1"), std::string::npos);
  d = MergeDistribution{};
  d.spacing_min_m = 1.5 * d.merged_gap_min_m;
  ASSERT_TRUE(d.Validate().has_value());
  message = d.Validate()->Message();
  EXPECT_NE(message.find("spacing_min_m"), std::string::npos);
  d = MergeDistribution{};
  d.merged_speed_max_mps = d.merged_speed_min_mps - 1.0;
  ASSERT_TRUE(d.Validate().has_value());
  message = d.Validate()->Message();
  EXPECT_NE(message.find("merged_speed_max_mps"), std::string::npos);
  EXPECT_FALSE(MergeDistribution{}.Validate().has_value())
      << MergeDistribution{}.Validate()->Message();
}

TEST(MergeDistribution, SamplesLieInTheStateSpaceAndTheRanges) {
  const MergeDistribution d;
  const model::ControllerParams p;
  for (std::uint64_t i = 0; i < 500; ++i) {
    const model::PlatoonState s = SampleMerge(d, 3, i);
    ASSERT_EQ(s.position_m.size(), d.vehicles);
    EXPECT_EQ(s.position_m(0), 0.0);
    EXPECT_TRUE(model::CheckState(p, s).Ok());
    int outside_main_speeds = 0;
    for (int k = 0; k < d.vehicles; ++k) {
      if (k > 0) {
        const double gap = s.position_m(k - 1) - s.position_m(k);
        EXPECT_GE(gap, d.merged_gap_min_m - kTolerance);
        EXPECT_LE(gap, d.spacing_max_m + kTolerance);
      }
      EXPECT_GE(s.speed_mps(k), std::min(d.speed_min_mps, d.merged_speed_min_mps));
      EXPECT_LT(s.speed_mps(k), std::max(d.speed_max_mps, d.merged_speed_max_mps));
      if (s.speed_mps(k) < d.speed_min_mps || s.speed_mps(k) >= d.speed_max_mps) {
        ++outside_main_speeds;
      }
    }
    EXPECT_LE(outside_main_speeds, 1);  // Only the merged vehicle may leave the main range.
  }
}

TEST(MergeDistribution, TheMergedVehicleSplitsAMainRoadGap) {
  // With a fixed main-road spacing, the two gaps around a merged vehicle in the middle add up
  // to it, and every other gap equals it.
  MergeDistribution d;
  d.spacing_min_m = d.spacing_max_m = 50.0;
  int middle = 0;
  for (std::uint64_t i = 0; i < 200; ++i) {
    const model::PlatoonState s = SampleMerge(d, 4, i);
    int unequal = 0;
    double pair_sum = 0.0;
    for (int k = 1; k < d.vehicles; ++k) {
      const double gap = s.position_m(k - 1) - s.position_m(k);
      if (std::abs(gap - 50.0) > kTolerance) {
        ++unequal;
        pair_sum += gap;
      }
    }
    if (unequal == 2) {
      ++middle;
      EXPECT_NEAR(pair_sum, 50.0, kTolerance);
    }
    EXPECT_TRUE(unequal == 2 || unequal <= 1) << i;
  }
  EXPECT_GT(middle, 100);  // 5 of the 7 slots are between two main-road vehicles.
}

TEST(ZoneDistribution, SamplesAreAFunctionOfSeedAndIndex) {
  const ZoneDistribution box = model::BoxDistribution{};
  const ZoneDistribution merge = MergeDistribution{};
  for (const ZoneDistribution& d : {box, merge}) {
    const model::PlatoonState a = Sample(d, 9, 42), b = Sample(d, 9, 42), c = Sample(d, 9, 43);
    EXPECT_EQ(a.position_m, b.position_m);
    EXPECT_EQ(a.speed_mps, b.speed_mps);
    EXPECT_NE(a.speed_mps, c.speed_mps);
  }
  const model::PlatoonState s = Sample(box, 9, 42);
  EXPECT_EQ(s.speed_mps, model::SampleBox(model::BoxDistribution{}, 9, 42).speed_mps);
}

}  // namespace
}  // namespace mergemu::net
