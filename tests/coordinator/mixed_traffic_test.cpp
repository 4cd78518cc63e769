// The mixed-traffic filter on a controlled vehicle's command (coordinator/mixed_traffic.hpp):
// the bounds, the braking guard toward every obstacle, u_min inside L + margin of a vehicle SUMO
// drives, the floor; and the arrival time of a vehicle accelerating towards a point.
#include "mergemu/coordinator/mixed_traffic.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/coordinator/cooperation.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kExact = 1e-12;       // Same arithmetic, different path (m/s^2 or s).
constexpr double kFloorMps2 = -9.0;    // loop.fallback_decel_mps2's default.
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Filtering {
  model::ControllerParams controller;
  CooperationParams safety;
  PlannerParams bounds;
  double Filter(double law, double v, const std::vector<Obstacle>& obstacles) const {
    return MixedTrafficCommand(controller, safety, bounds, kFloorMps2, law, v, obstacles);
  }
  double Guard(const Obstacle& o, double v) const {
    return BrakingGuardAcceleration(controller, safety, o.spacing_m, v, o.speed_mps, o.accel_mps2);
  }
};

TEST(MixedTrafficCommand, AGapAtOrBelowLIsTheLowerBoundBeforeTheGuards) {
  const Filtering s;
  EXPECT_EQ(s.Filter(std::nan(""), 30.0, {}), s.bounds.min_accel_mps2);
  EXPECT_EQ(s.Filter(-kInf, 30.0, {}), s.bounds.min_accel_mps2);
  EXPECT_EQ(s.Filter(kInf, 30.0, {}), s.bounds.max_accel_mps2);
}

TEST(MixedTrafficCommand, WithoutObstaclesTheLawIsCutToTheBounds) {
  const Filtering s;
  for (const double law : {-1987.0, -4.5, -4.0, -1.0, 0.0, 2.0, 3.5, 8.0, 350.0}) {
    EXPECT_NEAR(s.Filter(law, 25.0, {}),
                std::clamp(law, s.bounds.min_accel_mps2, s.bounds.max_accel_mps2), kExact)
        << law;
  }
}

TEST(MixedTrafficCommand, AFarLeaderLeavesTheLawAlone) {
  // 200 m ahead at the same speed: the guard allows more than the law asks.
  const Filtering s;
  const Obstacle far{200.0, 30.0, 0.0, true};
  ASSERT_GT(s.Guard(far, 30.0), s.bounds.max_accel_mps2);
  EXPECT_NEAR(s.Filter(0.7, 30.0, {far}), 0.7, kExact);
}

TEST(MixedTrafficCommand, TheGuardTowardABrakingLeaderMayGoBelowTheLowerBound) {
  // 40 m behind a leader 6 m/s slower and braking at 4 m/s^2, whoever drives it: the guard's
  // braking beyond u_min is kept (down to the floor), a controlled leader included.
  const Filtering s;
  for (const bool sumo : {true, false}) {
    const Obstacle leader{40.0, 24.0, -4.0, sumo};
    const double guard = s.Guard(leader, 30.0);
    ASSERT_LT(guard, s.bounds.min_accel_mps2);
    ASSERT_GT(guard, kFloorMps2);
    EXPECT_NEAR(s.Filter(0.0, 30.0, {leader}), guard, kExact) << sumo;
  }
}

TEST(MixedTrafficCommand, InsideTheMarginOfASumoDrivenVehicleItBrakesAtLeastAtTheLowerBound) {
  // Side by side before the merge point (3 m, less than L + margin = 7 m), both accelerating:
  // the guard alone would let it follow the leader's acceleration; a SUMO-driven one is left
  // at u_min, a controlled one (which follows the seed's laws) to the guard.
  const Filtering s;
  const Obstacle beside{3.0, 15.0, 3.5, true};
  ASSERT_GT(s.Guard(beside, 14.0), s.bounds.min_accel_mps2);
  EXPECT_NEAR(s.Filter(2.0, 14.0, {beside}), s.bounds.min_accel_mps2, kExact);
  Obstacle controlled = beside;
  controlled.sumo_driven = false;
  EXPECT_NEAR(s.Filter(2.0, 14.0, {controlled}), std::min(2.0, s.Guard(controlled, 14.0)),
              kExact);
}

TEST(MixedTrafficCommand, NeverBelowTheFloorNorAboveTheUpperBound) {
  // Random laws, speeds and obstacles (seeded): the command stays in [floor, u_max], at most
  // each obstacle's guard unless the floor binds.
  const Filtering s;
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> law(-3000.0, 3000.0), v(0.0, 35.0), gap(-10.0, 80.0),
      accel(-9.0, 3.5);
  for (int k = 0; k < 20000; ++k) {
    const double speed = v(rng);
    const std::vector<Obstacle> obstacles{{gap(rng), v(rng), accel(rng), (k % 2) == 0},
                                          {gap(rng), v(rng), accel(rng), (k % 3) == 0}};
    const double a = s.Filter(law(rng), speed, obstacles);
    ASSERT_GE(a, kFloorMps2) << k;
    ASSERT_LE(a, s.bounds.max_accel_mps2) << k;
    for (const Obstacle& o : obstacles) {
      ASSERT_LE(a, std::max(s.Guard(o, speed), kFloorMps2) + kExact) << k;
    }
  }
}

TEST(ArrivalTimeS, ClosedForms) {
  EXPECT_EQ(ArrivalTimeS(0.0, 10.0, 0.0), 0.0);  // At the point.
  EXPECT_EQ(ArrivalTimeS(-5.0, 10.0, 1.0), 0.0);  // Past it.
  EXPECT_EQ(ArrivalTimeS(50.0, 0.0, 0.0), kInf);  // Standing, not accelerating.
  EXPECT_NEAR(ArrivalTimeS(60.0, 30.0, 0.0), 2.0, kExact);
  EXPECT_NEAR(ArrivalTimeS(60.0, 30.0, -2.0), 2.0, kExact);  // Braking counts as none.
  // From standing at 3.5 m/s^2: d = a t^2 / 2.
  EXPECT_NEAR(ArrivalTimeS(35.0, 0.0, 3.5), std::sqrt(2.0 * 35.0 / 3.5), kExact);
  // 24 m out at 9.6 m/s accelerating at 3.5 m/s^2: 9.6 t + 1.75 t^2 = 24.
  const double t = ArrivalTimeS(24.0, 9.6, 3.5);
  EXPECT_NEAR(9.6 * t + 1.75 * t * t, 24.0, 1e-9);
  EXPECT_LT(t, 24.0 / 9.6);
  // A tiny acceleration is the constant-speed time without cancellation.
  EXPECT_NEAR(ArrivalTimeS(60.0, 30.0, 1e-14), 2.0, 1e-12);
}

}  // namespace
}  // namespace mergemu::coordinator
