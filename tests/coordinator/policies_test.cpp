// Parameters, the terminal-speed policy, the control-zone selection and the gain policies.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/coordinator/terminal_speed.hpp"
#include "mergemu/coordinator/zone.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "support.hpp"

namespace mergemu::coordinator {
namespace {

using testing::Road;

TEST(CoordinatorParams, NameTheSectionTheFieldAndTheValue) {
  CoordinatorParams p;
  std::string message;
  p.planner.min_accel_mps2 = 1.0;
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("planner.min_accel_mps2 = 1: expected", 0), 0u) << message;
  p = {};
  p.zone.max_vehicles = 0;
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("zone.max_vehicles = 0", 0), 0u) << message;
  p = {};
  p.planner.max_speed_mps = 22.0;  // Below the uniform policy's 23 m/s.
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("terminal_speed.uniform_min_mps = 23", 0), 0u) << message;
  p = {};
  p.prediction.time_step_s = 0.0;
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("prediction.time_step_s", 0), 0u) << message;
  p = {};
  p.planner.scan_step_s = 1e-7;  // Below tolerance_s.
  ASSERT_TRUE(p.Validate().has_value());
  message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("planner.scan_step_s", 0), 0u) << message;
}

TEST(CoordinatorParams, DefaultsAreValidAndTheSeedsBounds) {
  const CoordinatorParams p;
  std::string message;
  EXPECT_FALSE(p.Validate().has_value()) << p.Validate()->Message();
  EXPECT_EQ(p.planner.min_accel_mps2, -4.0);
  EXPECT_EQ(p.planner.max_accel_mps2, 3.5);
  EXPECT_EQ(p.planner.max_speed_mps, 35.0);
  EXPECT_EQ(p.terminal_speed.uniform_min_mps, 23.0);
  EXPECT_EQ(p.gain.fixed_mu, 0.5);
}

TEST(ChooseTerminalSpeed, UniformDrawIsSeededPerVehicleAndInRange) {
  TerminalSpeedPolicy policy;
  double lo = 1e9, hi = -1e9, sum = 0.0;
  constexpr int kDraws = 4000;
  for (int i = 0; i < kDraws; ++i) {
    const double v = ChooseTerminalSpeed(policy, 35.0, 30.0, static_cast<std::uint64_t>(i));
    ASSERT_GE(v, 23.0);
    ASSERT_LT(v, 35.0);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    sum += v;
  }
  // Spread over the interval, mean near its middle (standard error 12 / sqrt(12 * 4000) ~ 0.055).
  EXPECT_LT(lo, 23.1);
  EXPECT_GT(hi, 34.9);
  EXPECT_NEAR(sum / kDraws, 29.0, 0.25);
  // Vehicle 7's draw does not depend on the others, and a seed change changes it.
  EXPECT_EQ(ChooseTerminalSpeed(policy, 35.0, 30.0, 7), ChooseTerminalSpeed(policy, 35.0, 30.0, 7));
  TerminalSpeedPolicy other = policy;
  other.seed = 2;
  EXPECT_NE(ChooseTerminalSpeed(other, 35.0, 30.0, 7), ChooseTerminalSpeed(policy, 35.0, 30.0, 7));
}

TEST(ChooseTerminalSpeed, FixedAndMatchMainRoad) {
  TerminalSpeedPolicy policy;
  policy.policy = TerminalSpeedMode::kFixed;
  policy.fixed_mps = 27.5;
  EXPECT_EQ(ChooseTerminalSpeed(policy, 35.0, 30.0, 3), 27.5);
  policy.policy = TerminalSpeedMode::kMatchMainRoad;
  EXPECT_EQ(ChooseTerminalSpeed(policy, 35.0, 30.0, 3), 30.0);
}

TEST(SelectZone, EmptyWhenNobodyIsInside) {
  const ZoneSelection s = SelectZone(Road({900.0, 500.0, -800.0}, {30, 30, 30}), ZoneParams{});
  EXPECT_TRUE(s.indices.empty());
  EXPECT_EQ(s.state.position_m.size(), 0);
}

