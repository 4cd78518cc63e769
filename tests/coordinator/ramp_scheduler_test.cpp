// The ramp's merge schedule without a simulation: the zone test, when the scheduler is needed,
// first in, first out, the recheck against new arrivals, and the terminal-speed fallback.
#include "mergemu/coordinator/ramp_scheduler.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/coordinator/terminal_speed.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kNow = 100.0;
constexpr double kMatchTolerance = 1e-9;  // m/s: a candidate reproduced exactly.

CoordinatorParams FixedTerminalSpeed(double v_f) {
  CoordinatorParams p;
  p.terminal_speed.policy = TerminalSpeedMode::kFixed;
  p.terminal_speed.fixed_mps = v_f;
  return p;
}

ScheduleRules Rules() {
  ScheduleRules r;
  r.desired_speed_mps = 30.0;
  r.terminal_speed_step_mps = 1.0;
  r.replan_interval_s = 1.0;
  return r;
}

// Ramp vehicles (most downstream first) over states the test keeps.
struct Ramp {
  std::vector<RampPlanState> states;
  std::vector<RampVehicle> vehicles;
  void Add(double x, double v) {
    states.reserve(8);  // Pointers into it stay valid.
    states.emplace_back();
    vehicles.push_back({vehicles.size(), x, v, nullptr});
    for (std::size_t i = 0; i < vehicles.size(); ++i) vehicles[i].state = &states[i];
  }
};

TEST(InRampZone, IsTheHalfOpenIntervalBeforeTheMergePoint) {
  const PlannerParams p;  // 250 m.
  EXPECT_TRUE(InRampZone(p, -250.0));
  EXPECT_TRUE(InRampZone(p, -1e-9));
  EXPECT_FALSE(InRampZone(p, 0.0));
  EXPECT_FALSE(InRampZone(p, -250.001));
}

TEST(AssessRamp, WantsAPlanOnlyForAnUnplannedVehicleInTheZoneWhoseWaitIsOver) {
  const PlannerParams p;
  Ramp ramp;
  ramp.Add(-300.0, 20.0);  // Upstream of the zone.
  EXPECT_FALSE(AssessRamp(p, ramp.vehicles, kNow).wants_plan);
  ramp.Add(-200.0, 20.0);
  ramp.states[1].next_plan_time_s = kNow + 0.5;
  EXPECT_FALSE(AssessRamp(p, ramp.vehicles, kNow).wants_plan);
  EXPECT_TRUE(AssessRamp(p, ramp.vehicles, kNow + 0.5).wants_plan);
  EXPECT_FALSE(AssessRamp(p, ramp.vehicles, kNow + 0.5).has_plans);
  EXPECT_FALSE(AssessRamp(p, ramp.vehicles, kNow).NeedsSchedule(/*main_road_changed=*/true));
}

TEST(ScheduleRamp, PlansTheZoneFirstInFirstOut) {
  const CoordinatorParams p = FixedTerminalSpeed(28.0);
  Ramp ramp;
  ramp.Add(-150.0, 25.0);
  ramp.Add(-230.0, 25.0);
  const ScheduleResult r = ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow);
  EXPECT_EQ(r.plans, 2);
  EXPECT_FALSE(r.infeasible);
  ASSERT_TRUE(ramp.states[0].plan && ramp.states[1].plan);
  // The second merges after the first, at least t_min later (the lateral constraint).
  EXPECT_GE(ramp.states[1].plan->end_time_s() - ramp.states[0].plan->end_time_s(),
            p.planner.min_time_gap_s - p.planner.tolerance_s);
  EXPECT_EQ(ramp.states[0].plan_time_s, kNow);
  EXPECT_EQ(ramp.states[0].terminal_speed_mps, 28.0);
  EXPECT_EQ(ramp.states[0].drawn_terminal_speed_mps, 28.0);
  EXPECT_TRUE(AssessRamp(p.planner, ramp.vehicles, kNow).has_plans);
}

