#include "mergemu/runtime/control_loop.hpp"
#include "mergemu/runtime/colours.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/coordinator/cooperation.hpp"
#include "mergemu/model/controller.hpp"
#include "mergemu/runtime/mixed_traffic.hpp"
#include "mergemu/sumo/fake_simulation.hpp"

namespace mergemu::runtime {
namespace {

constexpr double kStep = 0.1;
constexpr double kRealisedTolerance = 1e-9;  // The fake realises commands exactly.

sumo::FakeNetwork Bronx() {
  sumo::FakeNetwork n;
  n.edges = {{"main_up", 600.0, false}, {"main_down", 1000.0, false}, {"ramp", 250.0, false}};
  return n;
}

sumo::FakeVehicleSpec Main(const std::string& id, double position_m, double speed_mps,
                           double depart_s = 0.0, const std::string& edge = "main_up") {
  sumo::FakeVehicleSpec v;
  v.id = id;
  v.route_id = "main";
  v.edges = edge == "main_up" ? std::vector<std::string>{"main_up", "main_down"}
                              : std::vector<std::string>{"main_down"};
  v.depart_time_s = depart_s;
  v.depart_position_m = position_m;
  v.depart_speed_mps = speed_mps;
  return v;
}

sumo::FakeVehicleSpec Ramp(const std::string& id, double position_m, double speed_mps,
                           double depart_s) {
  sumo::FakeVehicleSpec v;
  v.id = id;
  v.route_id = "ramp";
  v.edges = {"ramp", "main_down"};
  v.depart_time_s = depart_s;
  v.depart_position_m = position_m;
  v.depart_speed_mps = speed_mps;
  return v;
}

// Keeps every row and record the loop reports.
class Recorder final : public RunObserver {
 public:
  void OnStep(const std::vector<TrajectoryRow>& rows) override {
    all_rows.insert(all_rows.end(), rows.begin(), rows.end());
  }
  void OnMerge(const MergeRecord& record) override { merges.push_back(record); }
  std::vector<TrajectoryRow> all_rows;
  std::vector<MergeRecord> merges;
};

// A policy that gives every zone vehicle the same recognisable gain and counts its calls.
class CountingPolicy final : public coordinator::GainPolicy {
 public:
  explicit CountingPolicy(double mu) : mu_(mu) {}
  [[nodiscard]] coordinator::GainDecision Assign(const model::PlatoonState& zone) const override {
    ++calls;
    last_zone_size = static_cast<int>(zone.position_m.size());
    coordinator::GainDecision d;
    d.status = coordinator::GainStatus::kAssigned;
    d.mu = Eigen::VectorXd::Constant(zone.position_m.size(), mu_);
    return d;
  }
  [[nodiscard]] const char* Name() const override { return "counting"; }
  mutable int calls{0};
  mutable int last_zone_size{0};

 private:
  double mu_;
};

TEST(ControlLoop, InitialiseRejectsAnUnknownEdge) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  RuntimeParams params;
  params.road.ramp_edges = {"onramp"};
  const coordinator::FixedGainPolicy policy;
  ControlLoop loop(params, sim, policy, nullptr);
  const sumo::Status s = loop.Initialise();
  EXPECT_EQ(s.code, sumo::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message.find("onramp"), std::string::npos);
}

TEST(ControlLoop, LostConnectionEndsTheRunIncomplete) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 100.0, 30.0)).Ok());
  sim.ScheduleConnectionLoss(3.0);
  const coordinator::FixedGainPolicy policy;
  const RuntimeParams params;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  const LoopOutcome outcome = loop.Run(60.0);
  EXPECT_FALSE(outcome.complete);
  EXPECT_EQ(outcome.status.code, sumo::StatusCode::kConnectionLost);
  EXPECT_LT(loop.time_s(), 3.0 + 1e-9);
}

TEST(ControlLoop, VanishedVehicleIsSkippedAndCounted) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 300.0, 30.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("b", 250.0, 30.0)).Ok());
  sim.ScheduleVanish("a", 5.0);
  const coordinator::FixedGainPolicy policy;
  const RuntimeParams params;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  const LoopOutcome outcome = loop.Run(10.0);
  EXPECT_TRUE(outcome.complete) << outcome.stop_reason;
  EXPECT_EQ(loop.metrics().vanished, 1);
  EXPECT_EQ(loop.CurrentGains().count("a"), 0u);
  EXPECT_EQ(loop.CurrentGains().count("b"), 1u);
}

