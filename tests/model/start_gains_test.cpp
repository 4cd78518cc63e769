#include "mergemu/model/start_gains.hpp"

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "mergemu/model/controller.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "test_support.hpp"

namespace mergemu::model {
namespace {

// The interval's edges come from one division each; F_i(0) at a gain this far inside (or
// outside) them is on the right side of the bound despite round-off.
constexpr double kEdge_mu = 1e-9;
constexpr double kExact = 1e-12;

PlatoonState Single(double v_mps) {
  PlatoonState s;
  s.position_m = Eigen::VectorXd::Constant(1, 0.0);
  s.speed_mps = Eigen::VectorXd::Constant(1, v_mps);
  return s;
}

// F_i(0; mu) for every vehicle.
Eigen::VectorXd StartForces(const ControllerParams& p, const PlatoonState& s, double mu) {
  Eigen::VectorXd f(s.position_m.size());
  PlatoonAccelerations(p, s.position_m, s.speed_mps,
                       Eigen::VectorXd::Constant(s.position_m.size(), mu), f);
  return f;
}

// v0(mu) with each vehicle measured from its own bounds: the largest excess above and below.
double StartViolationAt(const ControllerParams& p, const AccelBounds& b, const PlatoonState& s,
                        double mu) {
  const Eigen::VectorXd f = StartForces(p, s, mu);
  double above = 0.0;
  double below = 0.0;
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    above = std::max(above, f(i) - b.MaxFor(i));
    below = std::max(below, b.MinFor(i) - f(i));
  }
  return above + below;
}

bool MeetsBoundsAtStart(const ControllerParams& p, const AccelBounds& b, const PlatoonState& s,
                        double mu) {
  return StartViolationAt(p, b, s, mu) == 0.0;
}

// A gain kEdge_mu inside the interval meets the bounds at the start; one as far outside it
// does not (zone k).
void ExpectInIntervalExactly(const ControllerParams& p, const AccelBounds& b,
                             const PlatoonState& s, const GainInterval& g, double mu, int k) {
  const bool inside = !g.Empty() && mu >= g.lo_mu + kEdge_mu && mu <= g.hi_mu - kEdge_mu;
  const bool outside = g.Empty() || mu <= g.lo_mu - kEdge_mu || mu >= g.hi_mu + kEdge_mu;
  if (inside) {
    EXPECT_TRUE(MeetsBoundsAtStart(p, b, s, mu)) << "zone " << k << ", mu " << mu;
  }
  if (outside) {
    EXPECT_FALSE(MeetsBoundsAtStart(p, b, s, mu)) << "zone " << k << ", mu " << mu;
  }
}

TEST(StartFeasibleGains, IsEmptyWhenAGapIsAtMostLAndProjectionThenKeepsTheGain) {
  const ControllerParams p;
  PlatoonState s;
  s.position_m.resize(2);
  s.position_m << 0.0, -p.min_spacing_m;
  s.speed_mps = Eigen::VectorXd::Constant(2, 25.0);
  const GainInterval g = StartFeasibleGains(p, {}, 0.05, 2.0, s);
  EXPECT_TRUE(g.Empty());
  EXPECT_EQ(g.Project(0.7), 0.7);
}

TEST(StartFeasibleGains, IsEmptyWhereAHeldBackFollowerMustBrakeBeyondTheBoundAtEveryGain) {
  // The follower 6 m behind its leader at v* + 1: x = V'(6) is far below a_min, g(x) = -x / v*,
  // so F = -mu + x (1 + 1 / v*) < a_min for every mu > 0.
  const ControllerParams p;
  PlatoonState s;
  s.position_m.resize(2);
  s.position_m << 0.0, -6.0;
  s.speed_mps = Eigen::VectorXd::Constant(2, 31.0);
  const GainInterval g = StartFeasibleGains(p, {}, 0.05, 2.0, s);
  EXPECT_TRUE(g.Empty());
  // The search agrees: no gain of the range meets the bounds.
  EXPECT_EQ(OptimizeMu(p, {}, {}, {}, s).status, MuStatus::kInfeasible);
}

TEST(StartFeasibleGains, ClosedFormForOneVehicleBelowAndAtTheDesiredSpeed) {
  // One vehicle, no neighbour: x = 0 and F = -(mu + g(0)) (v - v*), so at v = 20 m/s
  // F = 10 (mu + g(0)) <= a_max = 3.5 gives mu <= 0.35 - g(0); the lower bound is mu_min.
  const ControllerParams p;
  const AccelBounds b;
  const GainInterval below = StartFeasibleGains(p, b, 0.05, 2.0, Single(20.0));
  EXPECT_NEAR(below.lo_mu, 0.05, kExact);
  EXPECT_NEAR(below.hi_mu, b.max_mps2 / 10.0 - GainShape(p, 0.0), kExact);
  EXPECT_NEAR(below.Project(1.0), below.hi_mu, kExact);
  EXPECT_EQ(below.Project(0.2), 0.2);
  // At v = v* every gain gives F = 0.
  const GainInterval at = StartFeasibleGains(p, b, 0.05, 2.0, Single(p.desired_speed_mps));
  EXPECT_EQ(at.lo_mu, 0.05);
  EXPECT_EQ(at.hi_mu, 2.0);
}

TEST(StartFeasibleGains, HoldsExactlyTheGainsWhoseStartForcesMeetTheBounds) {
  const ControllerParams p;
  const AccelBounds b;
  SplitMix64 rng(20261224);
  int empty = 0;
  int clipped = 0;
  for (int k = 0; k < 400; ++k) {
    const int n = 1 + static_cast<int>(rng.Uniform(0.0, 7.0));
    const PlatoonState s = testing::RandomPlatoon(rng, n, 5.6, 25.0, 0.5, 34.5);
    const GainInterval g = StartFeasibleGains(p, b, 0.05, 2.0, s);
    empty += g.Empty() ? 1 : 0;
    clipped += !g.Empty() && (g.lo_mu > 0.05 || g.hi_mu < 2.0) ? 1 : 0;
    for (double mu = 0.05; mu <= 2.0; mu += 0.0125) ExpectInIntervalExactly(p, b, s, g, mu, k);
  }
  // The draws cover all three cases.
  EXPECT_GT(empty, 0);
  EXPECT_GT(clipped, 0);
  EXPECT_GT(400 - empty - clipped, 0);
}

// A comfort vehicle (AccelBounds::comfort_vehicle) is held to its own, tighter bounds: the
// interval is still exactly the gains at which every F_i(0) meets its vehicle's bounds, it lies
// inside the interval without the comfort bound, and the least start violation is never above
// a fine grid's.
TEST(StartFeasibleGains, AComfortVehicleIsHeldToItsOwnBoundsAtTheStart) {
  const ControllerParams p;
  SplitMix64 rng(20261225);
  int narrowed = 0;
  for (int k = 0; k < 300; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 5, 5.6, 25.0, 0.5, 34.5);
    AccelBounds b;
    b.comfort_vehicle = k % 5;
    b.comfort_mps2 = 1.5;
    const GainInterval g = StartFeasibleGains(p, b, 0.05, 2.0, s);
    const GainInterval plain = StartFeasibleGains(p, AccelBounds{}, 0.05, 2.0, s);
    if (!g.Empty()) {
      EXPECT_FALSE(plain.Empty()) << "zone " << k;
      EXPECT_GE(g.lo_mu, plain.lo_mu) << "zone " << k;
      EXPECT_LE(g.hi_mu, plain.hi_mu) << "zone " << k;
    }
    if (!plain.Empty() && (g.Empty() || g.lo_mu > plain.lo_mu || g.hi_mu < plain.hi_mu)) {
      ++narrowed;
    }
    const StartViolation v = LeastStartViolation(p, b, 0.05, 2.0, s);
    EXPECT_EQ(v.violation_mps2 == 0.0, !g.Empty()) << "zone " << k;
    EXPECT_NEAR(v.violation_mps2, StartViolationAt(p, b, s, v.mu),
                kExact * std::max(1.0, v.violation_mps2))
        << "zone " << k;
    for (double mu = 0.05; mu <= 2.0; mu += 0.01) {
      ExpectInIntervalExactly(p, b, s, g, mu, k);
      EXPECT_LE(v.violation_mps2, StartViolationAt(p, b, s, mu) + kEdge_mu)
          << "zone " << k << ", mu " << mu;
    }
  }
  EXPECT_GT(narrowed, 0) << "the comfort bound never narrowed the interval";
}

