// The control phase's laws for both roads: the main road's F_i (seed eq. (2), with or without the
// planned ramp vehicles as virtual vehicles) and each ramp vehicle's command (its cubic, the hold
// law, or nothing before the zone).
#include "mergemu/coordinator/road_control.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/model/controller.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kExact = 1e-12;  // The same closed form evaluated two ways (m/s^2).
const HoldLine kLine{150.0, 2.0};

model::PlatoonState Road(std::vector<double> x, std::vector<double> v) {
  model::PlatoonState s;
  s.position_m = Eigen::Map<Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
  s.speed_mps = Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  return s;
}

// Error paths and edges first.
TEST(MainRoadAccelerations, AnEmptyRoadGivesNoAccelerations) {
  const CoordinatorParams params;
  const model::ControllerParams controller;
  const model::PlatoonState road = Road({}, {});
  const Eigen::VectorXd mu(0);
  std::vector<VirtualState> scratch;
  Eigen::VectorXd accel = Eigen::VectorXd::Ones(3);
  MainRoadAccelerations(params, controller, {&road, &mu, {}, {}, 0.0, {}}, scratch, accel);
  EXPECT_EQ(accel.size(), 0);
}

TEST(MainRoadAccelerations, OverlappingVehiclesGiveANonFiniteForceForTheCallerToRefuse) {
  const CoordinatorParams params;
  const model::ControllerParams controller;  // L = 5 m.
  const model::PlatoonState road = Road({-10.0, -14.0}, {20.0, 20.0});
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(2, 0.5);
  std::vector<VirtualState> scratch;
  Eigen::VectorXd accel;
  MainRoadAccelerations(params, controller, {&road, &mu, {}, {}, 0.0, {}}, scratch, accel);
  EXPECT_FALSE(std::isfinite(accel(0)) && std::isfinite(accel(1)));
}

// Without cooperation the law is seed eq. (2) vehicle by vehicle, each with its own gain, its
// leader and follower, and its speed capped at v_max (the controller's state space).
TEST(MainRoadAccelerations, WithoutCooperationIsTheSeedLawWithEachVehiclesOwnGain) {
  const CoordinatorParams params;
  const model::ControllerParams controller;
  const model::PlatoonState road =
      Road({40.0, 28.0, 12.0, -30.0}, {31.0, 36.0, 22.0, 10.0});  // 36 > v_max = 35.
  Eigen::VectorXd mu(4);
  mu << 0.5, 0.1, 1.2, 0.05;
  std::vector<VirtualState> scratch;
  Eigen::VectorXd accel;
  MainRoadAccelerations(params, controller, {&road, &mu, {}, {}, 0.0, {}}, scratch, accel);
  ASSERT_EQ(accel.size(), 4);
  const double n = model::kNoNeighbour;
  const double v_max = controller.max_speed_mps;
  EXPECT_NEAR(accel(0), model::CruiseAcceleration(controller, 31.0, 0.5, n, 12.0), kExact);
  EXPECT_NEAR(accel(1), model::CruiseAcceleration(controller, v_max, 0.1, 12.0, 16.0), kExact);
  EXPECT_NEAR(accel(2), model::CruiseAcceleration(controller, 22.0, 1.2, 16.0, 42.0), kExact);
  EXPECT_NEAR(accel(3), model::CruiseAcceleration(controller, 10.0, 0.05, 42.0, n), kExact);
  EXPECT_TRUE(scratch.empty());
}

// A planned ramp vehicle whose slot is between two main-road vehicles, due at the merge point in
// 2.5 s: with cooperation the follower makes room (brakes more than the seed's law asks), within
// the planner's bounds; without it nothing changes.
TEST(MainRoadAccelerations, WithCooperationTheFollowerOfThePlannedSlotMakesRoom) {
  CoordinatorParams params;
  const model::ControllerParams controller;
  const model::PlatoonState road = Road({-20.0, -80.0}, {25.0, 25.0});  // 60 m: beyond lambda.
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(2, 0.5);
  const std::vector<std::uint64_t> keys{7, 8};
  RampPlanState state;
  state.plan = CubicTrajectory::Through(0.0, -50.0, 25.0, 2.5, 0.0, 25.0);
  state.slot_leader = 7;            // Behind the leader, ahead of the follower.
  state.cooperation_start_s = -10;  // Long ramped in: beta = 1.
  const std::vector<RampVehicle> ramp{{3, -50.0, 25.0, &state}};
  const MainRoadInput in{&road, &mu, keys, ramp, 0.0, {}};
  std::vector<VirtualState> scratch;
  Eigen::VectorXd alone;
  MainRoadAccelerations(params, controller, in, scratch, alone);
  params.cooperation.enabled = true;
  Eigen::VectorXd with;
  MainRoadAccelerations(params, controller, in, scratch, with);
  ASSERT_EQ(scratch.size(), 1U);
  EXPECT_EQ(scratch[0].slot, 1);
  EXPECT_LT(with(1), alone(1));  // The follower brakes for the virtual vehicle ahead of it.
  EXPECT_GE(with(1), params.planner.min_accel_mps2);
  EXPECT_GE(with(0), alone(0));  // The leader never brakes for one behind it.
  EXPECT_LE(with(0), params.planner.max_accel_mps2);
}

