// The error-controlled integrator (IntegratorKind::kDopri5) against the fixed-step RK4 reference,
// its force terms against the controller's, and the settled closed form.
#include <cmath>

#include <gtest/gtest.h>

#include "dopri5.hpp"
#include "mergemu/model/controller.hpp"
#include "mergemu/model/force_terms.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/settled.hpp"
#include "mergemu/net/distribution.hpp"
#include "test_support.hpp"

namespace mergemu::model {
namespace {

HorizonOptions With(IntegratorKind kind) {
  HorizonOptions h;
  h.integrator = kind;
  return h;
}

Eigen::VectorXd Gains(Eigen::Index n, double mu) { return Eigen::VectorXd::Constant(n, mu); }

PlatoonState Make(std::initializer_list<double> x, std::initializer_list<double> v) {
  PlatoonState s;
  s.position_m = Eigen::Map<const Eigen::VectorXd>(x.begin(), static_cast<Eigen::Index>(x.size()));
  s.speed_mps = Eigen::Map<const Eigen::VectorXd>(v.begin(), static_cast<Eigen::Index>(v.size()));
  return s;
}

TEST(ParseIntegrator, NamesRoundTripAndOthersAreRefused) {
  IntegratorKind kind = IntegratorKind::kDopri5;
  EXPECT_FALSE(ParseIntegrator("rk4", kind));
  EXPECT_EQ(kind, IntegratorKind::kDopri5);
  for (const IntegratorKind k : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    ASSERT_TRUE(ParseIntegrator(ToString(k), kind));
    EXPECT_EQ(kind, k);
  }
}

TEST(Dopri5, ReportsLeavingTheStateSpaceAsTheReferenceDoes) {
  // Closing at 35 m/s from 0.05 m above L: without step splitting no step of dt = 0.01 s can
  // stay in Omega; with the default splitting both integrators keep the run inside.
  const PlatoonState s = Make({0.0, -5.05}, {0.0, 35.0});
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    HorizonOptions h = With(kind);
    h.max_step_halvings = 0;
    const RunResult r = SimulateClosedLoop({}, h, s, Gains(2, 0.5));
    EXPECT_EQ(r.status, RunStatus::kLeftStateSpace) << ToString(kind);
    EXPECT_NE(r.message.find("state space"), std::string::npos);
    EXPECT_LT(r.summary.reached_time_s, h.horizon_s);
    h.max_step_halvings = 20;
    const RunResult kept = SimulateClosedLoop({}, h, s, Gains(2, 0.5));
    ASSERT_TRUE(kept.Completed()) << ToString(kind) << ": " << kept.message;
    EXPECT_GT(kept.summary.min_spacing_m, ControllerParams{}.min_spacing_m);
  }
}

TEST(ForceTerms, EqualTheControllersValues) {
  const ControllerParams p;
  const ForceTerms terms(p);
  constexpr double kTolerance = 1e-12;  // Relative, or absolute near zero.
  SplitMix64 rng(8);
  for (int trial = 0; trial < 2000; ++trial) {
    const int n = 1 + static_cast<int>(rng.Next() % 10);
    const PlatoonState s = testing::RandomPlatoon(rng, n, p.min_spacing_m + 0.01, 40.0, 0.0, 35.0);
    Eigen::VectorXd mu(n), expected(n), got(n);
    for (int i = 0; i < n; ++i) mu(i) = rng.Uniform(0.05, 2.0);
    PlatoonAccelerations(p, s.position_m, s.speed_mps, mu, expected);
    const double sum_sq =
        terms.Accelerations(n, s.position_m.data(), s.speed_mps.data(), mu.data(), got.data());
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(got(i), expected(i), kTolerance * std::max(1.0, std::abs(expected(i))));
    }
    EXPECT_NEAR(sum_sq, expected.squaredNorm(), kTolerance * std::max(1.0, sum_sq));
    const double x = rng.Uniform(-1.0, 1.0);
    EXPECT_NEAR(terms.Gain(x), GainShape(p, x), kTolerance);
    const double gap = rng.Uniform(p.min_spacing_m + 0.01, 30.0);
    EXPECT_NEAR(terms.Slope(gap), PotentialSlope(p, gap),
                kTolerance * std::max(1.0, std::abs(PotentialSlope(p, gap))));
  }
}