TEST(StartFeasibleGains, AGainOutsideItMakesTheClosedLoopRunInfeasible) {
  const ControllerParams p;
  const AccelBounds b;
  SplitMix64 rng(7);
  int checked = 0;
  // Vehicles below v*: F_i(0) grows with mu, so large gains break a_max.
  for (int k = 0; k < 2000 && checked < 40; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 4, 5.6, 25.0, 5.0, 25.0);
    const GainInterval g = StartFeasibleGains(p, b, 0.05, 2.0, s);
    if (g.Empty() || g.hi_mu > 2.0 - 0.01) continue;
    ++checked;
    EXPECT_FALSE(EvaluateCost(p, {}, b, s, g.hi_mu + 0.01).feasible) << "zone " << k;
  }
  EXPECT_EQ(checked, 40);
}

TEST(LeastStartViolation, IsNotUniqueWhereTheStartViolationDoesNotDependOnTheGain) {
  // Both vehicles at v*: F_i(0) = x_i for every gain, and the pair 6 m apart breaks both bounds.
  const ControllerParams p;
  PlatoonState s;
  s.position_m.resize(2);
  s.position_m << 0.0, -6.0;
  s.speed_mps = Eigen::VectorXd::Constant(2, p.desired_speed_mps);
  const StartViolation v = LeastStartViolation(p, {}, 0.05, 2.0, s);
  EXPECT_GT(v.violation_mps2, 0.0);
  EXPECT_FALSE(v.unique);
}