// The fake, with one vehicle taken out after the step's read and before its command (another
// TraCI client removing it, SUMO dropping it): the command finds it gone.
class VanishBeforeCommand final : public sumo::Simulation {
 public:
  VanishBeforeCommand(sumo::FakeSimulation& inner, std::string id, double time_s)
      : inner_(inner), id_(std::move(id)), time_s_(time_s) {}
  sumo::Backend backend() const override { return inner_.backend(); }
  std::string Version() const override { return inner_.Version(); }
  double StepLength() const override { return inner_.StepLength(); }
  sumo::Status Step() override { return inner_.Step(); }
  const sumo::StepData& Current() const override { return inner_.Current(); }
  const sumo::Counters& counters() const override { return inner_.counters(); }
  sumo::Status DescribeRoute(const std::vector<std::string>& edges,
                             std::vector<sumo::PathSegment>* segments) override {
    return inner_.DescribeRoute(edges, segments);
  }
  sumo::CommandStatus SetSpeedMode(const std::string& id, int mode) override {
    MaybeRemove(id);
    return inner_.SetSpeedMode(id, mode);
  }
  sumo::CommandStatus SetSpeed(const std::string& id, double speed_mps) override {
    MaybeRemove(id);
    return inner_.SetSpeed(id, speed_mps);
  }
  sumo::CommandStatus ReleaseSpeed(const std::string& id) override {
    return inner_.ReleaseSpeed(id);
  }
  sumo::CommandStatus SetColor(const std::string& id, sumo::Color color) override {
    return inner_.SetColor(id, color);
  }
  sumo::CommandStatus Remove(const std::string& id) override { return inner_.Remove(id); }
  sumo::Status Close() override { return inner_.Close(); }
  bool removed() const { return removed_; }

 private:
  void MaybeRemove(const std::string& id) {
    if (removed_ || id != id_ || inner_.Current().time_s + 1e-9 < time_s_) return;
    removed_ = inner_.Remove(id) == sumo::CommandStatus::kOk;
  }
  sumo::FakeSimulation& inner_;
  std::string id_;
  double time_s_;
  bool removed_{false};
};

TEST(ControlLoop, VehicleGoneBetweenReadAndCommandIsSkippedAndCounted) {
  sumo::FakeSimulation fake(Bronx(), kStep);
  ASSERT_TRUE(fake.AddVehicle(Main("a", 300.0, 30.0)).Ok());
  ASSERT_TRUE(fake.AddVehicle(Main("b", 250.0, 30.0)).Ok());
  VanishBeforeCommand sim(fake, "a", 5.0);
  const coordinator::FixedGainPolicy policy;
  const RuntimeParams params;
  Recorder recorder;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  const LoopOutcome outcome = loop.Run(10.0);
  ASSERT_TRUE(sim.removed());
  EXPECT_TRUE(outcome.complete) << outcome.stop_reason;
  EXPECT_GE(loop.metrics().vanished_commands, 1);
  // Reported as vanished by the next step's read, and not driven after that.
  EXPECT_EQ(loop.metrics().vanished, 1);
  double last_a = 0.0, last_b = 0.0;
  for (const TrajectoryRow& row : recorder.all_rows) {
    (row.vehicle == "a" ? last_a : last_b) = row.time_s;
  }
  EXPECT_LT(last_a, 5.0 + kStep + 1e-9);
  EXPECT_NEAR(last_b, loop.time_s(), 1e-9);
  EXPECT_EQ(loop.CurrentGains().count("a"), 0u);
}

TEST(ControlLoop, OrdersByRouteDistanceAndCommandsTheCruiseController) {
  // "lead" is on main_down 5 m past the merge point, "follow" on main_up 10 m before its end:
  // 15 m apart along the road (inside lambda), whatever their edges.
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("follow", 590.0, 31.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("lead", 5.0, 28.0, 0.0, "main_down")).Ok());
  const coordinator::FixedGainPolicy policy;
  RuntimeParams params;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.StepOnce().Ok());
  std::map<std::string, double> speed, position;
  for (const sumo::VehicleState& v : sim.Current().vehicles) speed[v.id] = v.speed_mps;
  // The departure step: both on the road; the gap is measured through the edge boundary.
  const double gap = 15.0;
  const double a_lead =
      model::CruiseAcceleration(params.controller, speed["lead"], 0.5, model::kNoNeighbour, gap);
  const double a_follow =
      model::CruiseAcceleration(params.controller, speed["follow"], 0.5, gap, model::kNoNeighbour);
  std::map<std::string, double> commanded;
  for (const auto& c : sim.commands()) {
    if (c.kind == sumo::FakeSimulation::Command::Kind::kSpeed) commanded[c.id] = c.value;
  }
  EXPECT_NEAR(commanded["lead"], speed["lead"] + a_lead * kStep, 1e-9);
  EXPECT_NEAR(commanded["follow"], speed["follow"] + a_follow * kStep, 1e-9);
  EXPECT_EQ(sim.SpeedModeOf("lead"), sumo::kSpeedModeAllChecksOff);
}

