#include "mergemu/coordinator/cooperation.hpp"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "mergemu/model/controller.hpp"
#include "support.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kExact = 1e-12;         // Same arithmetic, different path.
constexpr double kTimeTolerance = 1e-6;  // s.

using testing::Road;

// Cooperation is off by default; these tests are about it.
CooperationParams On() {
  CooperationParams p;
  p.enabled = true;
  return p;
}

model::HorizonOptions Horizon(double seconds, double dt = 0.02) {
  model::HorizonOptions h;
  h.horizon_s = seconds;
  h.time_step_s = dt;
  return h;
}

// A ramp vehicle 250 m before the merge point at 22 m/s, merging at 28 m/s.
CooperativeRequest RampAt(double now, model::PlatoonState road) {
  CooperativeRequest r;
  r.merge.time_s = now;
  r.merge.position_m = -250.0;
  r.merge.speed_mps = 22.0;
  r.merge.terminal_speed_mps = 28.0;
  r.mu = Eigen::VectorXd::Constant(road.position_m.size(), 0.5);
  r.road = std::move(road);
  return r;
}

// The loop's terminal-speed grid: 1 m/s steps over [23, 35] m/s, nearest to 28 first.
std::vector<double> Grid() { return {27, 29, 26, 30, 25, 31, 24, 32, 23, 33, 34, 35}; }

// A platoon at 30 m/s with a uniform time headway: positions -30 - k h v.
model::PlatoonState Platoon(int n, double headway_s, double first_m = -30.0) {
  std::vector<double> x, v;
  for (int k = 0; k < n; ++k) {
    x.push_back(first_m - k * headway_s * 30.0);
    v.push_back(30.0);
  }
  return Road(x, v);
}

TEST(CooperationParams, NamesTheBadField) {
  CooperationParams p;
  EXPECT_FALSE(p.Validate().has_value());
  p.width_m = 0.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(), "width_m = 0: expected a finite value > 0");
  p = {};
  p.max_candidates = 0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "max_candidates");
  p = {};
  p.max_predictions_per_step = 0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(), "max_predictions_per_step = 0: expected an integer in [1, 1000]");
  p = {};
  p.merge_comfort_mps2 = -1.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(),
            "merge_comfort_mps2 = -1: expected a finite value >= 0 (0: off)");
  p = {};
  p.max_push_mps2 = std::nan("");
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "max_push_mps2");
  p = {};
  p.merged_push_ramp_in_s = -1.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(), "merged_push_ramp_in_s = -1: expected a value in [0, 30] s");
  p.merged_push_ramp_in_s = 31.0;
  EXPECT_EQ(p.Validate()->field, "merged_push_ramp_in_s");
  p = {};
  p.guard_rate_per_s = -1.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(), "guard_rate_per_s = -1: expected a value in [0, 10] 1/s");
  p = {};
  p.yield_decel_mps2 = std::nan("");
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "yield_decel_mps2");
  p = {};
  p.yield_min_speed_mps = -1.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "yield_min_speed_mps");
  p = {};
  p.safety_decel_mps2 = -3.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "safety_decel_mps2");
  p = {};
  p.safety_margin_m = std::nan("");
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->field, "safety_margin_m");
  p = {};
  p.safety_rate_per_s = 0.0;
  ASSERT_TRUE(p.Validate().has_value());
  EXPECT_EQ(p.Validate()->Message(), "safety_rate_per_s = 0: expected a value in (0, 10] 1/s");
  CoordinatorParams c;
  c.cooperation.time_step_s = 2.0;
  ASSERT_TRUE(c.Validate().has_value());
  EXPECT_EQ(c.Validate()->field, "cooperation.time_step_s");
}

TEST(PredictCooperativeArrivals, RejectsAStateOutsideTheStateSpaceAndBadGains) {
  const model::ControllerParams c;
  const CooperationParams p = On();
  const auto close = Road({-10.0, -12.0}, {30.0, 30.0});  // Spacing 2 m < L.
  auto pred = PredictCooperativeArrivals(c, p, PlannerParams{}, Horizon(10), close,
                                         Eigen::Vector2d(0.5, 0.5), {}, 0.0, 10.0);
  EXPECT_EQ(pred.status, PredictionStatus::kInvalidInput);
  EXPECT_FALSE(pred.message.empty());
  const auto ok = Road({-10.0, -40.0}, {30.0, 30.0});
  pred = PredictCooperativeArrivals(c, p, PlannerParams{}, Horizon(10), ok,
                                    Eigen::Vector2d(0.5, -1.0), {}, 0.0, 10.0);
  EXPECT_EQ(pred.status, PredictionStatus::kInvalidInput);
  EXPECT_NE(pred.message.find("mu"), std::string::npos);
}

TEST(CooperativeSlope, ZeroBeyondTheRangeSaturatedBelowItAndMonotone) {
  CooperationParams p = On();
  p.max_push_mps2 = 1.5;
  p.width_m = 25.0;
  const double range = 69.0;
  EXPECT_EQ(CooperativeSlope(p, range, range), 0.0);
  EXPECT_EQ(CooperativeSlope(p, std::numeric_limits<double>::infinity(), range), 0.0);
  EXPECT_EQ(CooperativeSlope(p, range - 25.0, range), -1.5);
  EXPECT_EQ(CooperativeSlope(p, -40.0, range), -1.5);  // A vehicle alongside or beyond.
  EXPECT_NEAR(CooperativeSlope(p, range - 12.5, range), -0.75, kExact);  // S(1/2) = 1/2.
  double previous = -2.0;
  for (double s = 30.0; s <= 80.0; s += 0.01) {
    const double w = CooperativeSlope(p, s, range);
    EXPECT_GE(w, previous - kExact) << s;  // Non-decreasing in s: repulsive as V'.
    EXPECT_LE(w, 0.0);
    EXPECT_GE(w, -1.5);
    previous = w;
  }
  // C^1: one-sided slopes at both ends of the ramp vanish (S'(0) = S'(1) = 0).
  const double h = 1e-6;
  EXPECT_NEAR((CooperativeSlope(p, range - h, range) - 0.0) / h, 0.0, 1e-4);
  EXPECT_NEAR(
      (CooperativeSlope(p, range - 25.0, range) - CooperativeSlope(p, range - 25.0 + h, range)) / h,
      0.0, 1e-4);
}

