#include "mergemu/model/optimizer.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "mergemu/model/sampling.hpp"
#include "mergemu/model/start_gains.hpp"
#include "test_support.hpp"

namespace mergemu::model {
namespace {

PlatoonState Sparse(double v0) {
  PlatoonState s;
  s.position_m.resize(4);
  s.position_m << 0, -30, -60, -100;
  s.speed_mps = Eigen::VectorXd::Constant(4, v0);
  return s;
}

TEST(OptimizeMu, RejectsInvalidOptions) {
  OptimizerOptions o;
  o.mu_max = o.mu_min;
  const MuSearchResult r = OptimizeMu({}, {}, {}, o, Sparse(28.0));
  EXPECT_EQ(r.status, MuStatus::kInvalidInput);
  EXPECT_NE(r.message.find("mu_max"), std::string::npos);
  EXPECT_EQ(r.evaluations, 0);
}

TEST(OptimizeMu, RejectsStateOutsideTheStateSpace) {
  PlatoonState s = Sparse(28.0);
  s.speed_mps(2) = 40.0;
  EXPECT_EQ(OptimizeMu({}, {}, {}, {}, s).status, MuStatus::kInvalidInput);
}

TEST(OptimizeMu, FlagsInfeasibleCasesAndMinimisesTheViolation) {
  // Close spacings and speeds far from v*: the first instant alone breaks the bounds for
  // every mu (seed Remark 2).
  PlatoonState s;
  s.position_m.resize(4);
  s.position_m << 0, -7, -14, -21;
  s.speed_mps.resize(4);
  s.speed_mps << 5, 35, 2, 34;
  const ControllerParams p;
  const HorizonOptions h;
  const AccelBounds b;
  const OptimizerOptions o;
  const MuSearchResult r = OptimizeMu(p, h, b, o, s);
  ASSERT_EQ(r.status, MuStatus::kInfeasible);
  EXPECT_FALSE(r.best.feasible);
  EXPECT_GT(r.best.violation_mps2, 0.0);
  EXPECT_FALSE(r.message.empty());
  for (int i = 0; i < o.grid_points; ++i) {
    const double mu = o.mu_min + i * (o.mu_max - o.mu_min) / (o.grid_points - 1);
    EXPECT_LE(r.best.violation_mps2, EvaluateCost(p, h, b, s, mu).violation_mps2 + 1e-12);
  }
}

// Where no gain meets the bounds at t = 0 and the run at the start bound's minimiser breaks
// them no more than at t = 0, that gain is the least violation: one run, and no gain of a fine
// grid does better.
TEST(OptimizeMu, TheStartBoundDecidesTheLeastViolationAfterOneRunWhereItIsAttained) {
  const ControllerParams p;
  const AccelBounds b;
  const OptimizerOptions o;
  int decided = 0;
  for (std::uint64_t i = 0; i < 400 && decided < 3; ++i) {
    const PlatoonState s = SampleBox(BoxDistribution{}, 31, i);
    const MuSearchResult r = OptimizeMu(p, {}, b, o, s);
    if (r.evaluations != 1) continue;
    ++decided;
    EXPECT_EQ(r.status, MuStatus::kInfeasible);
    const StartViolation v0 = LeastStartViolation(p, b, o.mu_min, o.mu_max, s);
    EXPECT_EQ(r.best.mu, v0.mu);
    EXPECT_NEAR(r.best.violation_mps2, v0.violation_mps2, 1e-9);
    for (int k = 0; k <= 120; ++k) {
      const double mu = o.mu_min + (o.mu_max - o.mu_min) * k / 120.0;
      EXPECT_GE(EvaluateCost(p, {}, b, s, mu).violation_mps2, r.best.violation_mps2 - 1e-9)
          << "zone " << i << ", mu " << mu;
    }
  }
  EXPECT_EQ(decided, 3) << "fewer than 3 zones decided by the start bound among the first 400";
}

// Under the cut-loop rule, where no gain meets the bounds at t = 0, the cut loop's search alone
// decides: its answer, no costlier (cut loop J) than any of its own grid points.
TEST(OptimizeMu, WithTheCutLoopRuleWhereNoGainMeetsTheBoundsAtTheStartTheCutLoopDecides) {
  const ControllerParams p;
  const AccelBounds b;
  OptimizerOptions o;
  o.infeasible_rule = InfeasibleRule::kCutLoop;
  int seen = 0;
  for (std::uint64_t i = 0; i < 100 && seen < 3; ++i) {
    const PlatoonState s = SampleBox({7, 8.0, 14.0, 5.0, 25.0}, 3, i);
    if (!StartFeasibleGains(p, b, o.mu_min, o.mu_max, s).Empty()) continue;
    const MuSearchResult r = OptimizeMu(p, {}, b, o, s);
    if (!r.cut_loop) continue;
    ++seen;
    EXPECT_EQ(r.status, MuStatus::kInfeasible);
    EXPECT_EQ(r.best.mu, r.cut_loop->mu);
    for (int k = 0; k < 10; ++k) {
      const double mu = o.mu_min + (o.mu_max - o.mu_min) * k / 9.0;
      const RunResult cut = SimulateClosedLoop(p, {}, s, Eigen::VectorXd::Constant(7, mu), false, b);
      if (!cut.Completed()) continue;
      // The search runs at the screen's tolerance: J within its 4e-3 margin.
      EXPECT_LE(r.cut_loop->cost, cut.summary.cost * (1.0 + 4e-3)) << "zone " << i << ", mu " << mu;
    }
  }
  EXPECT_EQ(seen, 3);
}

// A decoupled zone's optimum is mu_min in closed form: one run, and no gain of a grid is
// cheaper.
TEST(OptimizeMu, ADecoupledZoneIsDecidedAtMuMinAfterOneRun) {
  const ControllerParams p;
  const OptimizerOptions o;
  PlatoonState s;
  s.position_m.resize(3);
  s.position_m << 0.0, -60.0, -130.0;
  s.speed_mps.resize(3);
  s.speed_mps << 33.0, 31.0, 27.0;
  ASSERT_TRUE(DecoupledOverHorizon(p, 20.0, o.mu_min, s));
  const MuSearchResult r = OptimizeMu(p, {}, {}, o, s);
  EXPECT_EQ(r.status, MuStatus::kOptimal);
  EXPECT_EQ(r.evaluations, 1);
  EXPECT_EQ(r.best.mu, o.mu_min);
  for (int k = 1; k <= 40; ++k) {
    const double mu = o.mu_min + (o.mu_max - o.mu_min) * k / 40.0;
    EXPECT_GT(EvaluateCost(p, {}, {}, s, mu).cost, r.best.cost) << "mu " << mu;
  }
}

TEST(OptimizeMu, ReturnsLowerBoundInSparseClosedFormCase) {
  // J = n k (v0 - v*)^2 (1 - exp(-2 k T)) / 2 increases in k = mu + g(0): the optimum is mu_lo.
  const OptimizerOptions o;
  for (double v0 : {28.0, 31.5}) {
    const MuSearchResult r = OptimizeMu({}, {}, {}, o, Sparse(v0));
    ASSERT_EQ(r.status, MuStatus::kOptimal);
    EXPECT_TRUE(r.best.feasible);
    EXPECT_NEAR(r.best.mu, o.mu_min, 1e-3);
  }
}

TEST(OptimizeMu, FindsAFeasibleMuWheneverAGridPointIsFeasible) {
  const ControllerParams p;
  const HorizonOptions h;
  const AccelBounds b;
  OptimizerOptions o;
  o.grid_points = 20;
  SplitMix64 rng(31);
  int feasible_cases = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const PlatoonState s = testing::RandomPlatoon(rng, 7, 16.0, 24.0, 27.0, 34.0);
    double best_grid_cost = std::numeric_limits<double>::infinity();
    for (int i = 0; i < o.grid_points; ++i) {
      const double mu = i + 1 == o.grid_points
                            ? o.mu_max
                            : o.mu_min + i * (o.mu_max - o.mu_min) / (o.grid_points - 1);
      const CostEvaluation e = EvaluateCost(p, h, b, s, mu);
      if (e.feasible) best_grid_cost = std::min(best_grid_cost, e.cost);
    }
    const MuSearchResult r = OptimizeMu(p, h, b, o, s);
    // Never an infeasible mu presented as optimal.
    EXPECT_EQ(r.status == MuStatus::kOptimal, r.best.feasible);
    EXPECT_GE(r.best.mu, o.mu_min);
    EXPECT_LE(r.best.mu, o.mu_max);
    if (std::isfinite(best_grid_cost)) {
      ++feasible_cases;
      ASSERT_EQ(r.status, MuStatus::kOptimal) << "trial " << trial;
      EXPECT_LE(r.best.cost, best_grid_cost * (1.0 + 1e-12));
      EXPECT_LE(r.best.max_accel_mps2, b.max_mps2);
      EXPECT_GE(r.best.min_accel_mps2, b.min_mps2);
    } else {
      EXPECT_EQ(r.status, MuStatus::kInfeasible);
    }
  }
  // The box yields both kinds; a test that only ever saw one would prove little.
  EXPECT_GT(feasible_cases, 5);
  EXPECT_LT(feasible_cases, 40);
}

// Brent, started from the grid's best point and its neighbours, ends at a minimum of J: where the
// answer is feasible and lies inside [mu_min, mu_max] with feasible gains on both sides, J a step
// of 1e-3 to either side is no lower (to 1e-6 relative, well under the 1e-4 of dopri5's own
// error in J, which varies smoothly over such a step).
TEST(OptimizeMu, EndsAtALocalMinimumOfJ) {
  const AccelBounds b;
  const OptimizerOptions o;
  constexpr double kStep = 1e-3;
  constexpr double kRelative = 1e-6;
  int checked = 0;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const PlatoonState s = SampleBox({}, 1501, i);
    const MuSearchResult r = OptimizeMu({}, {}, b, o, s);
    if (r.status != MuStatus::kOptimal) continue;
    const double mu = r.best.mu;
    if (mu - kStep < o.mu_min || mu + kStep > o.mu_max) continue;
    const CostEvaluation below = EvaluateCost({}, {}, b, s, mu - kStep);
    const CostEvaluation above = EvaluateCost({}, {}, b, s, mu + kStep);
    if (!below.feasible || !above.feasible) continue;  // At the feasible set's edge.
    ++checked;
    EXPECT_LE(r.best.cost, below.cost * (1.0 + kRelative)) << "zone " << i << " mu " << mu;
    EXPECT_LE(r.best.cost, above.cost * (1.0 + kRelative)) << "zone " << i << " mu " << mu;
  }
  EXPECT_GE(checked, 5);
}