TEST(ControlLoop, KeepsSpeedsInBoundsAndSpacingAboveL) {
  // A dense, disturbed platoon: speeds over [18, 35] m/s, spacings 8-30 m.
  sumo::FakeSimulation sim(Bronx(), kStep);
  const double speeds[] = {18, 35, 22, 34, 26, 35, 20};
  const double gaps[] = {0, 8, 30, 9, 12, 8.5, 25};
  double x = 550.0;
  for (int i = 0; i < 7; ++i) {
    x -= gaps[i];
    ASSERT_TRUE(sim.AddVehicle(Main("m" + std::to_string(i), x, speeds[i])).Ok());
  }
  const coordinator::FixedGainPolicy policy;
  RuntimeParams params;
  Recorder recorder;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(40.0).complete);
  EXPECT_GT(loop.metrics().min_spacing_m, params.controller.min_spacing_m);
  EXPECT_LE(loop.metrics().max_command_error_mps2, kRealisedTolerance);
  EXPECT_EQ(loop.metrics().fallback_commands, 0);
  ASSERT_FALSE(recorder.all_rows.empty());
  for (const TrajectoryRow& r : recorder.all_rows) {
    EXPECT_GE(r.speed_mps, 0.0);
    EXPECT_LE(r.speed_mps, params.controller.max_speed_mps);
  }
}

TEST(ControlLoop, RampVehicleMergesOnItsPlanAndTheZoneGetsNewGains) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  // Main road: 80 m apart at v* (seed Section 5.1: above 50 m).
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(sim.AddVehicle(Main("m" + std::to_string(i), 560.0 - 80.0 * i, 30.0)).Ok());
  }
  ASSERT_TRUE(sim.AddVehicle(Ramp("r0", 10.0, 22.0, 1.0)).Ok());
  const CountingPolicy policy(0.9);
  RuntimeParams params;
  Recorder recorder;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(60.0).complete);
  const RunMetrics& m = loop.metrics();
  EXPECT_EQ(m.merges, 1);
  EXPECT_EQ(m.unplanned_merges, 0);
  EXPECT_EQ(m.collision_reports, 0);
  ASSERT_EQ(policy.calls, 1);
  EXPECT_GE(policy.last_zone_size, 1);
  ASSERT_EQ(recorder.merges.size(), 1u);
  const MergeRecord& r = recorder.merges[0];
  EXPECT_EQ(r.vehicle, "r0");
  EXPECT_TRUE(r.planned);
  // The cubic is realised by the ballistic update up to O(dt^3) per step.
  EXPECT_NEAR(r.actual_merge_time_s, r.planned_merge_time_s, 0.01);
  EXPECT_NE(std::find(r.assigned_vehicles.begin(), r.assigned_vehicles.end(), "r0"),
            r.assigned_vehicles.end());
  for (double mu : r.assigned_mu) EXPECT_EQ(mu, 0.9);
  // t_min holds against the crossings on both sides (planned against predictions).
  constexpr double kGapTolerance = 0.05;
  const double t_min = params.coordinator.planner.min_time_gap_s;
  if (r.gap_to_leader_s) {
    EXPECT_GE(*r.gap_to_leader_s, t_min - kGapTolerance);
  }
  if (r.gap_to_follower_s) {
    EXPECT_GE(*r.gap_to_follower_s, t_min - kGapTolerance);
  }
  EXPECT_GT(m.min_spacing_m, params.controller.min_spacing_m);
  EXPECT_EQ(loop.CurrentGains().at("r0"), 0.9);
}

TEST(ControlLoop, UnplannableRampVehicleIsHeldBeforeTheMergePoint) {
  // Terminal speeds of at least 34 m/s from 20 m/s at no more than 0.2 m/s^2 make every plan
  // infeasible (and braking keeps it so): the vehicle must never cross without a plan.
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Ramp("r0", 10.0, 20.0, 0.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  RuntimeParams params;
  params.coordinator.planner.max_accel_mps2 = 0.2;
  params.coordinator.terminal_speed.uniform_min_mps = 34.0;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(40.0).complete);
  EXPECT_EQ(loop.metrics().merges, 0);
  EXPECT_GT(loop.metrics().held_vehicle_steps, 0);
  EXPECT_GT(loop.metrics().infeasible_plans, 0);
}