TEST(CooperativeAccelerations, DisabledWithoutVirtualVehiclesIsTheSeedController) {
  const model::ControllerParams c;
  CooperationParams p;  // Off: no guard, no cut at u_max.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> gap(5.5, 60.0), speed(0.0, 35.0), mu(0.05, 2.0);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 9;
    Eigen::VectorXd x(n), v(n), m(n), ours(n), seed(n);
    x(0) = 0.0;
    for (int i = 0; i < n; ++i) {
      if (i > 0) x(i) = x(i - 1) - gap(rng);
      v(i) = speed(rng);
      m(i) = mu(rng);
    }
    CooperativeAccelerations(c, p, PlannerParams{}, x, v, m, {}, ours);
    model::PlatoonAccelerations(c, x, v, m, seed);
    for (int i = 0; i < n; ++i) EXPECT_NEAR(ours(i), seed(i), 1e-9 * (1.0 + std::abs(seed(i))));
  }
}

TEST(CooperativeAccelerations, FollowerBrakesLeaderIsPushedDisabledChangesNothing) {
  const model::ControllerParams c;
  CooperationParams p = On();
  // Two vehicles 80 m apart at v*, a virtual vehicle midway (slot 1): both within D = 69 m.
  const Eigen::Vector2d x(-20.0, -100.0), v(30.0, 30.0), mu(0.5, 0.5);
  const std::vector<VirtualState> virt{{-60.0, 28.0, 2.0, 1, 1.0, false}};
  Eigen::VectorXd a(2);
  CooperativeAccelerations(c, p, PlannerParams{}, x, v, mu, virt, a);
  EXPECT_GT(a(0), 0.0);  // Ahead of the slot: pushed forward.
  EXPECT_LT(a(1), 0.0);  // Behind it: held back.
  EXPECT_LE(std::abs(a(0)), p.max_push_mps2 + kExact);
  EXPECT_LE(std::abs(a(1)), p.max_push_mps2 + kExact);
  // Half weight: the ramp-in scales the term.
  std::vector<VirtualState> half = virt;
  half[0].weight = 0.5;
  Eigen::VectorXd b(2);
  CooperativeAccelerations(c, p, PlannerParams{}, x, v, mu, half, b);
  EXPECT_LT(std::abs(b(1)), std::abs(a(1)));
  p.enabled = false;
  CooperativeAccelerations(c, p, PlannerParams{}, x, v, mu, virt, a);
  EXPECT_NEAR(a(0), 0.0, kExact);
  EXPECT_NEAR(a(1), 0.0, kExact);
}

TEST(MergedPushWeight, ClosedFormsAndOffWithoutAMergeOrAtZero) {
  CooperationParams p = On();
  const CubicTrajectory own = CubicTrajectory::Through(0.0, -200.0, 25.0, 10.0, 0.0, 27.0);
  VirtualState merged{0.0, 0.0, 0.0, 1, 1.0, true, true, 10.0, &own};
  p.merged_push_ramp_in_s = 0.0;  // Off: pushed in full from the merge on.
  EXPECT_EQ(MergedPushWeight(p, &merged), 1.0);
  p.merged_push_ramp_in_s = 10.0;
  EXPECT_EQ(MergedPushWeight(p, nullptr), 1.0);  // Not a vehicle from the ramp.
  EXPECT_EQ(MergedPushWeight(p, &merged), 0.0);  // At its own t_f.
  merged.time_s = 12.5;                          // S(0.25) = 3/16 - 2/64.
  EXPECT_NEAR(MergedPushWeight(p, &merged), 0.15625, kExact);
  merged.time_s = 15.0;
  EXPECT_NEAR(MergedPushWeight(p, &merged), 0.5, kExact);
  merged.time_s = 20.0;
  EXPECT_EQ(MergedPushWeight(p, &merged), 1.0);
}

TEST(CooperativeAccelerations, AJustMergedLeaderOfASlotIsPushedAsItsOwnMergeAllows) {
  const model::ControllerParams c;
  // Vehicle 0 merged from the ramp at t_f = 10 s and is 20 m past the merge point at 27 m/s
  // (below v*); the next ramp vehicle is due 1 s ahead of vehicle 1, in slot 1 behind it.
  const CubicTrajectory own = CubicTrajectory::Through(0.0, -200.0, 25.0, 10.0, 0.0, 27.0);
  const Eigen::Vector2d x(20.0, -60.0), v(27.0, 30.0), mu(0.1, 0.1);
  const VirtualState next{-28.0, 28.0, 1.0, 1, 1.0, false};
  const VirtualState on_road{0.0, 0.0, 0.0, 1, 1.0, true, true, 10.0, &own};
  const auto lead_accel = [&](double ramp_in_s, double t_s, double weight) {
    CooperationParams p = On();
    p.merged_push_ramp_in_s = ramp_in_s;
    std::vector<VirtualState> virt{next, on_road};
    virt[0].weight = weight;
    virt[1].time_s = t_s;
    Eigen::VectorXd a(2);
    CooperativeAccelerations(c, p, PlannerParams{}, x, v, mu, virt, a);
    return a(0);
  };
  const double full = lead_accel(0.0, 10.0, 1.0);
  const double none = lead_accel(0.0, 10.0, 0.0);
  ASSERT_GT(full, none + 1.0);                    // The push matters here.
  EXPECT_NEAR(lead_accel(10.0, 10.0, 1.0), none, kExact);  // At its merge: not pushed.
  EXPECT_NEAR(lead_accel(10.0, 15.0, 1.0), lead_accel(0.0, 10.0, 0.5), kExact);  // Half.
  EXPECT_NEAR(lead_accel(10.0, 20.0, 1.0), full, kExact);  // In full from t_f + 10 s.
  EXPECT_NEAR(lead_accel(10.0, 10.0, 0.0), none, kExact);
}

