// The coordinator's config section and the plan-merge input and output mappings.
#include "mergemu/config/coordinator_json.hpp"

#include <gtest/gtest.h>

#include "config_support.hpp"
#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

using testing::ErrorPath;

json Coordinator(json section) { return json{{"coordinator", std::move(section)}}; }

TEST(CoordinatorConfig, RejectsUnknownSectionsAndKeys) {
  Config c;
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"planer", json::object()}}), c);
            }),
            "coordinator.planer");
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"planner", {{"t_min", 2}}}}), c);
            }),
            "coordinator.planner.t_min");
}

TEST(CoordinatorConfig, RejectsOutOfRangeValuesByPath) {
  Config c;
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"planner", {{"min_accel_mps2", 0.5}}}}), c);
            }),
            "coordinator.planner.min_accel_mps2");
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"zone", {{"max_vehicles", 0}}}}), c);
            }),
            "coordinator.zone.max_vehicles");
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"prediction", {{"time_step_s", -1.0}}}}), c);
            }),
            "coordinator.prediction.time_step_s");
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"gain", {{"fixed_mu", "0.5"}}}}), c);
            }),
            "coordinator.gain.fixed_mu");
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"terminal_speed", {{"seed", -3}}}}), c);
            }),
            "coordinator.terminal_speed.seed");
}

TEST(CoordinatorConfig, RejectsUnknownPolicyNames) {
  Config c;
  try {
    ApplyJson(Coordinator({{"terminal_speed", {{"policy", "random"}}}}), c);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "coordinator.terminal_speed.policy");
    EXPECT_EQ(e.value(), "\"random\"");
    EXPECT_NE(e.expected().find("\"match_main_road\""), std::string::npos) << e.expected();
  }
  EXPECT_EQ(ErrorPath([&] {
              ApplyJson(Coordinator({{"gain", {{"policy", 1}}}}), c);
            }),
            "coordinator.gain.policy");
}

TEST(CoordinatorConfig, RejectsATerminalSpeedPolicyOutsideTheSpeedBounds) {
  Config c;
  const json j = Coordinator({{"planner", {{"max_speed_mps", 30.0}}},
                              {"terminal_speed", {{"policy", "fixed"}, {"fixed_mps", 31.0}}}});
  EXPECT_EQ(ErrorPath([&] { ApplyJson(j, c); }), "coordinator.terminal_speed.fixed_mps");
}

TEST(CoordinatorConfig, ReadsEverySectionAndRoundTrips) {
  Config c;
  const json j =
      Coordinator({{"planner",
                    {{"standstill_gap_m", 8.0},
                     {"time_headway_s", 0.8},
                     {"min_time_gap_s", 1.5},
                     {"min_speed_mps", 2.0},
                     {"max_speed_mps", 33.0},
                     {"min_accel_mps2", -3.0},
                     {"max_accel_mps2", 2.5},
                     {"ramp_zone_length_m", 180.0},
                     {"tolerance_s", 1e-5},
                     {"scan_step_s", 0.02}}},
                   {"zone", {{"upstream_m", 250.0}, {"downstream_m", 120.0}, {"max_vehicles", 5}}},
                   {"terminal_speed",
                    {{"policy", "match_main_road"},
                     {"uniform_min_mps", 24.0},
                     {"fixed_mps", 29.0},
                     {"seed", 99}}},
                   {"gain", {{"policy", "optimal"}, {"fixed_mu", 0.7}}},
                   {"prediction", {{"horizon_s", 40.0}, {"time_step_s", 0.05}}}});
  ApplyJson(j, c);
  const coordinator::CoordinatorParams& p = c.coordinator;
  EXPECT_EQ(p.planner.min_time_gap_s, 1.5);
  EXPECT_EQ(p.planner.ramp_zone_length_m, 180.0);
  EXPECT_EQ(p.zone.max_vehicles, 5);
  EXPECT_EQ(p.terminal_speed.policy, coordinator::TerminalSpeedMode::kMatchMainRoad);
  EXPECT_EQ(p.terminal_speed.seed, 99u);
  EXPECT_EQ(p.gain.policy, coordinator::GainPolicyKind::kOptimal);
  EXPECT_EQ(p.prediction.horizon_s, 40.0);
  // Written back and read again over the defaults, every value survives.
  Config again;
  ApplyJson(json{{"coordinator", ToJson(c).at("coordinator")}}, again);
  EXPECT_EQ(ToJson(again.coordinator), ToJson(c.coordinator));
  EXPECT_EQ(ToJson(c.coordinator).at("planner"), j.at("coordinator").at("planner"));
}

TEST(ParsePlanMergeInput, RequiresTimePositionAndSpeed) {
  const model::ControllerParams controller;
  const model::OptimizerOptions mu;
  EXPECT_EQ(ErrorPath([&] {
              (void)ParsePlanMergeInput(json{{"time", 0}, {"speed", 20}}, controller, mu);
            }),
            "position");
  EXPECT_EQ(ErrorPath([&] {
              (void)ParsePlanMergeInput(json{{"time", 0}, {"position", "x"}, {"speed", 20}},
                                        controller, mu);
            }),
            "position");
  EXPECT_EQ(ErrorPath([&] {
              (void)ParsePlanMergeInput(
                  json{{"time", 0}, {"position", -50}, {"speed", 20}, {"extra", 1}}, controller,
                  mu);
            }),
            "extra");
}

