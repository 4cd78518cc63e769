#include "mergemu/runtime/mixed_traffic.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace mergemu::runtime {
namespace {

constexpr double kExact = 1e-12;  // m/s^2: closed forms evaluated the same way.

std::string Id(int k) { return "veh." + std::to_string(k); }

TEST(DrawnControlled, EveryVehicleAtOneAndNoneAtZero) {
  for (int k = 0; k < 1000; ++k) {
    EXPECT_TRUE(DrawnControlled(1.0, 7, Id(k)));
    EXPECT_FALSE(DrawnControlled(0.0, 7, Id(k)));
  }
}

TEST(DrawnControlled, TheShareIsThePenetrationAndTheDrawIsTheSeeds) {
  // 20,000 ids at P = 0.3: the share's standard deviation is sqrt(0.3 0.7 / 20000) = 0.0032.
  constexpr int kIds = 20000;
  constexpr double kShareTolerance = 0.015;  // About 4.6 standard deviations.
  int controlled = 0, same = 0, other_seed_same = 0;
  for (int k = 0; k < kIds; ++k) {
    const bool c = DrawnControlled(0.3, 42, Id(k));
    controlled += c ? 1 : 0;
    same += c == DrawnControlled(0.3, 42, Id(k)) ? 1 : 0;
    other_seed_same += c == DrawnControlled(0.3, 43, Id(k)) ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(controlled) / kIds, 0.3, kShareTolerance);
  EXPECT_EQ(same, kIds);  // A pure function of (P, seed, id).
  // Another seed is another draw: independent draws agree with probability 0.3^2 + 0.7^2.
  EXPECT_NEAR(static_cast<double>(other_seed_same) / kIds, 0.58, 2 * kShareTolerance);
}

TEST(DrawnControlled, ARaisedPenetrationKeepsTheVehiclesItControlled) {
  // u < 0.25 implies u < 0.5: the sets are nested, so a sweep adds vehicles, never swaps them.
  for (int k = 0; k < 2000; ++k) {
    if (DrawnControlled(0.25, 5, Id(k))) {
      EXPECT_TRUE(DrawnControlled(0.5, 5, Id(k))) << Id(k);
    }
  }
}

TEST(LaggedAcceleration, NoLagIsTheCommandItselfBitForBit) {
  for (const double u : {-4.0, -0.1234567, 0.0, 3.5, 1e-17}) {
    EXPECT_EQ(LaggedAcceleration(2.75, u, 0.0, 0.1), u);
  }
  // A non-finite command passes through to the fallback check unchanged.
  EXPECT_TRUE(std::isnan(LaggedAcceleration(1.0, std::nan(""), 0.5, 0.1)));
  EXPECT_EQ(LaggedAcceleration(std::nan(""), 2.0, 0.5, 0.1), 2.0);
}

TEST(LaggedAcceleration, AConstantCommandIsApproachedGeometrically) {
  // a_k = u + (a_0 - u) (1 - alpha)^k, alpha = dt / (tau + dt); tau = dt halves the gap a step.
  const double tau = 0.5, dt = 0.1, u = 2.0;
  const double alpha = dt / (tau + dt);
  double a = -1.0;
  for (int k = 1; k <= 30; ++k) {
    a = LaggedAcceleration(a, u, tau, dt);
    EXPECT_NEAR(a, u + (-1.0 - u) * std::pow(1.0 - alpha, k), kExact) << k;
  }
  EXPECT_NEAR(LaggedAcceleration(0.0, 1.0, 0.1, 0.1), 0.5, kExact);
}

}  // namespace
}  // namespace mergemu::runtime
