#include "mergemu/model/sampling.hpp"

#include <gtest/gtest.h>

namespace mergemu::model {
namespace {

TEST(BoxDistribution, RejectsInvertedRanges) {
  BoxDistribution box;
  box.speed_max_mps = 20.0;
  std::string message;
  ASSERT_TRUE(box.Validate().has_value());
  message = box.Validate()->Message();
  EXPECT_NE(message.find("speed_max_mps = 20"), std::string::npos);
  box = {};
  box.vehicles = 0;
  ASSERT_TRUE(box.Validate().has_value());
  message = box.Validate()->Message();
  EXPECT_NE(message.find("vehicles"), std::string::npos);
}

TEST(SampleBox, IsAPureFunctionOfSeedAndIndex) {
  const BoxDistribution box;
  const PlatoonState a = SampleBox(box, 42, 17);
  const PlatoonState b = SampleBox(box, 42, 17);
  EXPECT_EQ(a.position_m, b.position_m);
  EXPECT_EQ(a.speed_mps, b.speed_mps);
  EXPECT_NE(SampleBox(box, 42, 18).speed_mps, a.speed_mps);
  EXPECT_NE(SampleBox(box, 43, 17).speed_mps, a.speed_mps);
}

TEST(SampleBox, DrawsInsideTheBox) {
  const BoxDistribution box;
  for (std::uint64_t i = 0; i < 500; ++i) {
    const PlatoonState s = SampleBox(box, 1, i);
    ASSERT_EQ(s.position_m.size(), box.vehicles);
    EXPECT_EQ(s.position_m(0), 0.0);
    for (int k = 0; k < box.vehicles; ++k) {
      EXPECT_GE(s.speed_mps(k), box.speed_min_mps);
      EXPECT_LT(s.speed_mps(k), box.speed_max_mps);
      if (k > 0) {
        const double gap = s.position_m(k - 1) - s.position_m(k);
        EXPECT_GE(gap, box.spacing_min_m);
        EXPECT_LT(gap, box.spacing_max_m);
      }
    }
  }
}

TEST(SplitMix64, UniformCoversTheIntervalEvenly) {
  SplitMix64 rng(3);
  constexpr int kDraws = 100000;
  constexpr int kBins = 10;
  int bins[kBins] = {};
  for (int i = 0; i < kDraws; ++i) {
    const double u = rng.Uniform(0.0, 1.0);
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ++bins[static_cast<int>(u * kBins)];
  }
  // Each bin expects 10,000 with a standard deviation of about 95: 6 sigma either way.
  for (int b : bins) EXPECT_NEAR(b, kDraws / kBins, 600);
}

}  // namespace
}  // namespace mergemu::model