TEST(LeastStartViolation, ClosedFormForOneVehicleAtRest) {
  // F(0) = 30 (mu + g(0)) > a_max on [0.2, 2]: v0 = 30 (mu + g(0)) - a_max, least at mu = 0.2.
  const ControllerParams p;
  const AccelBounds b;
  const StartViolation v = LeastStartViolation(p, b, 0.2, 2.0, Single(0.0));
  EXPECT_EQ(v.mu, 0.2);
  EXPECT_NEAR(v.violation_mps2, 30.0 * (0.2 + GainShape(p, 0.0)) - b.max_mps2, kExact);
  EXPECT_TRUE(v.unique);
  EXPECT_TRUE(StartFeasibleGains(p, b, 0.2, 2.0, Single(0.0)).Empty());
}

TEST(LeastStartViolation, IsZeroWhereSomeGainMeetsTheBoundsAtTheStartAndNeverAboveAGridsLeast) {
  const ControllerParams p;
  const AccelBounds b;
  SplitMix64 rng(99);
  for (int k = 0; k < 300; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 5, 5.6, 25.0, 0.5, 34.5);
    const StartViolation v = LeastStartViolation(p, b, 0.05, 2.0, s);
    EXPECT_EQ(v.violation_mps2 == 0.0, !StartFeasibleGains(p, b, 0.05, 2.0, s).Empty()) << k;
    for (double mu = 0.05; mu <= 2.0; mu += 0.01) {
      Eigen::VectorXd f(5);
      PlatoonAccelerations(p, s.position_m, s.speed_mps, Eigen::VectorXd::Constant(5, mu), f);
      const double v0 =
          std::max(0.0, f.maxCoeff() - b.max_mps2) + std::max(0.0, b.min_mps2 - f.minCoeff());
      EXPECT_LE(v.violation_mps2, v0 + kEdge_mu) << "zone " << k << ", mu " << mu;
    }
  }
}

PlatoonState Pair(double gap_m, double leader_mps, double follower_mps) {
  PlatoonState s;
  s.position_m.resize(2);
  s.position_m << 0.0, -gap_m;
  s.speed_mps.resize(2);
  s.speed_mps << leader_mps, follower_mps;
  return s;
}