TEST(ForceTerms, NotFiniteAtOrBelowL) {
  const ForceTerms terms{ControllerParams{}};
  const double x[7] = {0, -20, -40, -45, -60, -80, -100};  // s_4 = 5 m = L.
  const double v[7] = {30, 30, 30, 30, 30, 30, 30};
  const double mu[7] = {0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  double a[7];
  EXPECT_FALSE(std::isfinite(terms.Accelerations(7, x, v, mu, a)));
  EXPECT_FALSE(std::isfinite(terms.Slope(4.0)));
}

TEST(SettledTail, RefusesASpacingThatIsOrWillBeWithinLambda) {
  const ControllerParams p;
  // Already within lambda.
  EXPECT_FALSE(SettledTailFrom(p, Eigen::Vector2d(0, -19.9), Eigen::Vector2d(30, 30),
                               Eigen::Vector2d(0.5, 0.5), 20.0)
                   .applies);
  // 21 m apart, the follower 3 m/s faster: with k = 0.52 it closes 3 / 0.52 = 5.8 m.
  EXPECT_FALSE(SettledTailFrom(p, Eigen::Vector2d(0, -21), Eigen::Vector2d(30, 33),
                               Eigen::Vector2d(0.5, 0.5), 20.0)
                   .applies);
  // Different gains: the gap first closes, then opens (one interior minimum below lambda).
  EXPECT_FALSE(SettledTailFrom(p, Eigen::Vector2d(0, -21), Eigen::Vector2d(27, 28),
                               Eigen::Vector2d(0.2, 2.0), 20.0)
                   .applies);
}

TEST(SettledTail, MatchesTheReferenceWhereSpacingsStayBeyondLambda) {
  const ControllerParams p;
  const HorizonOptions reference = With(IntegratorKind::kRk4Fixed);
  const PlatoonState s = Make({0, -40, -90, -130}, {33, 28, 31, 29.5});
  Eigen::VectorXd mu(4);
  mu << 0.3, 0.5, 1.2, 2.0;
  const SettledTail tail = SettledTailFrom(p, s.position_m, s.speed_mps, mu, reference.horizon_s);
  ASSERT_TRUE(tail.applies);
  const RunResult r = SimulateClosedLoop(p, reference, s, mu);
  ASSERT_TRUE(r.Completed());
  constexpr double kRelative = 1e-8;  // RK4 at dt = 0.01 s on exp(-k t), k <= 2.03.
  EXPECT_NEAR(tail.cost, r.summary.cost, kRelative * r.summary.cost);
  EXPECT_NEAR(tail.max_accel_mps2, r.summary.max_accel_mps2, 1e-9);
  EXPECT_NEAR(tail.min_accel_mps2, r.summary.min_accel_mps2, 1e-9);
  EXPECT_NEAR(tail.min_spacing_m, r.summary.min_spacing_m, 1e-6);
  // And dopri5 takes the closed form from t = 0: no step at all.
  const RunResult fast = SimulateClosedLoop(p, {}, s, mu);
  ASSERT_TRUE(fast.Completed());
  EXPECT_EQ(fast.summary.steps, 0);
  EXPECT_NEAR(fast.summary.cost, tail.cost, 1e-12 * tail.cost);
}

TEST(SettledGrid, AgreesWithTheClosedFormAtEveryGridTime) {
  // 10^4 steps of 0.1 s from a first time off the grid's origin: the advanced decay agrees
  // with SettledStateAt's exp and expm1 to rounding.
  const ControllerParams p;
  const PlatoonState s = Make({0, -40, -90, -130}, {33, 28, 31, 29.5});
  Eigen::VectorXd mu(4);
  mu << 0.05, 0.5, 1.2, 2.0;
  constexpr double kFirstS = 0.037, kStepS = 0.1;
  constexpr double kPositionM = 1e-9, kSpeedMps = 1e-12, kAccelMps2 = 1e-12;  // Rounding.
  SettledGrid grid(p, s.position_m, s.speed_mps, mu, kFirstS, kStepS);
  Eigen::VectorXd x(4), v(4), a(4), xe(4), ve(4), ae(4);
  for (int j = 0; j < 10000; ++j) {
    grid.Next(x, v, a);
    SettledStateAt(p, s.position_m, s.speed_mps, mu, kFirstS + j * kStepS, xe, ve, ae);
    for (int i = 0; i < 4; ++i) {
      ASSERT_NEAR(x(i), xe(i), kPositionM + 1e-15 * std::abs(xe(i))) << j << " " << i;
      ASSERT_NEAR(v(i), ve(i), kSpeedMps) << j << " " << i;
      ASSERT_NEAR(a(i), ae(i), kAccelMps2) << j << " " << i;
    }
  }
}

TEST(Dopri5, RecordsTheReferenceGrid) {
  const HorizonOptions reference = With(IntegratorKind::kRk4Fixed);
  for (const PlatoonState& s :
       {SampleBox({}, 1201, 0), net::SampleMerge({}, 1202, 0), net::SampleMerge({}, 1202, 1)}) {
    const RunResult a = SimulateClosedLoop({}, reference, s, Gains(7, 0.5), true);
    const RunResult b = SimulateClosedLoop({}, {}, s, Gains(7, 0.5), true);
    ASSERT_TRUE(a.Completed() && b.Completed());
    ASSERT_EQ(a.trajectory.time_s.size(), b.trajectory.time_s.size());
    for (std::size_t k = 0; k < a.trajectory.time_s.size(); ++k) {
      ASSERT_NEAR(a.trajectory.time_s[k], b.trajectory.time_s[k], 1e-12);
    }
    constexpr double kState = 1e-5;  // m and m/s
    constexpr double kAccel = 1e-4;  // m/s^2
    EXPECT_LT((a.trajectory.position_m - b.trajectory.position_m).cwiseAbs().maxCoeff(), kState);
    EXPECT_LT((a.trajectory.speed_mps - b.trajectory.speed_mps).cwiseAbs().maxCoeff(), kState);
    EXPECT_LT((a.trajectory.accel_mps2 - b.trajectory.accel_mps2).cwiseAbs().maxCoeff(), kAccel);
    // The summary of a recorded run is the one of an unrecorded run.
    const RunResult c = SimulateClosedLoop({}, {}, s, Gains(7, 0.5));
    EXPECT_NEAR(c.summary.cost, b.summary.cost, 1e-12 * b.summary.cost);
    EXPECT_NEAR(c.summary.max_accel_mps2, b.summary.max_accel_mps2, 1e-9);
  }
}

// The grid screen's cut-off: a run stops once its violation of the bounds exceeds the limit, with
// the figures so far (a lower bound of the finished run's violation, never below the limit);
// without a limit it is the plain run.
TEST(Dopri5Cutoff, StopsOnceTheViolationExceedsTheLimitAndKeepsTheFiguresSoFar) {
  const ControllerParams p;
  const AccelBounds bounds;
  const HorizonOptions h;
  auto violation = [&](const RunSummary& s) {
    return std::max(0.0, s.max_accel_mps2 - bounds.max_mps2) +
           std::max(0.0, bounds.min_mps2 - s.min_accel_mps2);
  };
  int stopped = 0;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const PlatoonState s = SampleBox({}, 1403, i);
    const Eigen::VectorXd mu = Gains(7, 0.05);
    RunResult full, plain, cut;
    detail::SimulateDopri5(p, h, s, mu, false, full, detail::kScreenTolerance);
    detail::SimulateDopri5(p, h, s, mu, false, plain, detail::kScreenTolerance,
                           {bounds.max_mps2, bounds.min_mps2});
    EXPECT_EQ(plain.summary.cost, full.summary.cost);
    EXPECT_EQ(plain.summary.steps, full.summary.steps);
    ASSERT_TRUE(full.Completed());
    const double limit = 0.05;  // m/s^2
    detail::SimulateDopri5(p, h, s, mu, false, cut, detail::kScreenTolerance,
                           {bounds.max_mps2, bounds.min_mps2, limit});
    ASSERT_TRUE(cut.Completed()) << "zone " << i;
    if (violation(full.summary) <= limit) {
      EXPECT_EQ(cut.summary.cost, full.summary.cost) << "zone " << i;
      EXPECT_EQ(cut.summary.reached_time_s, h.horizon_s);
      continue;
    }
    ++stopped;
    EXPECT_LT(cut.summary.reached_time_s, h.horizon_s) << "zone " << i;
    EXPECT_LT(cut.summary.steps, full.summary.steps);
    EXPECT_GT(violation(cut.summary), limit);
    EXPECT_LE(violation(cut.summary), violation(full.summary));
    EXPECT_LE(cut.summary.cost, full.summary.cost);
  }
  // The seed's box at the smallest gain breaks the bounds in most zones.
  EXPECT_GT(stopped, 10);
}