TEST(SlotFor, VehiclesPastTheMergeOrArrivingEarlierAreAhead) {
  const auto road = Road({10.0, -30.0, -90.0}, {30.0, 30.0, 30.0});
  const std::vector<std::optional<double>> arrivals{std::nullopt, 1.0, 3.0};
  EXPECT_EQ(SlotFor(road, arrivals, 0.5), 1);
  EXPECT_EQ(SlotFor(road, arrivals, 2.0), 2);
  EXPECT_EQ(SlotFor(road, arrivals, 5.0), 3);
}

TEST(PlanCooperativeMerge, EmptyMainRoadGivesTheFreePlan) {
  const PlannerParams planner;
  const CooperationParams p = On();
  const model::ControllerParams c;
  CooperativeRequest r = RampAt(100.0, Road({}, {}));
  const CooperativePlan none = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  ASSERT_TRUE(none.plan.Planned()) << none.plan.message;
  EXPECT_NEAR(none.plan.merge_time_s(), PlanMerge(planner, r.merge).merge_time_s(), kTimeTolerance);
  r = RampAt(100.0, Road({400.0}, {30.0}));  // One vehicle far past the merge point.
  const CooperativePlan one = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  ASSERT_TRUE(one.plan.Planned()) << one.plan.message;
  const MergePlan free = PlanMerge(planner, r.merge);
  ASSERT_TRUE(free.Planned());
  EXPECT_NEAR(one.plan.merge_time_s(), free.merge_time_s(), kTimeTolerance);
  EXPECT_TRUE(one.natural);
}

TEST(PlanCooperativeMerge, TakesANaturalGapWhenThereIsOne) {
  const PlannerParams planner;
  const CooperationParams p = On();
  const model::ControllerParams c;
  // Headway 8 s: room for a merge between any two vehicles.
  const CooperativeRequest r = RampAt(0.0, Platoon(4, 8.0));
  const CooperativePlan plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  ASSERT_TRUE(plan.plan.Planned()) << plan.plan.message;
  EXPECT_GE(plan.plan.check.min_time_gap_s, planner.min_time_gap_s - kTimeTolerance);
}

// An independent run of the cooperative closed loop on a finer grid: every real vehicle's
// crossing is t_min from the planned t_f, spacing stays above L, speeds in [0, v_max],
// accelerations within the planner's bounds.
void ExpectGapOpened(const PlannerParams& planner, const CooperationParams& p,
                     const model::ControllerParams& c, const CooperativeRequest& r,
                     const CooperativePlan& plan) {
  const double tf = plan.plan.merge_time_s();
  std::vector<VirtualVehicle> all = r.scheduled;
  all.push_back(plan.vehicle);
  const CooperativePrediction fine = PredictCooperativeArrivals(
      c, p, planner, Horizon(60, 0.005), r.road, r.mu, all, r.merge.time_s, tf + 20.0);
  ASSERT_EQ(fine.status, PredictionStatus::kPredicted) << fine.message;
  for (std::size_t j = 0; j < fine.arrival_time_s.size(); ++j) {
    if (!fine.arrival_time_s[j]) continue;
    EXPECT_GE(std::abs(*fine.arrival_time_s[j] - tf), planner.min_time_gap_s) << "vehicle " << j;
  }
  EXPECT_GT(fine.min_spacing_m, c.min_spacing_m);
  EXPECT_GE(fine.min_speed_mps, 0.0);
  EXPECT_LE(fine.max_speed_mps, c.max_speed_mps);
  EXPECT_GE(fine.min_accel_mps2, planner.min_accel_mps2);
  EXPECT_LE(fine.max_accel_mps2, planner.max_accel_mps2);
}

TEST(PlanCooperativeMerge, OpensAGapInADensePlatoon) {
  const PlannerParams planner;  // t_min = 2 s: a merge needs 4 s between two crossings.
  const CooperationParams p = On();
  const model::ControllerParams c;
  // Headway 2.5 s (0.4 veh/s): no natural gap.
  CooperativeRequest r = RampAt(0.0, Platoon(16, 2.5, -20.0));  // 1.1 km: no gap behind.
  r.terminal_speeds_mps = Grid();
  MergeRequest natural = r.merge;
  const ArrivalPrediction arrivals = PredictArrivals(c, Horizon(60), r.road, r.mu, r.merge.time_s);
  natural.main_arrival_times_s = arrivals.KnownTimes();
  for (double v_f : Grid()) {
    natural.terminal_speed_mps = v_f;
    EXPECT_FALSE(PlanMerge(planner, natural).Planned()) << "no natural gap at v_f = " << v_f;
  }
  // The search goes on from step to step as the loop runs it, at most max_predictions_per_step
  // predictions each, from the first candidate after the last one tried.
  CooperativePlan plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  for (int step = 0; plan.out_of_budget && step < p.max_candidates; ++step) {
    r.resume_after_tf_s = plan.last_tried_tf_s;
    plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  }
  ASSERT_TRUE(plan.plan.Planned()) << plan.plan.message;
  EXPECT_FALSE(plan.natural);
  ExpectGapOpened(planner, p, c, r, plan);
}