TEST(DecoupledOverHorizon, ClosedFormForAPairAndAlwaysForOneVehicle) {
  // k = 0.05 + g(0), reach (1 - exp(-20 k)) / k: a follower 1 m/s faster closes that much.
  const ControllerParams p;
  const double k = 0.05 + GainShape(p, 0.0);
  const double reach_m = (1.0 - std::exp(-20.0 * k)) / k;
  const double edge_m = p.interaction_range_m + reach_m;
  EXPECT_TRUE(DecoupledOverHorizon(p, 20.0, 0.05, Single(12.0)));
  EXPECT_TRUE(DecoupledOverHorizon(p, 20.0, 0.05, Pair(edge_m + 0.01, 29.0, 30.0)));
  EXPECT_FALSE(DecoupledOverHorizon(p, 20.0, 0.05, Pair(edge_m - 0.01, 29.0, 30.0)));
  // A slower follower only opens the gap: lambda itself is the edge.
  EXPECT_TRUE(DecoupledOverHorizon(p, 20.0, 0.05, Pair(p.interaction_range_m + 0.01, 31.0, 28.0)));
  EXPECT_FALSE(DecoupledOverHorizon(p, 20.0, 0.05, Pair(p.interaction_range_m, 31.0, 28.0)));
}

// In a decoupled zone the run at any gain keeps every gap above lambda, and J grows with mu,
// so mu_min is the optimum.
TEST(DecoupledOverHorizon, KeepsEveryGapAboveLambdaAndJGrowingWithMu) {
  const ControllerParams p;
  SplitMix64 rng(4242);
  int decoupled = 0;
  for (int k = 0; k < 300 && decoupled < 30; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 5, 20.0, 90.0, 24.0, 34.0);
    if (!DecoupledOverHorizon(p, 20.0, 0.05, s)) continue;
    ++decoupled;
    double last_cost = -1.0;
    for (const double mu : {0.05, 0.06, 0.2, 0.5, 1.0, 2.0}) {
      const RunResult r = SimulateClosedLoop(p, {}, s, Eigen::VectorXd::Constant(5, mu));
      ASSERT_TRUE(r.Completed()) << r.message;
      EXPECT_GT(r.summary.min_spacing_m, p.interaction_range_m) << "zone " << k << ", mu " << mu;
      EXPECT_GT(r.summary.cost, last_cost) << "zone " << k << ", mu " << mu;
      last_cost = r.summary.cost;
    }
  }
  EXPECT_EQ(decoupled, 30);
}

// A pair already within lambda is coupled at every gain; one decoupled at mu_min needs no more.
TEST(SmallestDecoupledGain, IsNaNWhenNoGainDecouplesAndMuMinWhenItDoes) {
  const ControllerParams p;
  EXPECT_TRUE(std::isnan(SmallestDecoupledGain(p, 20.0, 0.05, 2.0,
                                               Pair(p.interaction_range_m - 1.0, 29.0, 30.0))));
  EXPECT_EQ(SmallestDecoupledGain(p, 20.0, 0.05, 2.0, Single(12.0)), 0.05);
  EXPECT_EQ(SmallestDecoupledGain(p, 20.0, 0.05, 2.0, Pair(60.0, 30.0, 30.0)), 0.05);
}

// For a pair the edge is closed form: the follower, c m/s faster, closes c (1 - exp(-k T)) / k
// with k = mu + g(0), which must stay below s - lambda. Solved here by Newton's method on k.
TEST(SmallestDecoupledGain, MatchesThePairsClosedFormEdge) {
  const ControllerParams p;
  const double gap_m = p.interaction_range_m + 12.0;
  const double closing_mps = 2.0;
  const double target_s = (gap_m - p.interaction_range_m) / closing_mps;  // 6 s
  double k = 0.5;
  for (int i = 0; i < 50; ++i) {
    const double e = std::exp(-20.0 * k);
    const double f = (1.0 - e) / k - target_s;
    const double df = (20.0 * k * e - (1.0 - e)) / (k * k);
    k -= f / df;
  }
  const double edge_mu = k - GainShape(p, 0.0);
  ASSERT_GT(edge_mu, 0.05);
  ASSERT_LT(edge_mu, 2.0);
  const PlatoonState s = Pair(gap_m, 28.0, 28.0 + closing_mps);
  const double mu_c = SmallestDecoupledGain(p, 20.0, 0.05, 2.0, s);
  EXPECT_NEAR(mu_c, edge_mu, 2.0 * kDecoupledGainTolerance_mu);
  EXPECT_TRUE(DecoupledOverHorizon(p, 20.0, mu_c, s));
  EXPECT_FALSE(DecoupledOverHorizon(p, 20.0, mu_c - 2.0 * kDecoupledGainTolerance_mu, s));
}