TEST(EvaluateCost, ViolationIsZeroExactlyWhenWithinBounds) {
  AccelBounds b;
  const CostEvaluation e = EvaluateCost({}, {}, b, Sparse(29.0), 0.5);
  EXPECT_TRUE(e.feasible);
  EXPECT_EQ(e.violation_mps2, 0.0);
  b.max_mps2 = 0.1;  // 29 -> 30 m/s at mu = 0.5 starts at about 0.52 m/s^2.
  const CostEvaluation tight = EvaluateCost({}, {}, b, Sparse(29.0), 0.5);
  EXPECT_FALSE(tight.feasible);
  EXPECT_NEAR(tight.violation_mps2, tight.max_accel_mps2 - 0.1, 1e-12);
}

// InfeasibleRule::kCutLoop: zones of close, slow followers, where no mu meets the bounds.
BoxDistribution CrowdedBox() { return {7, 8.0, 14.0, 5.0, 25.0}; }

OptimizerOptions CutLoopRule() {
  OptimizerOptions o;
  o.infeasible_rule = InfeasibleRule::kCutLoop;
  return o;
}

TEST(OptimizeMu, CutLoopRuleMinimisesTheCutLoopsJWhereNoMuMeetsTheBounds) {
  // The search runs at dopri5's screen tolerance (1.6e-3 relative in J, docs/model.md) on a
  // grid four times coarser; the answer is compared with full-accuracy cut runs at every point
  // of the full grid (measured: within 1.2e-3 relative of the best of them).
  constexpr double kScreenRelative = 4e-3;
  const ControllerParams p;
  const HorizonOptions h;
  const AccelBounds b;
  const OptimizerOptions o = CutLoopRule();
  int checked = 0;
  for (std::uint64_t i = 0; i < 30; ++i) {
    const PlatoonState s = SampleBox(CrowdedBox(), 79, i);
    const MuSearchResult least = OptimizeMu(p, h, b, {}, s);
    const MuSearchResult r = OptimizeMu(p, h, b, o, s);
    ASSERT_EQ(r.status, least.status) << "zone " << i;
    if (r.status != MuStatus::kInfeasible || !r.cut_loop) continue;
    ++checked;
    EXPECT_NE(r.message.find("cut"), std::string::npos);
    EXPECT_EQ(r.best.mu, r.cut_loop->mu);
    EXPECT_FALSE(r.best.feasible);
    EXPECT_LE(r.cut_loop->max_accel_mps2, b.max_mps2);
    EXPECT_GE(r.cut_loop->min_accel_mps2, b.min_mps2);
    for (int g = 0; g < o.grid_points; ++g) {
      const double mu = o.mu_min + g * (o.mu_max - o.mu_min) / (o.grid_points - 1);
      const RunResult run = SimulateClosedLoop(p, h, s, Eigen::VectorXd::Constant(7, mu), false, b);
      if (!run.Completed()) continue;
      EXPECT_LE(r.cut_loop->cost, run.summary.cost * (1.0 + kScreenRelative))
          << "zone " << i << " grid mu " << mu;
    }
  }
  EXPECT_GE(checked, 3) << "the box must hold infeasible zones whose cut loop completes";
}