TEST(SelectZone, KeepsTheZoneBoundsInclusively) {
  ZoneParams zone;
  zone.upstream_m = 100.0;
  zone.downstream_m = 50.0;
  const auto road = Road({80.0, 50.0, 10.0, -100.0, -100.5}, {30, 29, 28, 27, 26});
  const ZoneSelection s = SelectZone(road, zone);
  EXPECT_EQ(s.indices, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(s.state.position_m, Eigen::Vector3d(50.0, 10.0, -100.0));
  EXPECT_EQ(s.state.speed_mps, Eigen::Vector3d(29, 28, 27));
}

TEST(SelectZone, NearestNAreAContiguousRunAroundTheMergePoint) {
  ZoneParams zone;
  zone.max_vehicles = 3;
  model::SplitMix64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> x(12), v(12, 30.0);
    x[0] = rng.Uniform(-100.0, 400.0);
    for (std::size_t i = 1; i < x.size(); ++i) x[i] = x[i - 1] - rng.Uniform(6.0, 80.0);
    const auto road = Road(x, v);
    const ZoneSelection s = SelectZone(road, zone);
    ASSERT_LE(s.indices.size(), 3u);
    for (std::size_t k = 1; k < s.indices.size(); ++k) {
      EXPECT_EQ(s.indices[k], s.indices[k - 1] + 1);
    }
    // No unselected vehicle inside the zone is nearer than a selected one.
    double farthest = 0.0;
    for (int i : s.indices) farthest = std::max(farthest, std::abs(x[static_cast<std::size_t>(i)]));
    for (std::size_t i = 0; i < x.size(); ++i) {
      const bool selected =
          std::find(s.indices.begin(), s.indices.end(), static_cast<int>(i)) != s.indices.end();
      const bool inside = x[i] >= -zone.upstream_m && x[i] <= zone.downstream_m;
      if (!selected && inside) {
        EXPECT_GE(std::abs(x[i]), farthest);
      }
      if (selected) {
        EXPECT_TRUE(inside);
      }
    }
  }
}

TEST(SelectZone, TieGoesToTheDownstreamVehicle) {
  ZoneParams zone;
  zone.max_vehicles = 1;
  const ZoneSelection s = SelectZone(Road({20.0, -20.0}, {30, 30}), zone);
  EXPECT_EQ(s.indices, (std::vector<int>{0}));
}

TEST(SelectZoneWithPlanned, LeavesOutAPlannedVehicleNotInLineOrOutsideTheSpeedRange) {
  const auto road = Road({60.0, 0.0, -60.0}, {30, 30, 30});
  const model::ControllerParams c;
  const double near = c.min_spacing_m + kInLineSpacingMargin_m - 0.5;  // Just short of in line.
  const std::vector<PlannedRampVehicle> planned = {
      {-60.0 + near, 28.0},  // Beside the last road vehicle: the gap is still opening.
      {-150.0, c.max_speed_mps + 1.0},  // Faster than v_max: outside seed eq. (7).
      {-160.0, -0.5}};
  const ZoneSelection s = SelectZoneWithPlanned(road, planned, ZoneParams{}, c);
  const ZoneSelection alone = SelectZone(road, ZoneParams{});
  EXPECT_EQ(s.indices, alone.indices);
  EXPECT_EQ(s.state.position_m, alone.state.position_m);
  const ZoneSelection none = SelectZoneWithPlanned(road, {}, ZoneParams{}, c);
  EXPECT_EQ(none.indices, alone.indices);
}