TEST(ScheduleRamp, AnInfeasibleVehicleWaitsAndThoseBehindWaitForIt) {
  const CoordinatorParams p = FixedTerminalSpeed(28.0);
  Ramp ramp;
  ramp.Add(-150.0, 40.0);  // Above v_max = 35 m/s: no terminal speed can cure it.
  ramp.Add(-230.0, 25.0);
  const ScheduleResult r = ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow);
  EXPECT_EQ(r.plans, 1);
  ASSERT_TRUE(r.infeasible);
  EXPECT_EQ(*r.infeasible, Infeasibility::kInitialSpeed);
  EXPECT_FALSE(ramp.states[0].plan || ramp.states[1].plan);
  EXPECT_EQ(ramp.states[0].next_plan_time_s, kNow + Rules().replan_interval_s);
  // Still waiting: the one behind is not planned past it.
  const ScheduleResult again = ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow + 0.5);
  EXPECT_EQ(again.plans, 0);
  EXPECT_FALSE(ramp.states[1].plan);
}

TEST(ScheduleRamp, ARecheckDropsAConflictingPlanWithEveryPlanBehindIt) {
  const CoordinatorParams p = FixedTerminalSpeed(28.0);
  Ramp ramp;
  ramp.Add(-150.0, 25.0);
  ramp.Add(-230.0, 25.0);
  ASSERT_EQ(ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow).plans, 2);
  const double first_tf = ramp.states[0].plan->end_time_s();
  // A main-road vehicle now predicted to cross 0.5 s after the first's merge.
  const std::vector<double> arrivals{first_tf + 0.5};
  // Without the recheck the plans stand.
  EXPECT_EQ(ScheduleRamp(p, Rules(), ramp.vehicles, arrivals, false, kNow).replans, 0);
  const ScheduleResult r = ScheduleRamp(p, Rules(), ramp.vehicles, arrivals, true, kNow);
  EXPECT_EQ(r.replans, 2);
  EXPECT_EQ(r.plans, 2);
  ASSERT_TRUE(ramp.states[0].plan && ramp.states[1].plan);
  for (const RampPlanState& s : ramp.states) {
    EXPECT_GE(std::abs(s.plan->end_time_s() - arrivals[0]),
              p.planner.min_time_gap_s - p.planner.tolerance_s);
  }
}

TEST(ScheduleRamp, ARecheckKeepsAPlanThatMissesTMinByLessThanTheSlack) {
  const CoordinatorParams p = FixedTerminalSpeed(28.0);
  Ramp ramp;
  ramp.Add(-150.0, 25.0);
  ASSERT_EQ(ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow).plans, 1);
  const double tf = ramp.states[0].plan->end_time_s();
  const std::vector<double> near{tf + p.planner.min_time_gap_s - 0.5 * kReplanSlack};
  EXPECT_EQ(ScheduleRamp(p, Rules(), ramp.vehicles, near, true, kNow).replans, 0);
  EXPECT_EQ(ramp.states[0].plan->end_time_s(), tf);
}

// 20 m before the merge point at 25 m/s, 35 m/s would need (35^2 - 25^2) / 40 = 15 m/s^2: the
// drawn speed is infeasible and the nearest feasible grid speed is taken instead.
TEST(ScheduleRamp, FallsBackToTheNearestFeasibleTerminalSpeedOnTheGrid) {
  const CoordinatorParams p = FixedTerminalSpeed(35.0);
  Ramp ramp;
  ramp.Add(-20.0, 25.0);
  const ScheduleResult r = ScheduleRamp(p, Rules(), ramp.vehicles, {}, false, kNow);
  ASSERT_TRUE(ramp.states[0].plan) << (r.infeasible ? ToString(*r.infeasible) : "");
  EXPECT_EQ(r.terminal_speed_fallbacks, 1);
  const double v_f = ramp.states[0].terminal_speed_mps;
  EXPECT_LT(v_f, 35.0);
  EXPECT_EQ(ramp.states[0].drawn_terminal_speed_mps, 35.0);
  // Independently: the next grid speed up admits no plan, this one does.
  MergeRequest request{kNow, -20.0, 25.0, v_f + 1.0, {}, {}};
  EXPECT_FALSE(PlanMerge(p.planner, request).Planned());
  request.terminal_speed_mps = v_f;
  EXPECT_TRUE(PlanMerge(p.planner, request).Planned());
  EXPECT_NEAR(std::fmod(35.0 - v_f, 1.0), 0.0, kMatchTolerance);
}