// A ramp vehicle that merged 0.5 s ago is on the main road as a real vehicle; its plan still
// guards the vehicle behind it until that one is t_min + margin behind it at the merge point.
TEST(MainRoadAccelerations, AMergedRampVehicleGuardsTheVehicleBehindIt) {
  CoordinatorParams params;
  params.cooperation.enabled = true;
  const model::ControllerParams controller;
  // The merged one 12.5 m past the merge point, its follower 30 m before it at 30 m/s: it would
  // cross 1.0 s after the merge (t_min = 2 s).
  const model::PlatoonState road = Road({12.5, -30.0}, {25.0, 30.0});
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(2, 0.5);
  const std::vector<std::uint64_t> keys{3, 8};
  RampPlanState merged;
  merged.plan = CubicTrajectory::Through(-5.0, -125.0, 25.0, -0.5, 0.0, 25.0);
  const std::vector<const RampPlanState*> plans{&merged, nullptr};
  std::vector<VirtualState> scratch;
  Eigen::VectorXd unguarded, guarded;
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, {}}, scratch, unguarded);
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, plans}, scratch, guarded);
  ASSERT_EQ(scratch.size(), 1U);
  EXPECT_TRUE(scratch[0].on_road);
  EXPECT_EQ(scratch[0].slot, 1);
  EXPECT_NEAR(guarded(0), unguarded(0), kExact);  // The merged one itself is not held.
  EXPECT_LT(guarded(1), unguarded(1));            // Its follower yields,
  EXPECT_GE(guarded(1), -params.cooperation.yield_decel_mps2 - kExact);  // at most u_y.
}

// The last vehicle on the road that merged from the ramp has its entry too (slot n: it guards
// no one), so that the push it gets as the leader of a next slot knows when it merged.
TEST(MainRoadAccelerations, AMergedRampVehicleLastOnTheRoadHasAnEntryThatGuardsNoOne) {
  CoordinatorParams params;
  params.cooperation.enabled = true;
  const model::ControllerParams controller;
  const model::PlatoonState road = Road({12.5}, {25.0});
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(1, 0.5);
  const std::vector<std::uint64_t> keys{3};
  RampPlanState merged;
  merged.plan = CubicTrajectory::Through(-5.0, -125.0, 25.0, -0.5, 0.0, 25.0);
  const std::vector<const RampPlanState*> plans{&merged};
  std::vector<VirtualState> scratch;
  Eigen::VectorXd without, with;
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, {}}, scratch, without);
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, plans}, scratch, with);
  ASSERT_EQ(scratch.size(), 1U);
  EXPECT_TRUE(scratch[0].on_road);
  EXPECT_EQ(scratch[0].slot, 1);
  EXPECT_NEAR(with(0), without(0), kExact);
  // 30 s after its merge the entry is gone (the push is in full by then).
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 30.0, plans}, scratch, with);
  EXPECT_TRUE(scratch.empty());
}