TEST(SelectZoneWithPlanned, PlacesPlannedVehiclesInLineAndKeepsTheZoneInTheStateSpace) {
  // Random roads and planned vehicles: every zone is ordered leader first with every spacing
  // above L, holds each planned vehicle at its own position and speed, and marks it -(j + 1).
  const model::ControllerParams c;
  ZoneParams zone;
  model::SplitMix64 rng(17);
  int placed = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> x(8), v(8);
    x[0] = rng.Uniform(-50.0, 250.0);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (i > 0) x[i] = x[i - 1] - rng.Uniform(6.0, 90.0);
      v[i] = rng.Uniform(10.0, 34.0);
    }
    std::vector<PlannedRampVehicle> planned(2);
    for (PlannedRampVehicle& p : planned) p = {rng.Uniform(-300.0, 0.0), rng.Uniform(0.0, 36.0)};
    const ZoneSelection s = SelectZoneWithPlanned(Road(x, v), planned, zone, c);
    ASSERT_EQ(s.state.position_m.size(), static_cast<Eigen::Index>(s.indices.size()));
    ASSERT_LE(s.indices.size(), static_cast<std::size_t>(zone.max_vehicles));
    for (std::size_t k = 0; k < s.indices.size(); ++k) {
      const auto e = static_cast<Eigen::Index>(k);
      if (k > 0) {
        EXPECT_GT(s.state.position_m(e - 1) - s.state.position_m(e), c.min_spacing_m);
      }
      const int i = s.indices[k];
      if (i >= 0) {
        EXPECT_EQ(s.state.position_m(e), x[static_cast<std::size_t>(i)]);
        continue;
      }
      ++placed;
      const PlannedRampVehicle& p = planned[static_cast<std::size_t>(-i - 1)];
      EXPECT_EQ(s.state.position_m(e), p.position_m);
      EXPECT_EQ(s.state.speed_mps(e), p.speed_mps);
      EXPECT_LE(p.speed_mps, c.max_speed_mps);
    }
  }
  EXPECT_GE(placed, 50);
}

TEST(FixedGainPolicy, RejectsAnEmptyZoneAndGivesEveryoneTheSameMu) {
  const FixedGainPolicy fixed;
  EXPECT_EQ(fixed.Assign(model::PlatoonState{}).status, GainStatus::kInvalidInput);
  const GainDecision d = fixed.Assign(Road({0.0, -30.0, -60.0}, {30, 30, 30}));
  EXPECT_EQ(d.status, GainStatus::kAssigned);
  EXPECT_EQ(d.mu, Eigen::Vector3d::Constant(0.5));
}

TEST(OptimizerGainPolicy, ReturnsTheOptimisersMuAndSaysWhenItIsTheLeastViolation) {
  const model::ControllerParams controller;
  const model::HorizonOptions horizon;
  const model::AccelBounds bounds;
  model::OptimizerOptions options;
  options.grid_points = 10;
  const OptimizerGainPolicy policy(controller, horizon, bounds, options);
  EXPECT_EQ(policy.Assign(model::PlatoonState{}).status, GainStatus::kInvalidInput);

  const auto calm = Road({0.0, -60.0, -120.0}, {28.0, 31.0, 29.0});
  const GainDecision d = policy.Assign(calm);
  const model::MuSearchResult r = model::OptimizeMu(controller, horizon, bounds, options, calm);
  ASSERT_EQ(r.status, model::MuStatus::kOptimal);
  EXPECT_EQ(d.status, GainStatus::kAssigned);
  EXPECT_EQ(d.mu, Eigen::Vector3d::Constant(r.best.mu));
  EXPECT_GE(d.compute_time_s, 0.0);

  // Crowded and fast: no mu keeps the accelerations inside [-4, 3.5] m/s^2.
  const auto crowded = Road({0.0, -5.5, -11.0}, {20.0, 35.0, 35.0});
  const model::MuSearchResult worst =
      model::OptimizeMu(controller, horizon, bounds, options, crowded);
  const GainDecision least = policy.Assign(crowded);
  if (worst.status == model::MuStatus::kInfeasible) {
    EXPECT_EQ(least.status, GainStatus::kLeastViolation);
    EXPECT_FALSE(least.message.empty());
    EXPECT_EQ(least.mu, Eigen::Vector3d::Constant(worst.best.mu));
  } else {
    ADD_FAILURE() << "expected an infeasible state, got " << model::ToString(worst.status);
  }
}

// The merged vehicle's comfort bound (gain_policy.hpp, ComfortBounds): first the gain that also
// keeps it within [-c, c], the plain problem's where none does. Error paths first.
TEST(GainPolicyParams, RefusesANegativeOrNonFiniteComfortBound) {
  CoordinatorParams p;
  p.gain.comfort_mps2 = -1.0;
  ASSERT_TRUE(p.Validate().has_value());
  const std::string message = p.Validate()->Message();
  EXPECT_EQ(message.rfind("gain.comfort_mps2 = -1: expected", 0), 0u) << message;
  p.gain.comfort_mps2 = std::nan("");
  EXPECT_TRUE(p.Validate().has_value());
  p.gain.comfort_mps2 = 0.0;  // Off, the default.
  EXPECT_FALSE(p.Validate().has_value());
}