TEST(OptimizeMu, InfeasibleRuleChangesNothingWhereSomeMuMeetsTheBounds) {
  int feasible = 0;
  for (std::uint64_t i = 0; i < 12; ++i) {
    const PlatoonState s = SampleBox({}, 80, i);
    const MuSearchResult least = OptimizeMu({}, {}, {}, {}, s);
    const MuSearchResult cut = OptimizeMu({}, {}, {}, CutLoopRule(), s);
    if (least.status != MuStatus::kOptimal) continue;
    ++feasible;
    EXPECT_EQ(cut.status, MuStatus::kOptimal);
    EXPECT_EQ(cut.best.mu, least.best.mu);
    EXPECT_EQ(cut.best.cost, least.best.cost);
    EXPECT_EQ(cut.evaluations, least.evaluations);
    EXPECT_FALSE(cut.cut_loop.has_value());
  }
  EXPECT_GE(feasible, 5);
}


// The comfort bound (AccelBounds::comfort_vehicle): one vehicle held to [-c, c] besides the
// bounds. Error paths first.
TEST(AccelBounds, RefusesAComfortBoundThatIsNotAVehicleOrNotPositive) {
  AccelBounds b;
  b.comfort_vehicle = -2;
  ASSERT_TRUE(b.Validate().has_value());
  EXPECT_EQ(b.Validate()->Message().rfind("comfort_vehicle = -2: expected", 0), 0u);
  b.comfort_vehicle = 1;
  b.comfort_mps2 = 0.0;
  ASSERT_TRUE(b.Validate().has_value());
  EXPECT_EQ(b.Validate()->Message().rfind("comfort_mps2 = 0: expected", 0), 0u);
  b.comfort_mps2 = std::nan("");
  EXPECT_TRUE(b.Validate().has_value());
  b.comfort_mps2 = 1.0;
  EXPECT_FALSE(b.Validate().has_value());
  EXPECT_EQ(b.MaxFor(1), 1.0);
  EXPECT_EQ(b.MinFor(1), -1.0);
  EXPECT_EQ(b.MaxFor(0), b.max_mps2);
  b.comfort_mps2 = 10.0;  // Looser than the bounds: the bounds hold.
  EXPECT_EQ(b.MaxFor(1), b.max_mps2);
  EXPECT_EQ(b.MinFor(1), b.min_mps2);
}