TEST(ClosedFormGain, KeepsNaNAndOnlyProjectsAGainBelowTheDecoupledRange) {
  const ControllerParams p;
  const PlatoonState s = Pair(p.interaction_range_m + 12.0, 28.0, 30.0);
  const GainInterval start = StartFeasibleGains(p, AccelBounds{}, 0.05, 2.0, s);
  ASSERT_FALSE(start.Empty());
  EXPECT_TRUE(std::isnan(ClosedFormGain(p, 20.0, 0.05, 2.0, start, s, std::nan(""))));
  const double mu_c = SmallestDecoupledGain(p, 20.0, 0.05, 2.0, s);
  const double below = 0.5 * (0.05 + mu_c);
  EXPECT_EQ(ClosedFormGain(p, 20.0, 0.05, 2.0, start, s, below), start.Project(below));
  EXPECT_EQ(ClosedFormGain(p, 20.0, 0.05, 2.0, start, s, 1.5), std::max(mu_c, start.lo_mu));
}

// On zones whose decoupled range starts inside (mu_min, mu_max): the closed forms' gain for a
// proposal never costs more than the proposal, meets the bounds wherever the proposal does, and
// the optimiser's mu* never lies above the best decoupled gain.
TEST(ClosedFormGain, NeverCostsMoreThanTheProposalAndBoundsTheOptimum) {
  constexpr double kCostSlack = 1e-9;  // Relative: the integrator's round-off between runs.
  constexpr double kOptimumSlack_mu = 1e-3;  // Brent's resolution of the optimiser (14 bits).
  const ControllerParams p;
  const HorizonOptions h;
  const AccelBounds b;
  const OptimizerOptions o;
  SplitMix64 rng(5151);
  int zones = 0;
  int moved_count = 0;
  for (int k = 0; k < 2000 && zones < 25; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 5, 22.0, 60.0, 24.0, 34.0);
    const double mu_c = SmallestDecoupledGain(p, h.horizon_s, o.mu_min, o.mu_max, s);
    if (!(mu_c > o.mu_min && mu_c < o.mu_max)) continue;
    const GainInterval start = StartFeasibleGains(p, b, o.mu_min, o.mu_max, s);
    ++zones;
    for (const double mu : {mu_c + 0.01, 0.5 * (mu_c + o.mu_max), o.mu_max}) {
      const double moved = ClosedFormGain(p, h.horizon_s, o.mu_min, o.mu_max, start, s, mu);
      const CostEvaluation at_mu = EvaluateCost(p, h, b, s, mu);
      const CostEvaluation at_moved = EvaluateCost(p, h, b, s, moved);
      if (moved != mu) ++moved_count;
      if (at_mu.feasible) {
        EXPECT_TRUE(at_moved.feasible) << "zone " << k << ", mu " << mu;
        EXPECT_LE(at_moved.cost, at_mu.cost * (1.0 + kCostSlack)) << "zone " << k << ", mu " << mu;
      }
    }
    const MuSearchResult r = OptimizeMu(p, h, b, o, s);
    if (r.status == MuStatus::kOptimal && !start.Empty() &&
        std::max(mu_c, start.lo_mu) <= start.hi_mu) {
      EXPECT_LE(r.best.mu, std::max(mu_c, start.lo_mu) + kOptimumSlack_mu) << "zone " << k;
    }
  }
  EXPECT_EQ(zones, 25);
  EXPECT_GT(moved_count, 25);
}

}  // namespace
}  // namespace mergemu::model