TEST(ControlLoop, CountsCommandsOutsideTheAccelerationBounds) {
  // A follower 6 m behind a slower leader (just above L = 5 m): the controller commands far
  // outside the coordinator's [-4, 3.5] m/s^2, and the run says so.
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("lead", 306.0, 20.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("follow", 300.0, 34.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  const RuntimeParams params;
  Recorder recorder;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.StepOnce().Ok());
  // The first commands, from the departure state, are the controller's own values: the
  // follower brakes, the bidirectional law pushes the leader away from it.
  const double follow =
      model::CruiseAcceleration(params.controller, 34.0, 0.5, 6.0, model::kNoNeighbour);
  const double lead =
      model::CruiseAcceleration(params.controller, 20.0, 0.5, model::kNoNeighbour, 6.0);
  const coordinator::PlannerParams& bounds = params.coordinator.planner;
  ASSERT_LT(follow, bounds.min_accel_mps2);
  ASSERT_GT(lead, bounds.max_accel_mps2);
  EXPECT_EQ(loop.metrics().accel_bound_violations, 2);
  const double worst =
      bounds.min_accel_mps2 - follow > lead - bounds.max_accel_mps2 ? follow : lead;
  EXPECT_NEAR(loop.metrics().accel_bound_worst_mps2, worst, 1e-9);
  (void)loop.Run(3.0);
  EXPECT_GE(loop.metrics().accel_bound_violations, 2);
}

TEST(ControlLoop, AWellSpacedPlatoonStaysInsideTheBounds) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("lead", 400.0, 30.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("follow", 340.0, 30.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  const RuntimeParams params;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(20.0).complete);
  EXPECT_EQ(loop.metrics().accel_bound_violations, 0);
  EXPECT_TRUE(std::isnan(loop.metrics().accel_bound_worst_mps2));
}

TEST(ControlLoop, RowsCarrySumosEdgeLaneAndLanePosition) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 590.0, 30.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  Recorder recorder;
  const RuntimeParams params;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(1.0).complete);
  bool crossed = false;
  for (const TrajectoryRow& r : recorder.all_rows) {
    // Road position from the merge point = edge start - 600 m + lane position.
    const double start = r.edge == "main_up" ? -600.0 : 0.0;
    EXPECT_NEAR(r.position_m, start + r.lane_position_m, 1e-9) << r.edge;
    EXPECT_EQ(r.lane, 0);
    crossed = crossed || r.edge == "main_down";
  }
  EXPECT_TRUE(crossed);
}

TEST(RoleColour, ShadesByMuAndKeepsTheRampColoursFixed) {
  // mu_min gives 0.35 of the base colour, mu_max all of it: blue (40, 110, 255).
  const sumo::Color dark = RoleColour(Role::kMain, 0.05, 0.05, 2.0);
  const sumo::Color full = RoleColour(Role::kMain, 2.0, 0.05, 2.0);
  EXPECT_EQ(full.b, 255);
  EXPECT_EQ(dark.b, 89);  // round(255 * 0.35)
  EXPECT_EQ(dark.r, 14);  // round(40 * 0.35)
  // Outside the range it stays at the ends; a NaN (no gain yet) is full.
  EXPECT_EQ(RoleColour(Role::kMain, 9.0, 0.05, 2.0).b, 255);
  EXPECT_EQ(RoleColour(Role::kMain, -1.0, 0.05, 2.0).b, 89);
  EXPECT_EQ(RoleColour(Role::kMerged, std::nan(""), 0.05, 2.0).r, 230);
  EXPECT_EQ(RoleColour(Role::kRampPlanned, 0.1, 0.05, 2.0).g, 200);
  EXPECT_EQ(RoleColour(Role::kRampHeld, 1.0, 0.05, 2.0).r, 235);
}

TEST(ControlLoop, ColoursVehiclesByRoleOnlyWhenAskedAndOnlyOnChange) {
  auto colours = [](bool on) {
    sumo::FakeSimulation sim(Bronx(), kStep);
    EXPECT_TRUE(sim.AddVehicle(Main("a", 300.0, 30.0)).Ok());
    EXPECT_TRUE(sim.AddVehicle(Ramp("r", 10.0, 22.0, 0.0)).Ok());
    const coordinator::FixedGainPolicy policy;
    const RuntimeParams params;
    ControlLoop loop(params, sim, policy, nullptr);
    loop.ColourByRole(on);
    EXPECT_TRUE(loop.Initialise().Ok());
    (void)loop.Run(5.0);
    std::map<std::string, int> count;
    for (const auto& c : sim.commands()) {
      if (c.kind == sumo::FakeSimulation::Command::Kind::kColor) ++count[c.id];
    }
    return count;
  };
  EXPECT_TRUE(colours(false).empty());
  const std::map<std::string, int> painted = colours(true);
  // The main-road vehicle keeps its role and gain: painted once in 50 steps.
  EXPECT_EQ(painted.at("a"), 1);
  // The ramp vehicle is painted once per role it takes (SUMO-driven, held or planned).
  EXPECT_GE(painted.at("r"), 1);
  EXPECT_LE(painted.at("r"), 3);
}