TEST(ScheduleRamp, WithoutTheGridTheDrawnSpeedAloneIsTried) {
  const CoordinatorParams p = FixedTerminalSpeed(35.0);
  ScheduleRules rules = Rules();
  rules.terminal_speed_step_mps = 0.0;
  Ramp ramp;
  ramp.Add(-20.0, 25.0);
  const ScheduleResult r = ScheduleRamp(p, rules, ramp.vehicles, {}, false, kNow);
  ASSERT_TRUE(r.infeasible);
  EXPECT_EQ(*r.infeasible, Infeasibility::kBounds);
  EXPECT_EQ(r.terminal_speed_fallbacks, 0);
}

// A platoon at 30 m/s with a 2.5 s headway (0.4 veh/s): a merge needs 4 s between crossings, so
// the seed's coordinator alone finds no gap; with the road given the scheduler plans one vehicle
// cooperatively, records its slot's leader, and the vehicle behind waits for the next call.
TEST(ScheduleRamp, WithTheRoadPlansOneVehicleCooperativelyPerCall) {
  CoordinatorParams p = FixedTerminalSpeed(28.0);
  p.cooperation.enabled = true;
  // Budget enough for this search in one call: what is tested is one plan per call (the search
  // across calls is PlanCooperativeMerge's, tested in cooperation_test).
  p.cooperation.max_predictions_per_step = p.cooperation.max_candidates + 1;
  const model::ControllerParams controller;
  model::PlatoonState road;
  road.position_m.resize(16);
  road.speed_mps.resize(16);
  std::vector<std::uint64_t> keys;
  for (Eigen::Index k = 0; k < 16; ++k) {
    road.position_m(k) = -20.0 - 75.0 * static_cast<double>(k);
    road.speed_mps(k) = 30.0;
    keys.push_back(100 + static_cast<std::uint64_t>(k));
  }
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(16, 0.5);
  const CooperativePrediction base =
      PredictCooperativeArrivals(controller, p.cooperation, p.planner, p.prediction, road, mu, {},
                                 kNow, std::numeric_limits<double>::infinity());
  ASSERT_EQ(base.status, PredictionStatus::kPredicted) << base.message;
  const std::vector<double> arrivals = base.KnownTimes();
  // Alone, in the predicted gaps: nothing.
  Ramp alone;
  alone.Add(-250.0, 22.0);
  const ScheduleResult none = ScheduleRamp(p, Rules(), alone.vehicles, arrivals, false, kNow);
  ASSERT_TRUE(none.infeasible);
  const CooperativeRoad with{&controller, &road, &mu, keys, &base, {}, {}};
  Ramp two;
  two.Add(-200.0, 22.0);
  two.Add(-250.0, 22.0);
  const ScheduleResult r = ScheduleRamp(p, Rules(), two.vehicles, arrivals, false, kNow, &with);
  EXPECT_FALSE(r.infeasible);
  EXPECT_EQ(r.plans, 1);
  EXPECT_EQ(r.cooperative_plans, 1);
  EXPECT_GE(r.cooperation_predictions, 2);
  ASSERT_TRUE(two.states[0].plan);
  EXPECT_FALSE(two.states[1].plan);  // Its turn comes with the next prediction.
  ASSERT_TRUE(two.states[0].slot_leader);
  const std::vector<VirtualVehicle> virt =
      VirtualVehicles(controller, two.vehicles, keys, road.position_m, kNow);
  ASSERT_EQ(virt.size(), 1u);
  const auto slot = static_cast<std::size_t>(virt[0].slot);
  ASSERT_GE(slot, 1u);
  EXPECT_EQ(keys[slot - 1], *two.states[0].slot_leader);
  EXPECT_EQ(virt[0].start_time_s, kNow);
  // The slot's leader crosses t_min before t_f in the base prediction's order: it is ahead.
  EXPECT_LT(*base.arrival_time_s[slot - 1], two.states[0].plan->end_time_s());
  // A slot whose leader left the main road is ahead of everyone still before the merge point.
  const Eigen::VectorXd rest = road.position_m.tail(16 - static_cast<Eigen::Index>(slot));
  EXPECT_EQ(
      VirtualVehicles(controller, two.vehicles, std::span(keys).subspan(slot), rest, kNow)[0].slot,
      0);
  // Vehicles past the merge point are ahead of it whatever its leader.
  Eigen::VectorXd past = rest;
  past(0) = past(1) = 1.0;
  EXPECT_EQ(
      VirtualVehicles(controller, two.vehicles, std::span(keys).subspan(slot), past, kNow)[0].slot,
      2);
  // A moment past its t_f, the vehicle a little late on its plan and no leader recorded: it is
  // v_f x 0.1 s = 2.8 m past the merge point on its plan's terms, behind the vehicle at 80 m
  // and ahead of the one at 1 m, never ahead of everyone (a spacing below zero).
  two.states[0].slot_leader.reset();
  const double late = two.states[0].plan->end_time_s() + 0.1;
  Eigen::VectorXd on = road.position_m;
  on(0) = 80.0;
  on(1) = 1.0;
  EXPECT_EQ(VirtualVehicles(controller, two.vehicles, keys, on, late)[0].slot, 1);
}