TEST(Dopri5Cutoff, StopsOnceJExceedsTheCostLimitWithJSoFarBetweenTheLimitAndTheFullJ) {
  const ControllerParams p;
  const HorizonOptions h;
  int stopped = 0;
  for (std::uint64_t i = 0; i < 20; ++i) {
    const PlatoonState s = SampleBox({}, 1404, i);
    const Eigen::VectorXd mu = Gains(7, 0.5);
    RunResult full, cut;
    detail::SimulateDopri5(p, h, s, mu, false, full, detail::kScreenTolerance);
    ASSERT_TRUE(full.Completed());
    detail::Dopri5Cutoff cutoff;
    cutoff.cost = 0.5 * full.summary.cost;  // Half-way: every run has to stop.
    detail::SimulateDopri5(p, h, s, mu, false, cut, detail::kScreenTolerance, cutoff);
    ASSERT_TRUE(cut.Completed()) << "zone " << i;
    if (full.summary.cost <= 0.0) continue;
    ++stopped;
    EXPECT_LT(cut.summary.reached_time_s, h.horizon_s) << "zone " << i;
    EXPECT_GT(cut.summary.cost, cutoff.cost) << "zone " << i;
    EXPECT_LE(cut.summary.cost, full.summary.cost) << "zone " << i;
  }
  EXPECT_EQ(stopped, 20);
}