// The commands the fake received by vehicle and kind.
std::map<std::string, int> SpeedCommands(const sumo::FakeSimulation& sim) {
  std::map<std::string, int> count;
  for (const auto& c : sim.commands()) {
    if (c.kind == sumo::FakeSimulation::Command::Kind::kSpeed ||
        c.kind == sumo::FakeSimulation::Command::Kind::kSpeedMode) {
      ++count[c.id];
    }
  }
  return count;
}

TEST(ControlLoop, AtPenetrationZeroNoVehicleIsCommandedButAllAreObserved) {
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 400.0, 30.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("b", 340.0, 30.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Ramp("r", 100.0, 25.0, 0.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  RuntimeParams params;
  params.loop.penetration = 0.0;
  Recorder recorder;
  ControlLoop loop(params, sim, policy, &recorder);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.Run(3.0).complete);
  EXPECT_TRUE(SpeedCommands(sim).empty());
  EXPECT_EQ(loop.metrics().controlled_vehicles, 0);
  EXPECT_EQ(loop.metrics().uncontrolled_vehicles, 3);
  EXPECT_EQ(loop.metrics().plans, 0);  // An uncontrolled ramp vehicle is not scheduled.
  ASSERT_FALSE(recorder.all_rows.empty());
  for (const TrajectoryRow& r : recorder.all_rows) {
    EXPECT_TRUE(std::isnan(r.accel_cmd_mps2)) << r.vehicle;
    EXPECT_TRUE(std::isnan(r.mu)) << r.vehicle;
  }
}

TEST(ControlLoop, UncontrolledVehiclesAreNeighboursOfTheControlledOnes) {
  // Whichever of two vehicles 20 m apart is drawn controlled, its command is the controller's
  // with the other as its neighbour; the other gets none.
  RuntimeParams params;
  params.loop.penetration = 0.5;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    params.loop.penetration_seed = seed;
    sumo::FakeSimulation sim(Bronx(), kStep);
    ASSERT_TRUE(sim.AddVehicle(Main("lead", 320.0, 30.0)).Ok());
    ASSERT_TRUE(sim.AddVehicle(Main("follow", 300.0, 30.0)).Ok());
    const coordinator::FixedGainPolicy policy;
    ControlLoop loop(params, sim, policy, nullptr);
    ASSERT_TRUE(loop.Initialise().Ok());
    ASSERT_TRUE(loop.StepOnce().Ok());
    const bool lead = DrawnControlled(0.5, seed, "lead");
    const bool follow = DrawnControlled(0.5, seed, "follow");
    EXPECT_EQ(loop.metrics().controlled_vehicles, (lead ? 1 : 0) + (follow ? 1 : 0));
    const std::map<std::string, int> sent = SpeedCommands(sim);
    EXPECT_EQ(sent.count("lead"), lead ? 1u : 0u);
    EXPECT_EQ(sent.count("follow"), follow ? 1u : 0u);
    for (const auto& c : sim.commands()) {
      if (c.kind != sumo::FakeSimulation::Command::Kind::kSpeed) continue;
      const bool is_lead = c.id == "lead";
      const double a = model::CruiseAcceleration(params.controller, 30.0, params.loop.initial_mu,
                                                 is_lead ? model::kNoNeighbour : 20.0,
                                                 is_lead ? 20.0 : model::kNoNeighbour);
      EXPECT_NEAR(c.value, 30.0 + a * kStep, kRealisedTolerance) << c.id << " seed " << seed;
    }
  }
}

TEST(ControlLoop, WithoutPenetrationLagOrDelayTheRunIsTheDefaultRun) {
  auto rows = [](const RuntimeParams& params) {
    sumo::FakeSimulation sim(Bronx(), kStep);
    EXPECT_TRUE(sim.AddVehicle(Main("a", 330.0, 31.0)).Ok());
    EXPECT_TRUE(sim.AddVehicle(Main("b", 300.0, 29.0)).Ok());
    EXPECT_TRUE(sim.AddVehicle(Ramp("r", 60.0, 24.0, 0.0)).Ok());
    const coordinator::FixedGainPolicy policy;
    Recorder recorder;
    ControlLoop loop(params, sim, policy, &recorder);
    EXPECT_TRUE(loop.Initialise().Ok());
    (void)loop.Run(12.0);
    return recorder.all_rows;
  };
  RuntimeParams explicit_off;
  explicit_off.loop.penetration = 1.0;
  explicit_off.loop.actuation_lag_s = 0.0;
  explicit_off.loop.command_delay_steps = 0;
  explicit_off.loop.penetration_seed = 99;  // The seed does not matter at P = 1.
  const RuntimeParams defaults;
  const std::vector<TrajectoryRow> a = rows(defaults);
  const std::vector<TrajectoryRow> b = rows(explicit_off);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].vehicle, b[k].vehicle);
    EXPECT_EQ(a[k].speed_mps, b[k].speed_mps) << k;  // Bit for bit.
    EXPECT_EQ(std::isnan(a[k].accel_cmd_mps2), std::isnan(b[k].accel_cmd_mps2));
    if (!std::isnan(a[k].accel_cmd_mps2)) {
      EXPECT_EQ(a[k].accel_cmd_mps2, b[k].accel_cmd_mps2);
    }
  }
}

