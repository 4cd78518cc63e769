// The hold law of an unplanned ramp vehicle: where it stops, when it starts braking, its bounds.
#include "mergemu/coordinator/hold.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace mergemu::coordinator {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kExact = 1e-12;  // Closed forms evaluated the same way (m/s^2).
const HoldLine kLine{150.0, 2.0};

TEST(HoldAcceleration, BrakesAtOnceAtUMinWhenAtOrPastItsStopLine) {
  const PlannerParams p;
  // Behind a vehicle at -155 m the stop line is -165 m (s_bar = 10 m); at -160 m it is past it.
  EXPECT_EQ(HoldAcceleration(p, kLine, -160.0, 5.0, -155.0), p.min_accel_mps2);
  EXPECT_EQ(HoldAcceleration(p, kLine, -165.0, 5.0, -155.0), p.min_accel_mps2);
}

TEST(HoldAcceleration, CruisesUntilTheNeededDecelerationPassesTheThreshold) {
  const PlannerParams p;
  // 99 m before the hold line: 9 m/s needs 81 / 198 = 0.41 m/s^2 (cruise), 10 m/s needs
  // 100 / 198 = 0.505 (brake).
  EXPECT_EQ(HoldAcceleration(p, kLine, -249.0, 9.0, kInf), 0.0);
  EXPECT_NEAR(HoldAcceleration(p, kLine, -249.0, 10.0, kInf), -100.0 / 198.0, kExact);
}

TEST(HoldAcceleration, StopsAtTheHoldLineThenTheMarginOnceMovedPastIt) {
  const PlannerParams p;
  // Before the hold line: v^2 / (2 d) with d = 90 m.
  EXPECT_NEAR(HoldAcceleration(p, kLine, -240.0, 20.0, kInf), -400.0 / 180.0, kExact);
  // Past it (a vehicle that was planned and dropped): the line is the margin, 2 m before 0.
  EXPECT_NEAR(HoldAcceleration(p, kLine, -100.0, 20.0, kInf), -400.0 / 196.0, kExact);
}

TEST(HoldAcceleration, StopsStandstillGapBehindTheRampVehicleAhead) {
  const PlannerParams p;
  // Ahead at -160 m: line -170 m, nearer than the hold line; d = 30 m.
  EXPECT_NEAR(HoldAcceleration(p, kLine, -200.0, 12.0, -160.0), -144.0 / 60.0, kExact);
}

TEST(HoldAcceleration, NeverBrakesHarderThanUMin) {
  const PlannerParams p;
  EXPECT_EQ(HoldAcceleration(p, kLine, -160.0, 30.0, kInf), p.min_accel_mps2);  // Needs 45.
}

// Driven by its own law under the ballistic update, a held vehicle comes to rest before its
// line and close to it (the law is the constant deceleration that stops there).
TEST(HoldAcceleration, DrivenByTheLawTheVehicleStopsJustBeforeTheLine) {
  const PlannerParams p;
  constexpr double kDt = 0.1;
  constexpr double kCloseEnough = 1.0;  // m: the discrete law brakes a little early.
  // m: the last step, clamped at v = 0, moves v dt / 2 instead of v^2 / (2 |a|), at most
  // |a| dt^2 / 8 further (1.4 mm here).
  constexpr double kLastStepOvershoot = 2e-3;
  double x = -250.0, v = 15.0;
  for (int k = 0; k < 2000 && v > 1e-9; ++k) {
    const double a = HoldAcceleration(p, kLine, x, v, kInf);
    const double v_next = std::max(0.0, v + a * kDt);
    x += 0.5 * (v + v_next) * kDt;
    v = v_next;
    ASSERT_LE(x, -kLine.distance_m + kLastStepOvershoot) << "passed the hold line at step " << k;
  }
  EXPECT_LT(v, 0.5);
  EXPECT_GT(x, -kLine.distance_m - kCloseEnough);
}

}  // namespace
}  // namespace mergemu::coordinator