// Eight vehicles at 27-33 m/s, 1.8-5 s apart, the first 10, 110 or 210 m before the merge point,
// and a ramp vehicle at 18-25 m/s 250 m out: the same 40 scenes for every test (seed 11).
class DenseScenes {
 public:
  CooperativeRequest Next(int scene) {
    std::vector<double> x{-10.0 - 100.0 * (scene % 3)}, v{speed_(rng_)};
    for (int k = 1; k < 8; ++k) {
      x.push_back(x.back() - headway_(rng_) * 30.0);
      v.push_back(speed_(rng_));
    }
    CooperativeRequest r = RampAt(0.0, Road(x, v));
    r.merge.speed_mps = ramp_(rng_);
    r.terminal_speeds_mps = Grid();
    return r;
  }

 private:
  std::mt19937_64 rng_{11};
  std::uniform_real_distribution<double> headway_{1.8, 5.0}, speed_{27.0, 33.0}, ramp_{18.0, 25.0};
};

TEST(PlanCooperativeMerge, RandomScenesKeepTheInvariants) {
  const PlannerParams planner;
  const CooperationParams p = On();
  const model::ControllerParams c;
  DenseScenes scenes;
  int planned = 0;
  for (int scene = 0; scene < 40; ++scene) {
    CooperativeRequest r = scenes.Next(scene);
    CooperativePlan plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
    for (int step = 0; plan.out_of_budget && step < p.max_candidates; ++step) {
      r.resume_after_tf_s = plan.last_tried_tf_s;  // The next step's search, as the loop runs it.
      plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
    }
    if (!plan.plan.Planned()) continue;
    ++planned;
    ExpectGapOpened(planner, p, c, r, plan);
  }
  EXPECT_GE(planned, 30);  // Cooperation finds a slot in most dense scenes.
}

// A ramp vehicle at 30 m/s that would merge at 34 m/s 3 s from now, just behind a leader at
// the merge point at 8 m/s: t_min holds, but the leader, at u_max, is then about 40 m ahead at
// 18.5 m/s and the merged vehicle would have to brake far beyond u_min (b < 0). The plan is
// later, where the braking guard's cap behind the leader predicted at t_f stays within u_min.
TEST(PlanCooperativeMerge, NoMergeFasterThanTheBrakingGuardAllowsBehindItsLeader) {
  const PlannerParams planner;
  const CooperationParams p = On();
  const model::ControllerParams c;
  CooperativeRequest r = RampAt(0.0, Road({0.0}, {8.0}));
  r.merge.position_m = -100.0;
  r.merge.speed_mps = 30.0;
  r.merge.terminal_speed_mps = 34.0;
  const MergePlan free = PlanMerge(planner, r.merge);
  ASSERT_TRUE(free.Planned()) << free.message;
  const double tf0 = free.merge_time_s();
  // The prediction runs until every virtual vehicle merged: the free plan's, in slot 1.
  const std::vector<VirtualVehicle> merging{MakeVirtualVehicle(c, free.trajectory, 1, 0.0)};
  const CooperativePrediction at_free = PredictCooperativeArrivals(
      c, p, planner, Horizon(60), r.road, r.mu, merging, 0.0, tf0 + 1.0, tf0);
  ASSERT_EQ(at_free.probe_position_m.size(), 1);
  EXPECT_LT(BrakingGuardAcceleration(c, p, at_free.probe_position_m(0), 34.0,
                                     at_free.probe_speed_mps(0), 0.0),
            planner.min_accel_mps2);
  const CooperativePlan plan = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  if (!plan.plan.Planned()) return;  // Refusing is allowed; merging too fast is not.
  EXPECT_GT(plan.plan.merge_time_s(), tf0 + kTimeTolerance);
  ASSERT_EQ(plan.prediction.probe_position_m.size(), 1);
  EXPECT_GE(BrakingGuardAcceleration(c, p, plan.prediction.probe_position_m(0),
                                     plan.terminal_speed_mps, plan.prediction.probe_speed_mps(0),
                                     std::min(plan.prediction.probe_accel_mps2(0), 0.0)),
            planner.min_accel_mps2 - kExact);
}

// The merge's comfort (merge_comfort_mps2): a ramp vehicle drawn to merge at 34 m/s about 2 s
// behind a leader that stays near 27 m/s (no push, no lead guard) is braked hard by the guard
// at once. Without the comfort that plan is taken; with 1 m/s^2 the plan merges slower (or
// later), so that the braking guard's cap behind the leader predicted at t_f stays within
// -1 m/s^2.
TEST(PlanCooperativeMerge, WithTheMergesComfortNoMergeIsBrakedBeyondItBehindItsLeader) {
  constexpr double kComfort_mps2 = 1.0;
  const PlannerParams planner;
  const model::ControllerParams c;
  // A leader that stays slow: its gain is mu_min's, so it returns to v* at about 0.2 m/s^2.
  CooperativeRequest r = RampAt(0.0, Road({-50.0}, {27.0}));
  r.mu = Eigen::VectorXd::Constant(1, 0.05);
  r.merge.position_m = -140.0;
  r.merge.speed_mps = 33.0;
  r.merge.terminal_speed_mps = 34.0;
  r.terminal_speeds_mps = {33, 35, 32, 31, 30, 29, 28, 27, 26, 25, 24, 23};
  const auto cap_of = [&](const CooperationParams& p, const CooperativePlan& plan) {
    return BrakingGuardAcceleration(c, p, plan.prediction.probe_position_m(0),
                                    plan.terminal_speed_mps, plan.prediction.probe_speed_mps(0),
                                    std::min(plan.prediction.probe_accel_mps2(0), 0.0));
  };
  // Neither the push nor the lead guard: the leader is not sped up to make room, so it is
  // still slow at t_f.
  CooperationParams unpushed = On();
  unpushed.max_push_mps2 = 0.0;
  unpushed.yield_decel_mps2 = 0.0;
  const CooperativePlan free = PlanCooperativeMerge(planner, unpushed, c, Horizon(60), r);
  ASSERT_TRUE(free.plan.Planned()) << free.plan.message;
  ASSERT_EQ(free.prediction.probe_position_m.size(), 1);
  EXPECT_LT(cap_of(unpushed, free), -kComfort_mps2);  // The case the comfort is for.
  CooperationParams p = unpushed;
  p.merge_comfort_mps2 = kComfort_mps2;
  const CooperativePlan held = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  ASSERT_TRUE(held.plan.Planned()) << held.plan.message;
  ASSERT_EQ(held.prediction.probe_position_m.size(), 1);
  EXPECT_GE(cap_of(p, held), -kComfort_mps2 - kExact);
  EXPECT_TRUE(held.terminal_speed_mps < free.terminal_speed_mps ||
              held.plan.merge_time_s() > free.plan.merge_time_s() + kTimeTolerance);
}