TEST(OptimizerGainPolicy, HoldsTheMergedVehicleToItsComfortBoundOrSaysItRelaxedIt) {
  const model::ControllerParams controller;
  const model::HorizonOptions horizon;
  const model::AccelBounds bounds;
  model::OptimizerOptions options;
  options.grid_points = 10;
  // The third vehicle peaks at 1.13 m/s^2 under the plain optimum (mu 0.354) and at 0.94 under
  // mu = 0.2.
  constexpr double kComfort_mps2 = 1.0;
  const OptimizerGainPolicy plain(controller, horizon, bounds, options);
  const OptimizerGainPolicy held(controller, horizon, bounds, options, kComfort_mps2);
  const auto calm = Road({0.0, -30.0, -60.0, -90.0}, {28.0, 33.0, 27.0, 31.0});
  // No comfort bound configured, or no merged vehicle in the zone: the plain decision.
  EXPECT_EQ(plain.AssignAfterMerge(calm, 2).comfort, ComfortOutcome::kOff);
  const GainDecision outside = held.AssignAfterMerge(calm, -1);
  EXPECT_EQ(outside.comfort, ComfortOutcome::kOff);
  EXPECT_EQ(outside.mu, plain.Assign(calm).mu);
  EXPECT_EQ(held.AssignAfterMerge(calm, 4).comfort, ComfortOutcome::kOff);

  const GainDecision d = held.AssignAfterMerge(calm, 2);
  ASSERT_EQ(d.comfort, ComfortOutcome::kMet);
  EXPECT_EQ(d.status, GainStatus::kAssigned);
  EXPECT_TRUE(d.within_bounds);
  const model::RunResult run =
      model::SimulateClosedLoop(controller, horizon, calm, d.mu, /*record_trajectory=*/true);
  ASSERT_TRUE(run.Completed());
  EXPECT_LE(run.trajectory.accel_mps2.col(2).cwiseAbs().maxCoeff(), kComfort_mps2);
  // Without it the same zone's gain breaks the comfort bound (so the test can fail).
  const GainDecision free = plain.AssignAfterMerge(calm, 2);
  const model::RunResult free_run =
      model::SimulateClosedLoop(controller, horizon, calm, free.mu, /*record_trajectory=*/true);
  EXPECT_GT(free_run.trajectory.accel_mps2.col(2).cwiseAbs().maxCoeff(), kComfort_mps2);

  // A merged vehicle far below v*: every gain of the range pushes it on harder than 0.05 m/s^2
  // at t = 0, so the plain problem decides.
  const OptimizerGainPolicy tight(controller, horizon, bounds, options, 0.05);
  const auto slow = Road({0.0, -40.0, -80.0}, {30.0, 20.0, 30.0});
  const GainDecision relaxed = tight.AssignAfterMerge(slow, 1);
  EXPECT_EQ(relaxed.comfort, ComfortOutcome::kRelaxed);
  EXPECT_EQ(relaxed.mu, plain.Assign(slow).mu);
}

TEST(MakeGainPolicy, BuildsTheConfiguredPolicy) {
  GainPolicyParams params;
  params.policy = GainPolicyKind::kFixed;
  params.fixed_mu = 0.8;
  auto fixed = MakeGainPolicy(params, {}, {}, {}, {});
  EXPECT_STREQ(fixed->Name(), "fixed");
  EXPECT_EQ(fixed->Assign(Road({0.0}, {30.0})).mu(0), 0.8);
  params.policy = GainPolicyKind::kOptimal;
  EXPECT_STREQ(MakeGainPolicy(params, {}, {}, {}, {})->Name(), "optimal");
  params.policy = GainPolicyKind::kLearned;
  EXPECT_EQ(MakeGainPolicy(params, {}, {}, {}, {}), nullptr);
}

}  // namespace
}  // namespace mergemu::coordinator
