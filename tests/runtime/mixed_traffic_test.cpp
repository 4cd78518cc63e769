#include "mergemu/runtime/mixed_traffic.hpp"

#include <cmath>
#include <optional>
#include <string>
#include <vector>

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

TEST(CommandDelay, NothingIsDueWhileTheLineFills) {
  CommandDelay line;
  for (std::int64_t k = 10; k < 13; ++k) {
    line.Issue(k, 0.5 * static_cast<double>(k));
    EXPECT_FALSE(line.Due(k, 3).has_value()) << k;  // Issued from step 10: due from step 13.
  }
  EXPECT_EQ(line.pending(), 3u);
}

TEST(CommandDelay, EachCommandIsAppliedDelayStepsLateInOrder) {
  // u_k = k at delay 4: the command applied at step k is u_{k-4}, every step once filled.
  constexpr int kDelay = 4;
  CommandDelay line;
  for (std::int64_t k = 0; k < 40; ++k) {
    line.Issue(k, static_cast<double>(k));
    const std::optional<double> due = line.Due(k, kDelay);
    if (k < kDelay) {
      EXPECT_FALSE(due.has_value()) << k;
    } else {
      ASSERT_TRUE(due.has_value()) << k;
      EXPECT_EQ(*due, static_cast<double>(k - kDelay));
    }
    EXPECT_LE(line.pending(), static_cast<std::size_t>(kDelay));  // Bounded: d commands held.
  }
}

TEST(CommandDelay, AStepWithoutACommandDeliversNoneDelayStepsLater) {
  // Commands at steps 0, 1, 3 (none at 2) with delay 2: due at 2, 3 and 5, nothing at 4.
  CommandDelay line;
  const std::vector<std::optional<double>> issued{-1.0, -2.0,         std::nullopt,
                                                  -3.0, std::nullopt, std::nullopt};
  std::vector<std::optional<double>> applied;
  for (std::int64_t k = 0; k < static_cast<std::int64_t>(issued.size()); ++k) {
    if (const auto u = issued[static_cast<std::size_t>(k)]) line.Issue(k, *u);
    applied.push_back(line.Due(k, 2));
  }
  const std::vector<std::optional<double>> expected{std::nullopt, std::nullopt, -1.0,
                                                    -2.0,         std::nullopt, -3.0};
  EXPECT_EQ(applied, expected);
  EXPECT_EQ(line.pending(), 0u);
}

TEST(CommandDelay, AVehicleAwayForLongerThanTheDelayForgetsItsOldCommands) {
  // A vehicle out of the view for a while (asked again only at step 20): the commands of steps
  // 0 and 1 are stale by then and are dropped, not applied.
  CommandDelay line;
  line.Issue(0, 1.0);
  line.Issue(1, 2.0);
  EXPECT_FALSE(line.Due(20, 3).has_value());
  EXPECT_EQ(line.pending(), 0u);
}

}  // namespace
}  // namespace mergemu::runtime