// With the merge's comfort the leader can be the ramp vehicle scheduled into the same slot just
// before: a second ramp vehicle 2 s behind one merging at 24 m/s may not arrive at 34 m/s.
TEST(PlanCooperativeMerge, WithTheMergesComfortTheRampVehicleAheadIsALeaderToo) {
  constexpr double kComfort_mps2 = 1.0;
  const PlannerParams planner;
  const model::ControllerParams c;
  CooperationParams p = On();
  p.merge_comfort_mps2 = kComfort_mps2;
  CooperativeRequest first = RampAt(0.0, Road({}, {}));
  first.merge.position_m = -60.0;
  first.merge.speed_mps = 24.0;
  first.merge.terminal_speed_mps = 24.0;
  const CooperativePlan ahead = PlanCooperativeMerge(planner, p, c, Horizon(60), first);
  ASSERT_TRUE(ahead.plan.Planned()) << ahead.plan.message;
  CooperativeRequest r = RampAt(0.0, Road({}, {}));
  r.merge.position_m = -154.0;
  r.merge.speed_mps = 33.0;
  r.merge.terminal_speed_mps = 34.0;
  r.terminal_speeds_mps = {33, 35, 32, 31, 30, 29, 28, 27, 26, 25, 24, 23};
  r.merge.ramp_plans = {ahead.plan.trajectory};
  r.scheduled = {ahead.vehicle};
  const CooperativePlan held = PlanCooperativeMerge(planner, p, c, Horizon(60), r);
  ASSERT_TRUE(held.plan.Planned()) << held.plan.message;
  const double tf = held.plan.merge_time_s();
  const VirtualState leader = StateAt(p, ahead.vehicle, tf, MergedAccelerationCut(p, planner));
  EXPECT_GE(BrakingGuardAcceleration(c, p, leader.position_m, held.terminal_speed_mps,
                                     leader.speed_mps, 0.0),
            -kComfort_mps2 - kExact);
  // Without the comfort the faster merge is taken, and the guard would brake it harder.
  r.scheduled = {ahead.vehicle};
  const CooperativePlan free = PlanCooperativeMerge(planner, On(), c, Horizon(60), r);
  ASSERT_TRUE(free.plan.Planned()) << free.plan.message;
  const VirtualState at_free =
      StateAt(On(), ahead.vehicle, free.plan.merge_time_s(), MergedAccelerationCut(On(), planner));
  EXPECT_LT(BrakingGuardAcceleration(c, On(), at_free.position_m, free.terminal_speed_mps,
                                     at_free.speed_mps, 0.0),
            -kComfort_mps2);
}

// max_predictions_per_step splits a search over calls, each resumed after the last candidate
// tried: the same request then ends in the plan (or the verdict) of the whole search.
TEST(PlanCooperativeMerge, ASearchSplitOverStepsEndsInThePlanOfTheWholeSearch) {
  const PlannerParams planner;
  CooperationParams whole_p = On();
  whole_p.max_predictions_per_step = 1000;
  CooperationParams step_p = On();
  step_p.max_predictions_per_step = 1;
  const model::ControllerParams c;
  DenseScenes scenes;
  int split = 0;
  for (int scene = 0; scene < 40; ++scene) {
    CooperativeRequest r = scenes.Next(scene);
    const CooperativePlan whole = PlanCooperativeMerge(planner, whole_p, c, Horizon(60), r);
    EXPECT_FALSE(whole.out_of_budget);
    CooperativePlan part;
    int calls = 0;
    do {
      part = PlanCooperativeMerge(planner, step_p, c, Horizon(60), r);
      ASSERT_LE(part.closed_loop_runs, 2);  // The base prediction, then one candidate.
      r.resume_after_tf_s = part.last_tried_tf_s;
      ++calls;
    } while (part.out_of_budget && calls < 100);
    ASSERT_FALSE(part.out_of_budget);
    split += calls > 1 ? 1 : 0;
    ASSERT_EQ(part.plan.Planned(), whole.plan.Planned()) << "scene " << scene;
    if (whole.plan.Planned()) {
      EXPECT_NEAR(part.plan.merge_time_s(), whole.plan.merge_time_s(), kTimeTolerance);
      EXPECT_EQ(part.vehicle.slot, whole.vehicle.slot);
    }
  }
  EXPECT_GE(split, 10);  // Scenes whose search took more than one candidate.
}

// A virtual state of `plan` at t_s, as StateAt gives it.
VirtualState At(const CooperationParams& p, const VirtualVehicle& v, double t_s) {
  return StateAt(p, v, t_s, std::numeric_limits<double>::infinity());
}