TEST(OptimizeMu, RefusesAComfortVehicleOutsideTheZone) {
  AccelBounds b;
  b.comfort_vehicle = 4;  // Sparse() holds 4 vehicles.
  b.comfort_mps2 = 1.0;
  const MuSearchResult r = OptimizeMu({}, {}, b, {}, Sparse(28.0));
  EXPECT_EQ(r.status, MuStatus::kInvalidInput);
  EXPECT_NE(r.message.find("comfort_vehicle = 4"), std::string::npos) << r.message;
  EXPECT_EQ(r.evaluations, 0);
}

// The extremes of F over the recorded dt grid, vehicle by vehicle.
struct GridExtremes {
  Eigen::VectorXd max_mps2;
  Eigen::VectorXd min_mps2;
};
GridExtremes Extremes(const ControllerParams& p, const HorizonOptions& h, const PlatoonState& s,
                      double mu) {
  const RunResult run = SimulateClosedLoop(
      p, h, s, Eigen::VectorXd::Constant(s.position_m.size(), mu), /*record_trajectory=*/true);
  EXPECT_TRUE(run.Completed()) << run.message;
  return {run.trajectory.accel_mps2.colwise().maxCoeff().transpose(),
          run.trajectory.accel_mps2.colwise().minCoeff().transpose()};
}