// The merge's comfort on the accelerating side: a vehicle merged from the ramp far below v*
// returns to it at no more than merge_comfort_mps2, where a main-road vehicle beside it in the
// same state is cut at u_max only; braking is not cut, and without the comfort (or without
// cooperation) the merged vehicle is cut as any other.
TEST(MainRoadAccelerations, WithTheMergesComfortAMergedVehicleAcceleratesAtMostIt) {
  CoordinatorParams params;
  params.cooperation.enabled = true;
  params.cooperation.merge_comfort_mps2 = 2.0;
  const model::ControllerParams controller;
  // 200 m apart (beyond lambda): each relaxes alone. The first two far below v*, the last
  // above it.
  const model::PlatoonState road = Road({400.0, 200.0, 0.0}, {10.0, 10.0, 34.0});
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(3, 0.5);
  const std::vector<std::uint64_t> keys{3, 4, 5};
  RampPlanState merged;
  merged.plan = CubicTrajectory::Through(-40.0, -100.0, 10.0, -30.0, 0.0, 10.0);
  const std::vector<const RampPlanState*> plans{&merged, nullptr, &merged};
  std::vector<VirtualState> scratch;
  Eigen::VectorXd with;
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, plans}, scratch, with);
  ASSERT_EQ(with.size(), 3);
  EXPECT_NEAR(with(0), 2.0, kExact);                           // Merged: the comfort.
  EXPECT_NEAR(with(1), params.planner.max_accel_mps2, kExact);  // Not merged: u_max.
  const double braking = model::CruiseAcceleration(controller, 34.0, 0.5, 200.0,
                                                   model::kNoNeighbour);
  ASSERT_LT(braking, 0.0);
  EXPECT_NEAR(with(2), braking, kExact);  // Braking is the law's.
  for (const bool cooperating : {true, false}) {
    params.cooperation.enabled = cooperating;
    params.cooperation.merge_comfort_mps2 = cooperating ? 0.0 : 2.0;
    Eigen::VectorXd without;
    MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, plans}, scratch,
                          without);
    EXPECT_NEAR(without(0), without(1), kExact) << cooperating;
    EXPECT_GT(without(0), 2.0) << cooperating;
  }
}

// A merged vehicle overlapping the one ahead keeps its non-finite force: the comfort's cut does
// not hide what the caller must refuse.
TEST(MainRoadAccelerations, TheMergesComfortLeavesANonFiniteForceToTheCaller) {
  CoordinatorParams params;
  params.cooperation.enabled = true;
  params.cooperation.merge_comfort_mps2 = 2.0;
  const model::ControllerParams controller;  // L = 5 m.
  const model::PlatoonState road = Road({-10.0, -14.0}, {20.0, 20.0});
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(2, 0.5);
  const std::vector<std::uint64_t> keys{3, 4};
  RampPlanState merged;
  merged.plan = CubicTrajectory::Through(-40.0, -200.0, 20.0, -30.0, 0.0, 20.0);
  const std::vector<const RampPlanState*> plans{&merged, &merged};
  std::vector<VirtualState> scratch;
  Eigen::VectorXd accel;
  MainRoadAccelerations(params, controller, {&road, &mu, keys, {}, 0.0, plans}, scratch, accel);
  EXPECT_FALSE(std::isfinite(accel(0)) && std::isfinite(accel(1)));
}

TEST(RampAcceleration, BeforeTheZoneWithoutAPlanSumoDrivesIt) {
  const PlannerParams p;  // Zone 250 m.
  const RampCommand c = RampAcceleration(p, kLine, RampPlanState{}, -251.0, 20.0, kInf, 0.0, 0.1);
  EXPECT_FALSE(c.accel_mps2.has_value());
  EXPECT_FALSE(c.held);
}

TEST(RampAcceleration, InTheZoneWithoutAPlanItIsTheHoldLaw) {
  const PlannerParams p;
  const RampCommand c = RampAcceleration(p, kLine, RampPlanState{}, -200.0, 12.0, -160.0, 0.0, 0.1);
  ASSERT_TRUE(c.accel_mps2.has_value());
  EXPECT_TRUE(c.held);
  EXPECT_EQ(*c.accel_mps2, HoldAcceleration(p, kLine, -200.0, 12.0, -160.0));
}

// a = (v(t + dt) - v) / dt: the speed SUMO is sent under the ballistic update is the cubic's one
// step ahead; past t_f the terminal speed is held.
TEST(RampAcceleration, APlannedVehicleFollowsItsCubicsSpeedOneStepAhead) {
  const PlannerParams p;
  RampPlanState state;
  state.plan = CubicTrajectory::Through(0.0, -200.0, 15.0, 10.0, 0.0, 25.0);
  const double dt = 0.1;
  const double v_read = 16.0;
  const RampCommand mid = RampAcceleration(p, kLine, state, -180.0, v_read, kInf, 1.0, dt);
  ASSERT_TRUE(mid.accel_mps2.has_value());
  EXPECT_FALSE(mid.held);
  EXPECT_NEAR(*mid.accel_mps2, (state.plan->Speed(1.1) - v_read) / dt, kExact);
  // Its plan applies even before the zone (a plan made earlier) and at t_f - dt / 2.
  const RampCommand last = RampAcceleration(p, kLine, state, -260.0, 24.0, kInf, 9.95, dt);
  EXPECT_NEAR(*last.accel_mps2, (25.0 - 24.0) / dt, 1e-9);
  const RampCommand after = RampAcceleration(p, kLine, state, -1.0, 25.0, kInf, 10.5, dt);
  EXPECT_NEAR(*after.accel_mps2, 0.0, 1e-9);
}

}  // namespace
}  // namespace mergemu::coordinator