// Past t_f a vehicle merging at 3 m/s returns to v* under the loop's cut at u_max: at u_max
// until k (v* - v) = u_max, then the exponential, continuous in speed and position; without the
// cut, the exponential from v_f.
TEST(StateAt, AfterTfTheFreeRoadResponseIsCutAtUMax) {
  const CooperationParams p = On();
  const double tf = 4.0, v_f = 3.0, u = 3.5;
  const VirtualVehicle v = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -10.0, 2.0, tf, 0.0, v_f), 1, 0.0);
  const double k = v.settle_rate_per_s, v_star = v.desired_speed_mps;
  const VirtualState one = StateAt(p, v, tf + 1.0, u);
  EXPECT_NEAR(one.speed_mps, v_f + u, kExact);
  EXPECT_NEAR(one.position_m, v_f + 0.5 * u, kExact);
  const double uncut = v_star + (v_f - v_star) * std::exp(-k);
  EXPECT_NEAR(At(p, v, tf + 1.0).speed_mps, uncut, kExact);
  EXPECT_GT(uncut, v_f + u + 5.0);
  const double tau1 = (v_star - u / k - v_f) / u;  // Where the cut stops binding.
  for (double d : {-1e-7, 1e-7}) {
    const VirtualState s = StateAt(p, v, tf + tau1 + d, u);
    EXPECT_NEAR(s.speed_mps, v_star - u / k, 1e-6);
    EXPECT_NEAR(s.position_m, v_f * tau1 + 0.5 * u * tau1 * tau1, 1e-5);
  }
  const VirtualState late = StateAt(p, v, tf + tau1 + 2.0, u);
  EXPECT_NEAR(late.speed_mps, v_star - u / k * std::exp(-2.0 * k), kExact);
  EXPECT_LE(k * (v_star - late.speed_mps), u + kExact);  // Never above the cut once below it.
  // At v* already, nothing to cut: the two agree.
  const VirtualVehicle w = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -200.0, 28.0, tf, 0.0, 29.0), 1, 0.0);
  EXPECT_NEAR(StateAt(p, w, tf + 3.0, u).speed_mps, At(p, w, tf + 3.0).speed_mps, kExact);
}

// With the merge's comfort the loop cuts a merged vehicle's return at min(u_max, c), and the
// virtual vehicle's free-road response after t_f with it; off, u_max; without cooperation
// nothing is cut.
TEST(MergedAccelerationCut, IsTheMergesComfortBelowUMaxAndNoneWithoutCooperation) {
  const PlannerParams planner;  // u_max = 3.5 m/s^2.
  CooperationParams p = On();
  EXPECT_EQ(MergedAccelerationCut(p, planner), planner.max_accel_mps2);
  p.merge_comfort_mps2 = 2.0;
  EXPECT_EQ(MergedAccelerationCut(p, planner), 2.0);
  p.merge_comfort_mps2 = 5.0;
  EXPECT_EQ(MergedAccelerationCut(p, planner), planner.max_accel_mps2);
  p.enabled = false;
  EXPECT_EQ(MergedAccelerationCut(p, planner), std::numeric_limits<double>::infinity());
  p = On();
  p.merge_comfort_mps2 = 2.0;
  const VirtualVehicle v = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -10.0, 2.0, 4.0, 0.0, 3.0), 1, 0.0);
  const VirtualState one = StateAt(p, v, 5.0, MergedAccelerationCut(p, planner));
  EXPECT_NEAR(one.speed_mps, 3.0 + 2.0, kExact);  // A second at c from v_f = 3 m/s.
  EXPECT_NEAR(one.position_m, 3.0 + 0.5 * 2.0, kExact);
}

TEST(GuardAcceleration, ActsOnlyWithAPlanBeforeTfPlusHAndBeforeTheMergePoint) {
  const CooperationParams p = On();
  const VirtualVehicle v =
      MakeVirtualVehicle(model::ControllerParams{},
                         CubicTrajectory::Through(0.0, -200.0, 25.0, 8.0, 0.0, 25.0), 1, 0.0);
  const double h = 2.3;
  VirtualState none = At(p, v, 1.0);
  none.plan = nullptr;
  EXPECT_TRUE(std::isinf(GuardAcceleration(p, h, none, -100.0, 30.0)));
  EXPECT_TRUE(std::isinf(GuardAcceleration(p, h, At(p, v, 8.0 + h + 0.01), -5.0, 30.0)));
  EXPECT_TRUE(std::isinf(GuardAcceleration(p, h, At(p, v, 1.0), 1.0, 30.0)));  // Past x = 0.
  CooperationParams off = p;
  off.guard_rate_per_s = 0.0;
  EXPECT_TRUE(std::isinf(GuardAcceleration(off, h, At(p, v, 1.0), -100.0, 30.0)));
}

TEST(GuardAcceleration, ClosedFormOnTheTrackAndTheYieldFloorFarAheadOfIt) {
  const CooperationParams p = On();
  const double h = 2.3, tf = 8.0, v_f = 25.0;
  const VirtualVehicle v = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -200.0, 25.0, tf, 0.0, v_f), 1, 0.0);
  const double t = 3.0;
  const double on_track = v_f * (t - h - tf);  // P(t): crosses at t_f + h at v_f.
  // On the track at v_f: nothing to correct.
  EXPECT_NEAR(GuardAcceleration(p, h, At(p, v, t), on_track, v_f), 0.0, kExact);
  // 10 m behind it and 2 m/s slower: 2 k (2) + k^2 (10).
  const double k = p.guard_rate_per_s;
  EXPECT_NEAR(GuardAcceleration(p, h, At(p, v, t), on_track - 10.0, v_f - 2.0),
              2.0 * k * 2.0 + k * k * 10.0, kExact);
  // Far ahead of it: the yield floor, and none at standstill.
  EXPECT_NEAR(GuardAcceleration(p, h, At(p, v, t), on_track + 100.0, 30.0), -p.yield_decel_mps2,
              kExact);
  EXPECT_NEAR(GuardAcceleration(p, h, At(p, v, t), on_track + 100.0, 0.0), 0.0, kExact);
}