TEST(EvaluateCost, WithAComfortVehicleIsFeasibleExactlyWhenEveryVehicleMeetsItsOwnBounds) {
  const ControllerParams p;
  SplitMix64 rng(20261225);
  AccelBounds comfort;
  comfort.comfort_vehicle = 2;
  comfort.comfort_mps2 = 0.8;
  int differ = 0;
  for (const IntegratorKind kind : {IntegratorKind::kRk4Fixed, IntegratorKind::kDopri5}) {
    HorizonOptions h;
    h.integrator = kind;
    for (int k = 0; k < 20; ++k) {
      const PlatoonState s = testing::RandomPlatoon(rng, 5, 22.0, 45.0, 24.0, 34.0);
      const double mu = rng.Uniform(0.05, 1.5);
      const CostEvaluation plain = EvaluateCost(p, h, AccelBounds{}, s, mu);
      const CostEvaluation held = EvaluateCost(p, h, comfort, s, mu);
      // The same run: J is the same, and the carried extremes only widen.
      EXPECT_EQ(held.cost, plain.cost);
      EXPECT_GE(held.max_accel_mps2, plain.max_accel_mps2);
      EXPECT_LE(held.min_accel_mps2, plain.min_accel_mps2);
      const GridExtremes e = Extremes(p, h, s, mu);
      bool within = plain.feasible;
      within = within && e.max_mps2(2) <= comfort.MaxFor(2) && e.min_mps2(2) >= comfort.MinFor(2);
      EXPECT_EQ(held.feasible, within) << "zone " << k << " mu " << mu;
      EXPECT_EQ(held.feasible, held.violation_mps2 == 0.0);
      if (held.feasible != plain.feasible) ++differ;
    }
  }
  EXPECT_GT(differ, 0) << "no zone tested the comfort bound apart from the bounds";
}

// Where the search finds a gain, the comfort vehicle stays within its bound on the dt grid and
// everyone else within the bounds; the answer meets the bounds, so it can cost no less than
// the search's answer without the comfort bound (up to the two searches' own tolerance).
TEST(OptimizeMu, AComfortBoundKeepsItsVehicleWithinItOrNoGainIsFound) {
  constexpr double kSearchTolerance = 1e-3;  // Relative: Brent's and the screen's (dopri5.hpp).
  const ControllerParams p;
  const HorizonOptions h;
  const OptimizerOptions o;
  SplitMix64 rng(1225);
  int moved = 0;
  int found = 0;
  for (int k = 0; k < 24; ++k) {
    const PlatoonState s = testing::RandomPlatoon(rng, 5, 22.0, 45.0, 24.0, 34.0);
    AccelBounds comfort;
    comfort.comfort_vehicle = static_cast<int>(k % 5);
    comfort.comfort_mps2 = 0.6;
    const MuSearchResult plain = OptimizeMu(p, h, AccelBounds{}, o, s);
    const MuSearchResult held = OptimizeMu(p, h, comfort, o, s);
    ASSERT_NE(held.status, MuStatus::kInvalidInput) << held.message;
    if (held.status != MuStatus::kOptimal) continue;
    ++found;
    ASSERT_EQ(plain.status, MuStatus::kOptimal) << "zone " << k;
    const GridExtremes e = Extremes(p, h, s, held.best.mu);
    const Eigen::Index c = comfort.comfort_vehicle;
    EXPECT_LE(e.max_mps2(c), comfort.comfort_mps2) << "zone " << k;
    EXPECT_GE(e.min_mps2(c), -comfort.comfort_mps2) << "zone " << k;
    EXPECT_LE(e.max_mps2.maxCoeff(), comfort.max_mps2);
    EXPECT_GE(e.min_mps2.minCoeff(), comfort.min_mps2);
    EXPECT_GE(held.best.cost, plain.best.cost * (1.0 - kSearchTolerance)) << "zone " << k;
    if (held.best.mu != plain.best.mu) ++moved;
  }
  EXPECT_GT(found, 0);
  EXPECT_GT(moved, 0) << "the comfort bound never bound";
}

}  // namespace
}  // namespace mergemu::model