// A vehicle held to a stop 2 m before the merge point (its plan dropped past the hold line)
// cannot reach 23 m/s there: without the relief it would wait for ever; with it, it merges
// slowly, below uniform_min_mps.
TEST(ScheduleRamp, AVehicleStoppedPastTheHoldLineMayMergeBelowTheUsualTerminalSpeeds) {
  const CoordinatorParams p;  // Uniform terminal speeds in [23, 35).
  Ramp stuck;
  stuck.Add(-2.0, 0.0);
  const ScheduleResult held = ScheduleRamp(p, Rules(), stuck.vehicles, {}, false, kNow);
  ASSERT_TRUE(held.infeasible);
  EXPECT_EQ(*held.infeasible, Infeasibility::kBounds);
  ScheduleRules rules = Rules();
  rules.hold_distance_m = 150.0;
  Ramp relieved;
  relieved.Add(-2.0, 0.0);
  const ScheduleResult r = ScheduleRamp(p, rules, relieved.vehicles, {}, false, kNow);
  ASSERT_TRUE(relieved.states[0].plan) << (r.infeasible ? ToString(*r.infeasible) : "");
  const double v_f = relieved.states[0].terminal_speed_mps;
  EXPECT_LT(v_f, p.terminal_speed.uniform_min_mps);
  // Within what u_max allows over 2 m from rest.
  EXPECT_LE(v_f * v_f, 2.0 * p.planner.max_accel_mps2 * 2.0 + 1e-9);
  // A vehicle still moving, or stopped before the hold line, keeps the usual speeds.
  Ramp moving;
  moving.Add(-2.0, 3.0);
  (void)ScheduleRamp(p, rules, moving.vehicles, {}, false, kNow);
  EXPECT_FALSE(moving.states[0].plan);
}