// The follower alone on the main road under the seed's law and the guard
// (CooperativeAccelerations), integrated at 5 ms from x0 at 30 m/s; its crossing time.
double FollowerCrossing(const CooperationParams& p, const VirtualVehicle& v, double x0,
                        double* min_accel) {
  const model::ControllerParams c;
  const PlannerParams planner;
  Eigen::VectorXd x(1), s(1), mu(1), a(1);
  x << x0;
  s << 30.0;
  mu << 0.5;
  constexpr double kDt = 0.005;
  *min_accel = 0.0;
  for (double t = 0.0; t < 40.0; t += kDt) {
    CooperativeAccelerations(c, p, planner, x, s, mu, {StateAt(p, v, t, std::numeric_limits<double>::infinity())}, a);
    *min_accel = std::min(*min_accel, a(0));
    const double before = x(0);
    x(0) += s(0) * kDt + 0.5 * a(0) * kDt * kDt;
    s(0) += a(0) * kDt;
    if (before < 0.0 && x(0) >= 0.0) return t + kDt * (-before) / (x(0) - before);
  }
  return -1.0;
}

TEST(GuardAcceleration, AFollowerStartingOnTheSafeSideArrivesTminAfterTheRampVehicle) {
  // The barrier's invariant: from e(0) >= 0 with e'(0) + k e(0) >= 0 the follower keeps e >= 0
  // while the yield floor does not bind, so it reaches the merge point no earlier than
  // t_f + h. Here it starts 10 m behind P(0), 5 m/s faster than v_f: at its own speed it would
  // cross 1.7 s too early.
  const PlannerParams planner;
  CooperationParams p = On();
  p.max_push_mps2 = 0.0;  // The guard alone.
  const double tf = 10.0, v_f = 25.0, h = planner.min_time_gap_s + p.time_margin_s;
  const VirtualVehicle v = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -250.0, 22.0, tf, 0.0, v_f), 0, 0.0);
  const double x0 = v_f * (-h - tf) - 10.0;
  ASSERT_GE((v_f - 30.0) + p.guard_rate_per_s * 10.0, 0.0);  // e'(0) + k e(0) >= 0.
  double min_accel = 0.0;
  CooperationParams off = p;
  off.guard_rate_per_s = 0.0;
  const double unguarded = FollowerCrossing(off, v, x0, &min_accel);
  EXPECT_LT(unguarded, tf + planner.min_time_gap_s);  // The case needs the guard.
  const double crossed = FollowerCrossing(p, v, x0, &min_accel);
  ASSERT_GT(crossed, 0.0);
  constexpr double kStepTolerance = 0.02;  // s: the 5 ms explicit step.
  EXPECT_GE(crossed, tf + h - kStepTolerance);
  EXPECT_LT(min_accel, 0.0);                           // It acted,
  EXPECT_GE(min_accel, -p.yield_decel_mps2 - kExact);  // asking no more than u_y.
}

TEST(LeadGuardAcceleration, NoFloorAfterTfClosedFormBeforeItBoundedByTheYield) {
  const CooperationParams p = On();
  const double h = 2.3, tf = 8.0, v_f = 25.0;
  const VirtualVehicle v = MakeVirtualVehicle(
      model::ControllerParams{}, CubicTrajectory::Through(0.0, -200.0, 25.0, tf, 0.0, v_f), 1, 0.0);
  EXPECT_TRUE(std::isinf(LeadGuardAcceleration(p, h, At(p, v, tf), -10.0, 20.0)));
  VirtualState none = At(p, v, 1.0);
  none.plan = nullptr;
  EXPECT_TRUE(std::isinf(LeadGuardAcceleration(p, h, none, -10.0, 20.0)));
  const double t = 3.0;
  const double q = v_f * (t + h - tf);  // Q(t): crosses h before t_f at v_f.
  const double k = p.guard_rate_per_s;
  // 1 m behind Q and 1 m/s slower than v_f: 2 k (1) + k^2 (1), below u_y.
  ASSERT_LT(2.0 * k + k * k, p.yield_decel_mps2);
  EXPECT_NEAR(LeadGuardAcceleration(p, h, At(p, v, t), q - 1.0, v_f - 1.0), 2.0 * k + k * k,
              kExact);
  // Far behind Q: at most u_y; far ahead of it: a floor well below anything the law asks.
  EXPECT_NEAR(LeadGuardAcceleration(p, h, At(p, v, t), q - 200.0, v_f), p.yield_decel_mps2, kExact);
  EXPECT_LT(LeadGuardAcceleration(p, h, At(p, v, t), q + 100.0, v_f), -10.0);
}

TEST(BrakingGuardAcceleration, OffInSteadyTrafficClosedFormOtherwise) {
  const model::ControllerParams c;
  const CooperationParams p = On();
  CooperationParams off = p;
  off.safety_decel_mps2 = 0.0;
  EXPECT_TRUE(std::isinf(BrakingGuardAcceleration(c, off, 10.0, 30.0, 20.0, -3.0)));
  // Equal speeds, leader steady: d k b / v > 0 above L + m.
  const double s = 20.0, v = 30.0;
  const double b = s - c.min_spacing_m - p.safety_margin_m;
  EXPECT_NEAR(BrakingGuardAcceleration(c, p, s, v, v, 0.0),
              p.safety_decel_mps2 * p.safety_rate_per_s * b / v, kExact);
  EXPECT_GT(BrakingGuardAcceleration(c, p, s, v, v, 0.0), 0.0);
  // Closing at 10 m/s, 40 m behind: b = 40 - 7 - (900 - 400) / 6 < 0, so it brakes.
  const double d = p.safety_decel_mps2, k = p.safety_rate_per_s;
  const double b2 = 40.0 - c.min_spacing_m - p.safety_margin_m - (900.0 - 400.0) / (2.0 * d);
  EXPECT_NEAR(BrakingGuardAcceleration(c, p, 40.0, 30.0, 20.0, -1.0),
              (d * (20.0 - 30.0) + 20.0 * -1.0 + d * k * b2) / 30.0, kExact);
  EXPECT_LT(BrakingGuardAcceleration(c, p, 40.0, 30.0, 20.0, -1.0), -1.0);
}