// The accuracy the optimiser relies on, on fresh zones of both data-set distributions (the
// values of config/distributions.json are the structs' defaults), at mu = 0.5 and at a gain
// drawn over [0.05, 2].
void ExpectCloseToReference(const char* name, int seed, bool post_merge) {
  const ControllerParams p;
  const HorizonOptions reference = With(IntegratorKind::kRk4Fixed);
  const HorizonOptions fast = With(IntegratorKind::kDopri5);
  const AccelBounds bounds;
  constexpr int kZones = 1000;
  constexpr double kCostRelative = 1e-4;
  constexpr double kPeak_mps2 = 1e-3;
  SplitMix64 rng(static_cast<std::uint64_t>(seed));
  double worst_cost = 0.0, worst_peak = 0.0;
  for (int i = 0; i < kZones; ++i) {
    const auto index = static_cast<std::uint64_t>(i);
    const PlatoonState s = post_merge
                               ? net::SampleMerge({}, static_cast<std::uint64_t>(seed), index)
                               : SampleBox({}, static_cast<std::uint64_t>(seed), index);
    for (const double mu : {0.5, rng.Uniform(0.05, 2.0)}) {
      const CostEvaluation a = EvaluateCost(p, reference, bounds, s, mu);
      const CostEvaluation b = EvaluateCost(p, fast, bounds, s, mu);
      ASSERT_EQ(a.completed, b.completed) << name << " zone " << i << " mu " << mu;
      const double cost = std::abs(a.cost - b.cost) / a.cost;
      const double peak = std::max(std::abs(a.max_accel_mps2 - b.max_accel_mps2),
                                   std::abs(a.min_accel_mps2 - b.min_accel_mps2));
      EXPECT_LE(cost, kCostRelative) << name << " zone " << i << " mu " << mu;
      EXPECT_LE(peak, kPeak_mps2) << name << " zone " << i << " mu " << mu;
      worst_cost = std::max(worst_cost, cost);
      worst_peak = std::max(worst_peak, peak);
    }
  }
  ::testing::Test::RecordProperty("worst_cost_relative", std::to_string(worst_cost));
  ::testing::Test::RecordProperty("worst_peak_mps2", std::to_string(worst_peak));
}

TEST(Dopri5, MatchesTheReferenceOnFreshSection4Zones) {
  ExpectCloseToReference("section4", 1101, false);
}

TEST(Dopri5, MatchesTheReferenceOnFreshPostMergeZones) {
  ExpectCloseToReference("post_merge", 1102, true);
}

}  // namespace
}  // namespace mergemu::model