TEST(ControlLoop, AnActuationLagFiltersTheCommandFromTheRealisedAcceleration) {
  // A lone vehicle below v*: each step's command is alpha u + (1 - alpha) a_prev, with a_prev
  // what the fake realised over the step before (the previous lagged command from the second
  // step on; 0 at departure).
  RuntimeParams params;
  params.loop.actuation_lag_s = 0.4;
  const double alpha = kStep / (0.4 + kStep);
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 100.0, 20.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  double realised = 0.0;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(loop.StepOnce().Ok());
    const sumo::VehicleState& v = sim.Current().vehicles.front();
    EXPECT_NEAR(v.accel_mps2, realised, kRealisedTolerance) << k;
    const double u =
        model::CruiseAcceleration(params.controller, v.speed_mps, params.loop.initial_mu,
                                  model::kNoNeighbour, model::kNoNeighbour);
    const double lagged = alpha * u + (1.0 - alpha) * v.accel_mps2;
    EXPECT_NEAR(sim.commands().back().value, v.speed_mps + lagged * kStep, kRealisedTolerance) << k;
    realised = lagged;
  }
}

TEST(ControlLoop, ACommandDelayAppliesEachCommandThatManyStepsLate) {
  // A lone vehicle below v*: nothing is sent for its first d steps (the fake's own model drives
  // it, as SUMO's would); from then on the speed sent at step k is v_k + u_{k-d} dt, with
  // u_{k-d} the controller's acceleration at the state of step k - d.
  constexpr int kDelay = 5;
  RuntimeParams params;
  params.loop.command_delay_steps = kDelay;
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("a", 100.0, 20.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  std::vector<double> issued;
  int late = 0;  // Steps whose sent command is not the one issued that step.
  for (int k = 0; k < 30; ++k) {
    ASSERT_TRUE(loop.StepOnce().Ok());
    const sumo::VehicleState& v = sim.Current().vehicles.front();
    issued.push_back(model::CruiseAcceleration(params.controller, v.speed_mps,
                                               params.loop.initial_mu, model::kNoNeighbour,
                                               model::kNoNeighbour));
    const auto speeds = std::count_if(sim.commands().begin(), sim.commands().end(), [](auto& c) {
      return c.kind == sumo::FakeSimulation::Command::Kind::kSpeed;
    });
    EXPECT_EQ(speeds, static_cast<long>(std::max(0, k + 1 - kDelay)))
        << k;  // One a step once the line is full.
    if (k < kDelay) continue;
    const double sent = sim.commands().back().value;
    EXPECT_NEAR(sent, v.speed_mps + issued[static_cast<std::size_t>(k - kDelay)] * kStep,
                kRealisedTolerance)
        << k;
    const double change =
        issued[static_cast<std::size_t>(k)] - issued[static_cast<std::size_t>(k - kDelay)];
    late += std::abs(change) * kStep > kRealisedTolerance ? 1 : 0;
  }
  // Late, not the current command: the speed rises under control, so u_k differs from u_{k-d}.
  EXPECT_GT(late, 15);
}

// A seed of P = 0.5 that controls `controlled` and leaves `left` to SUMO.
std::uint64_t SeedControlling(const std::string& controlled, const std::string& left) {
  for (std::uint64_t seed = 1;; ++seed) {
    if (DrawnControlled(0.5, seed, controlled) && !DrawnControlled(0.5, seed, left)) return seed;
  }
}

// The first speed command the fake received for `id` (NaN: none).
double FirstSpeedSent(const sumo::FakeSimulation& sim, const std::string& id) {
  for (const auto& c : sim.commands()) {
    if (c.kind == sumo::FakeSimulation::Command::Kind::kSpeed && c.id == id) return c.value;
  }
  return std::nan("");
}

TEST(ControlLoop, AControlledVehicleBrakesForTheSumoDrivenLeaderItClosesOn) {
  // 30 m behind a leader SUMO drives at 20 m/s, at 30 m/s: F_i alone brakes too late for a
  // leader that does not follow eq. (1); the braking guard toward it caps the command.
  RuntimeParams params;
  params.loop.penetration = 0.5;
  params.loop.penetration_seed = SeedControlling("follow", "lead");
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("lead", 320.0, 20.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("follow", 290.0, 30.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.StepOnce().Ok());
  const double force = model::CruiseAcceleration(params.controller, 30.0, params.loop.initial_mu,
                                                 30.0, model::kNoNeighbour);
  const double guard = coordinator::BrakingGuardAcceleration(
      params.controller, params.coordinator.cooperation, 30.0, 30.0, 20.0, 0.0);
  EXPECT_LT(guard, force);  // The guard acts.
  EXPECT_NEAR(FirstSpeedSent(sim, "follow"), 30.0 + guard * kStep, kRealisedTolerance);
  EXPECT_TRUE(std::isnan(FirstSpeedSent(sim, "lead")));  // SUMO's.
}

TEST(ControlLoop, AControlledVehicleYieldsToARampVehicleSumoMergesFirst) {
  // 60 m before the merge point at 30 m/s (there in 2 s), a ramp vehicle SUMO drives 30 m
  // before it: at 25 m/s it is there first (1.2 s), at 12 m/s within a second after (2.5 s), and
  // the main-road vehicle brakes for it as for a leader 30 m ahead; at 9 m/s (3.3 s) it comes
  // later, and standing (it waits for a gap) never: no leader then.
  const std::pair<double, bool> cases[] = {{25.0, true}, {12.0, true}, {9.0, false}, {0.0, false}};
  for (const auto& [ramp_speed, yields] : cases) {
    RuntimeParams params;
    params.loop.penetration = 0.5;
    params.loop.penetration_seed = SeedControlling("m", "r");
    sumo::FakeSimulation sim(Bronx(), kStep);
    ASSERT_TRUE(sim.AddVehicle(Main("m", 540.0, 30.0)).Ok());
    ASSERT_TRUE(sim.AddVehicle(Ramp("r", 220.0, ramp_speed, 0.0)).Ok());
    const coordinator::FixedGainPolicy policy;
    ControlLoop loop(params, sim, policy, nullptr);
    ASSERT_TRUE(loop.Initialise().Ok());
    ASSERT_TRUE(loop.StepOnce().Ok());
    const double force = model::CruiseAcceleration(params.controller, 30.0, params.loop.initial_mu,
                                                   model::kNoNeighbour, model::kNoNeighbour);
    const double guard = coordinator::BrakingGuardAcceleration(
        params.controller, params.coordinator.cooperation, 30.0, 30.0, ramp_speed, 0.0);
    if (yields) {
      EXPECT_LT(guard, force) << ramp_speed;  // The guard acts.
    }
    // In mixed traffic nothing below the floor (loop.fallback_decel_mps2) is commanded.
    const double yielding = std::max(std::min(force, guard), params.loop.fallback_decel_mps2);
    EXPECT_NEAR(FirstSpeedSent(sim, "m"), 30.0 + (yields ? yielding : force) * kStep,
                kRealisedTolerance)
        << ramp_speed;
  }
}

TEST(ControlLoop, InMixedTrafficTheForceNearLIsCutToTheLowerBound) {
  // 6.5 m behind a leader SUMO drives at the same 30 m/s (1.5 m above L, inside L + margin):
  // V'(s) makes F_i hundreds of m/s^2 of braking; the mixed-traffic filter sends u_min.
  RuntimeParams params;
  params.loop.penetration = 0.5;
  params.loop.penetration_seed = SeedControlling("follow", "lead");
  sumo::FakeSimulation sim(Bronx(), kStep);
  ASSERT_TRUE(sim.AddVehicle(Main("lead", 320.0, 30.0)).Ok());
  ASSERT_TRUE(sim.AddVehicle(Main("follow", 313.5, 30.0)).Ok());
  const coordinator::FixedGainPolicy policy;
  ControlLoop loop(params, sim, policy, nullptr);
  ASSERT_TRUE(loop.Initialise().Ok());
  ASSERT_TRUE(loop.StepOnce().Ok());
  const double force = model::CruiseAcceleration(params.controller, 30.0, params.loop.initial_mu,
                                                 6.5, model::kNoNeighbour);
  ASSERT_LT(force, -100.0);  // What the seed's law alone would send.
  const double u_min = params.coordinator.planner.min_accel_mps2;
  EXPECT_NEAR(FirstSpeedSent(sim, "follow"), 30.0 + u_min * kStep, kRealisedTolerance);
}

// A dense main road (3 s headway at v*, 0.33 veh/s) leaves no natural gap of t_min on both
// sides (a merge needs 4 s between two crossings). With cooperation (coordinator.cooperation,
// off by default) the main road opens one and the ramp vehicle merges on its plan, t_min from both
// neighbours, without being held; without it, it is held.
TEST(ControlLoop, DenseMainRoadMakesRoomForThePlannedRampVehicle) {
  auto run = [](bool cooperate, Recorder& recorder) {
    sumo::FakeSimulation sim(Bronx(), kStep);
    // 90 m apart from 10 m before the merge point, and the stream continuing from the start
    // of the road at the same headway.
    for (int i = 0; i < 7; ++i) {
      EXPECT_TRUE(sim.AddVehicle(Main("m" + std::to_string(i), 590.0 - 90.0 * i, 30.0)).Ok());
    }
    for (int k = 0; k < 12; ++k) {
      EXPECT_TRUE(
          sim.AddVehicle(Main("n" + std::to_string(k), 0.0, 30.0, 40.0 / 30.0 + 3.0 * k)).Ok());
    }
    EXPECT_TRUE(sim.AddVehicle(Ramp("r0", 0.0, 22.0, 0.5)).Ok());
    const coordinator::FixedGainPolicy policy;
    RuntimeParams params;
    params.coordinator.cooperation.enabled = cooperate;
    ControlLoop loop(params, sim, policy, &recorder);
    EXPECT_TRUE(loop.Initialise().Ok());
    EXPECT_TRUE(loop.Run(40.0).complete);
    return loop.metrics();
  };
  Recorder with, without;
  const RunMetrics m = run(true, with);
  EXPECT_EQ(m.merges, 1);
  EXPECT_EQ(m.unplanned_merges, 0);
  EXPECT_EQ(m.held_vehicle_steps, 0);
  EXPECT_GT(m.min_spacing_m, 5.0);
  EXPECT_EQ(m.clamped_commands, 0);
  ASSERT_EQ(with.merges.size(), 1u);
  const MergeRecord& r = with.merges[0];
  constexpr double kGapTolerance = 0.05;  // s: the 0.1 s step against the model's prediction.
  ASSERT_TRUE(r.gap_to_leader_s && r.gap_to_follower_s);
  EXPECT_GE(*r.gap_to_leader_s, 2.0 - kGapTolerance);
  EXPECT_GE(*r.gap_to_follower_s, 2.0 - kGapTolerance);
  // Main-road commands within the planner's acceleration bounds.
  for (const TrajectoryRow& row : with.all_rows) {
    if (row.road != Road::kMain || std::isnan(row.accel_cmd_mps2)) continue;
    EXPECT_GE(row.accel_cmd_mps2, -4.0 - 1e-9);
    EXPECT_LE(row.accel_cmd_mps2, 3.5 + 1e-9);
  }
  EXPECT_EQ(m.served.ramp_entered, 1);
  EXPECT_EQ(m.served.ramp_merged, 1);
  const RunMetrics alone = run(false, without);
  EXPECT_GT(alone.held_vehicle_steps, m.held_vehicle_steps);
  EXPECT_EQ(alone.cooperative_plans, 0);
}

// With cooperation the plans are checked against a new prediction every replan_interval_s even
// when no vehicle enters the main road: gain changes and guards make the road drift from the
// prediction a plan was made with (a leader late by 0.6 s at 0.2 veh/s before this check).
TEST(ControlLoop, CooperatingPlansAreRecheckedEveryReplanInterval) {
  auto run = [](bool cooperate) {
    sumo::FakeSimulation sim(Bronx(), kStep);
    for (int i = 0; i < 7; ++i) {
      EXPECT_TRUE(sim.AddVehicle(Main("m" + std::to_string(i), 590.0 - 90.0 * i, 30.0)).Ok());
    }
    EXPECT_TRUE(sim.AddVehicle(Ramp("r0", 0.0, 22.0, 0.5)).Ok());
    const coordinator::FixedGainPolicy policy;
    RuntimeParams params;
    params.coordinator.cooperation.enabled = cooperate;
    Recorder recorder;
    ControlLoop loop(params, sim, policy, &recorder);
    EXPECT_TRUE(loop.Initialise().Ok());
    EXPECT_TRUE(loop.Run(40.0).complete);
    EXPECT_EQ(recorder.merges.size(), 1u);
    const double planned_for_s =
        recorder.merges.empty()
            ? 0.0
            : recorder.merges[0].actual_merge_time_s - recorder.merges[0].plan_time_s;
    return std::pair{loop.metrics(), planned_for_s};
  };
  const auto [with, planned_for_s] = run(true);
  ASSERT_GT(planned_for_s, 3.0);
  const std::int64_t schedules = with.predictions + with.predictions_reused;
  // One at the plan, then one a second while it waits (the last second may end at the merge).
  EXPECT_GE(schedules, 1 + static_cast<std::int64_t>(std::floor(planned_for_s)) - 1);
  const auto [alone, unused] = run(false);
  EXPECT_LT(alone.predictions + alone.predictions_reused, schedules);
}

}  // namespace
}  // namespace mergemu::runtime