TEST(BrakingGuardAcceleration, BehindALeaderBrakingToAStopSpacingStaysAboveL) {
  // The leader brakes at 2 m/s^2 from 30 m/s to a stop; the follower, 25 m behind at 30 m/s
  // (inside lambda only late), under the seed's F_i capped by the braking guard.
  const model::ControllerParams c;
  const CooperationParams p = On();
  double x_l = 0.0, v_l = 30.0, x = -25.0, v = 30.0;
  constexpr double kDt = 0.005, kInf = std::numeric_limits<double>::infinity();
  double min_spacing = 1e9;
  for (double t = 0.0; t < 25.0; t += kDt) {
    const double a_l = v_l > 0.0 ? -2.0 : 0.0;
    const double seed = model::CruiseAcceleration(c, v, 0.5, x_l - x, kInf);
    const double a = std::min(seed, BrakingGuardAcceleration(c, p, x_l - x, v, v_l, a_l));
    x_l += v_l * kDt;
    v_l = std::max(0.0, v_l + a_l * kDt);
    x += v * kDt;
    v = std::max(0.0, v + a * kDt);
    min_spacing = std::min(min_spacing, x_l - x);
  }
  EXPECT_GT(min_spacing, c.min_spacing_m);
  EXPECT_LT(v, 0.5);  // It stopped behind the leader.
}

TEST(CooperativeAccelerations, EnabledCutsCommandsAtTheUpperBound) {
  const model::ControllerParams c;
  const PlannerParams planner;
  // Far below v* with a high gain: the seed's law asks 2 (30 - 5) = 50 m/s^2.
  const Eigen::Vector2d x(0.0, -200.0), v(5.0, 5.0), mu(2.0, 2.0);
  Eigen::VectorXd a(2);
  CooperativeAccelerations(c, CooperationParams{}, planner, x, v, mu, {}, a);
  EXPECT_GT(a(0), planner.max_accel_mps2);
  CooperativeAccelerations(c, On(), planner, x, v, mu, {}, a);
  EXPECT_NEAR(a(0), planner.max_accel_mps2, kExact);
  EXPECT_NEAR(a(1), planner.max_accel_mps2, kExact);
}

TEST(CooperativeAccelerations, EnabledCutsTheSeedsBrakingAtTheLowerBoundWhereTheGuardAllows) {
  const model::ControllerParams c;
  const PlannerParams planner;
  // A slow queue: 13 m behind a slower leader, low gain. The seed's repulsion V'(13 m) = -23.7
  // m/s^2 outweighs the pull to v*: F = (0.05 + 23.7 / 30) (30 - 10) - 23.7 = -6.9 m/s^2. The
  // braking margin b = 13 - 5 - 2 - (10^2 - 8^2) / (2 x 3) = 0: the vehicle can still stop
  // behind its leader at 3 m/s^2, so the braking guard asks nothing and the cut holds.
  const Eigen::Vector2d x(0.0, -13.0), v(8.0, 10.0), mu(0.05, 0.05);
  Eigen::VectorXd a(2);
  CooperativeAccelerations(c, CooperationParams{}, planner, x, v, mu, {}, a);
  EXPECT_LT(a(1), planner.min_accel_mps2 - 2.0);
  CooperativeAccelerations(c, On(), planner, x, v, mu, {}, a);
  EXPECT_NEAR(a(0), planner.max_accel_mps2, kExact);  // Far below v*, alone ahead: cut above.
  EXPECT_NEAR(a(1), planner.min_accel_mps2, kExact);
}

TEST(CooperativeAccelerations, TheBrakingGuardBrakesForAMergedVirtualVehicleAhead) {
  const model::ControllerParams c;
  const PlannerParams planner;
  const CooperationParams p = On();
  // A ramp vehicle that merged at 3 m/s (past its t_f, 5 m past the merge point) between a real
  // leader far ahead and a follower 90 m behind it at 30 m/s: the follower must brake for the
  // merged vehicle, not for its real leader 300 m ahead.
  const Eigen::Vector2d x(210.0, -85.0), v(30.0, 30.0), mu(0.5, 0.5);
  VirtualState merged{5.0, 3.0, 0.0, 1, 1.0, true};
  Eigen::VectorXd a(2);
  CooperativeAccelerations(c, p, planner, x, v, mu, {merged}, a);
  const double cap = BrakingGuardAcceleration(c, p, 90.0, 30.0, 3.0, 0.0);
  EXPECT_LT(cap, planner.min_accel_mps2);  // b = 90 - 7 - (900 - 9) / 6 < 0: an emergency.
  EXPECT_NEAR(a(1), cap, kExact);
  EXPECT_NEAR(a(0), 0.0, kExact);  // The leader at v* with nobody within lambda.
}

TEST(CooperativeAccelerations, TheBrakingGuardStillBrakesBeyondTheLowerBound) {
  const model::ControllerParams c;
  const PlannerParams planner;
  const CooperationParams p = On();
  // 8 m behind a leader 7 m/s slower: b = 8 - 7 - (15^2 - 8^2) / 6 = -25.8 m, an emergency in
  // which the guard's cap, not the bound, decides.
  const Eigen::Vector2d x(0.0, -8.0), v(8.0, 15.0), mu(0.5, 0.5);
  Eigen::VectorXd a(2);
  CooperativeAccelerations(c, p, planner, x, v, mu, {}, a);
  const double cap = BrakingGuardAcceleration(c, p, 8.0, 15.0, 8.0, a(0));
  EXPECT_LT(cap, planner.min_accel_mps2);
  EXPECT_NEAR(a(1), cap, kExact);
}

}  // namespace
}  // namespace mergemu::coordinator