// The same stopped vehicle with a main-road vehicle 100 m before the merge point at 30 m/s: its
// natural gap (it crosses about 3.3 s after now) admits a slow merge, after which that vehicle
// would brake far beyond u_min. Without cooperation the seed's coordinator takes the gap; with
// it the follower's response is predicted, the gap refused, and the vehicle waits.
TEST(ScheduleRamp, CooperatingANaturalGapWhoseFollowerWouldBrakeBeyondTheBoundsIsRefused) {
  CoordinatorParams p;
  ScheduleRules rules = Rules();
  rules.hold_distance_m = 150.0;
  const model::ControllerParams controller;
  model::PlatoonState road;
  road.position_m = Eigen::VectorXd::Constant(1, -100.0);
  road.speed_mps = Eigen::VectorXd::Constant(1, 30.0);
  const std::vector<std::uint64_t> keys{7};
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(1, 0.5);
  p.cooperation.enabled = true;
  const CooperativePrediction base =
      PredictCooperativeArrivals(controller, p.cooperation, p.planner, p.prediction, road, mu, {},
                                 kNow, std::numeric_limits<double>::infinity());
  ASSERT_EQ(base.status, PredictionStatus::kPredicted) << base.message;
  const std::vector<double> arrivals = base.KnownTimes();
  ASSERT_EQ(arrivals.size(), 1u);
  Ramp seed;
  seed.Add(-2.0, 0.0);
  p.cooperation.enabled = false;
  (void)ScheduleRamp(p, rules, seed.vehicles, arrivals, false, kNow);
  ASSERT_TRUE(seed.states[0].plan);
  EXPECT_GE(arrivals[0] - seed.states[0].plan->end_time_s(), p.planner.min_time_gap_s);
  EXPECT_LT(seed.states[0].terminal_speed_mps, 5.0);
  p.cooperation.enabled = true;
  const CooperativeRoad with{&controller, &road, &mu, keys, &base, {}, {}};
  Ramp cooperating;
  cooperating.Add(-2.0, 0.0);
  // The search may span calls (max_predictions_per_step); it ends refused, not planned.
  ScheduleResult r;
  for (int call = 0; call < 20 && !r.infeasible && !cooperating.states[0].plan; ++call) {
    r = ScheduleRamp(p, rules, cooperating.vehicles, arrivals, false, kNow, &with);
    EXPECT_GT(r.cooperation_predictions, 0);
  }
  EXPECT_FALSE(cooperating.states[0].plan);
  ASSERT_TRUE(r.infeasible);
  EXPECT_GT(cooperating.states[0].next_plan_time_s, kNow);
}

TEST(TerminalSpeedCandidates, DrawnFirstThenTheGridNearestFirst) {
  const std::vector<double> c = TerminalSpeedCandidates(30.4, 1.0, 23.0, 35.0);
  ASSERT_EQ(c.size(), 1u + 13u);  // 35, 34, ..., 23.
  EXPECT_EQ(c[0], 30.4);
  const std::vector<double> head{30.0, 31.0, 29.0, 32.0, 28.0, 33.0};
  for (std::size_t i = 0; i < head.size(); ++i) EXPECT_EQ(c[i + 1], head[i]) << i;
  EXPECT_EQ(c.back(), 23.0);
  for (std::size_t i = 2; i < c.size(); ++i) {
    EXPECT_LE(std::abs(c[i - 1] - 30.4), std::abs(c[i] - 30.4)) << i;
  }
}

TEST(TerminalSpeedCandidates, AZeroStepGivesTheDrawnSpeedAlone) {
  EXPECT_EQ(TerminalSpeedCandidates(27.0, 0.0, 23.0, 35.0), std::vector<double>{27.0});
}

TEST(TerminalSpeedCandidates, TheLowestSpeedIsIncludedDespiteRoundOff) {
  // 35 - 12 * 0.1 accumulates round-off; 33.8 must still be reached.
  const std::vector<double> c = TerminalSpeedCandidates(35.0, 0.1, 33.8, 35.0);
  EXPECT_EQ(c.size(), 1u + 13u);
}

}  // namespace
}  // namespace mergemu::coordinator