TEST(ParsePlanMergeInput, NamesTheBadElementOfArraysAndPlans) {
  const model::ControllerParams controller;
  const model::OptimizerOptions mu;
  const json base = {{"time", 0}, {"position", -50}, {"speed", 20}};
  json j = base;
  j["main_arrivals"] = {1.0, "two"};
  EXPECT_EQ(ErrorPath([&] { (void)ParsePlanMergeInput(j, controller, mu); }), "main_arrivals[1]");
  j = base;
  j["ramp_plans"] = {{{"t_f", 4.0}, {"coefficients", {1, 2, 3}}}};
  EXPECT_EQ(ErrorPath([&] { (void)ParsePlanMergeInput(j, controller, mu); }),
            "ramp_plans[0].coefficients");
  j = base;
  j["ramp_plans"] = {{{"coefficients", {1, 2, 3, 4}}}};
  EXPECT_EQ(ErrorPath([&] { (void)ParsePlanMergeInput(j, controller, mu); }), "ramp_plans[0].t_f");
  j = base;
  j["main_road"] = {{"positions", {-10, -12}}, {"speeds", {30, 30}}};
  EXPECT_EQ(ErrorPath([&] { (void)ParsePlanMergeInput(j, controller, mu); }),
            "main_road.positions[1]");
  j = base;
  j["terminal_speed"] = 0.0;
  EXPECT_EQ(ErrorPath([&] { (void)ParsePlanMergeInput(j, controller, mu); }), "terminal_speed");
}

TEST(ParsePlanMergeInput, ReadsARequestWithPlansAndMainRoad) {
  const model::ControllerParams controller;
  const model::OptimizerOptions mu;
  const coordinator::CubicTrajectory plan =
      coordinator::CubicTrajectory::Through(0.0, -60.0, 20.0, 4.0, 0.0, 25.0);
  const Eigen::Vector4d k = plan.SeedCoefficients();
  const json j = {{"time", 1.0},
                  {"position", -120.0},
                  {"speed", 22.0},
                  {"terminal_speed", 27.0},
                  {"vehicle", 12},
                  {"main_arrivals", {3.0, 9.5}},
                  {"ramp_plans", {{{"t_f", 4.0}, {"coefficients", {k(0), k(1), k(2), k(3)}}}}},
                  {"main_road", {{"positions", {-20.0, -80.0}}, {"speeds", {30.0, 29.0}}}}};
  const PlanMergeInput in = ParsePlanMergeInput(j, controller, mu);
  EXPECT_EQ(in.request.time_s, 1.0);
  EXPECT_EQ(in.request.position_m, -120.0);
  EXPECT_EQ(*in.terminal_speed_mps, 27.0);
  EXPECT_EQ(*in.vehicle, 12u);
  EXPECT_EQ(in.request.main_arrival_times_s, (std::vector<double>{3.0, 9.5}));
  ASSERT_EQ(in.request.ramp_plans.size(), 1u);
  const coordinator::CubicTrajectory& read = in.request.ramp_plans[0];
  EXPECT_EQ(read.end_time_s(), 4.0);
  for (double t = 1.0; t <= 4.0; t += 0.5) EXPECT_NEAR(read.Position(t), plan.Position(t), 1e-9);
  ASSERT_TRUE(in.main_road.has_value());
  EXPECT_EQ(in.main_road->state.position_m.size(), 2);
}

TEST(MergePlanJson, WritesTheSeedCoefficientsAndNullsWhenInfeasible) {
  coordinator::MergeRequest r;
  r.position_m = -150.0;
  r.speed_mps = 25.0;
  r.terminal_speed_mps = 28.0;
  const coordinator::MergePlan plan = coordinator::PlanMerge({}, r);
  ASSERT_TRUE(plan.Planned());
  const json out = ToJson(plan);
  EXPECT_EQ(out.at("status"), "planned");
  EXPECT_EQ(out.at("t_f").get<double>(), plan.merge_time_s());
  const Eigen::Vector4d k = plan.trajectory.SeedCoefficients();
  EXPECT_EQ(out.at("coefficients"), json({k(0), k(1), k(2), k(3)}));
  EXPECT_LE(out.at("max_accel").get<double>(), 3.5 + coordinator::kRoundOff);
  EXPECT_GT(out.at("min_speed").get<double>(), 0.0);

  r.position_m = -400.0;
  const json bad = ToJson(coordinator::PlanMerge({}, r));
  EXPECT_EQ(bad.at("status"), "infeasible");
  EXPECT_EQ(bad.at("reason"), "outside_zone");
  EXPECT_TRUE(bad.at("t_f").is_null());
  EXPECT_TRUE(bad.at("coefficients").is_null());
}

}  // namespace
}  // namespace mergemu::config
