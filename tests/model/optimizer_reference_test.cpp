// OptimizeMu with its defaults against the reference search (the same search on the fixed-step
// RK4 reference with Brent to 24 bits, which is the optimiser as it was), on 1,000 fresh zones of
// each data-set distribution; and the warm start. Slow (two thousand reference searches): label
// `reference`.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/common/parallel.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/start_gains.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/net/distribution.hpp"

namespace mergemu::model {
namespace {

HorizonOptions Reference() {
  HorizonOptions h;
  h.integrator = IntegratorKind::kRk4Fixed;
  return h;
}

struct Pair {
  MuSearchResult reference, fast;
  CostEvaluation fast_on_reference;  // J and the peaks at the new mu, by the reference integrator.
};

void ExpectSameAnswers(const char* name, std::uint64_t seed, bool post_merge) {
  const ControllerParams p;
  const AccelBounds b;
  const OptimizerOptions o;
  // The reference is the search as it was: the RK4 reference integrator and Brent to 24 bits.
  OptimizerOptions as_it_was;
  as_it_was.brent_bits = 24;
  constexpr std::size_t kZones = 1000;
  constexpr double kCostRelative = 1e-3;
  constexpr double kViolation_mps2 = 1e-3;
  std::vector<Pair> pairs(kZones);
  common::ParallelFor(kZones, 0, [&](std::size_t i) {
    const PlatoonState s = post_merge ? net::SampleMerge({}, seed, i) : SampleBox({}, seed, i);
    pairs[i].reference = OptimizeMu(p, Reference(), b, as_it_was, s);
    pairs[i].fast = OptimizeMu(p, {}, b, o, s);
    pairs[i].fast_on_reference = EvaluateCost(p, Reference(), b, s, pairs[i].fast.best.mu);
  });
  int feasible = 0;
  for (std::size_t i = 0; i < kZones; ++i) {
    const Pair& r = pairs[i];
    ASSERT_EQ(r.fast.status, r.reference.status) << name << " zone " << i;
    if (r.reference.status == MuStatus::kOptimal) {
      ++feasible;
      EXPECT_LE(r.fast_on_reference.cost, r.reference.best.cost * (1.0 + kCostRelative))
          << name << " zone " << i;
      EXPECT_LE(r.fast_on_reference.violation_mps2, kViolation_mps2) << name << " zone " << i;
    } else {
      EXPECT_NEAR(r.fast.best.violation_mps2, r.reference.best.violation_mps2, kViolation_mps2)
          << name << " zone " << i;
    }
  }
  // Both kinds occur in both distributions; a set of one kind would prove little.
  EXPECT_GT(feasible, 100);
  EXPECT_LT(feasible, 950);
}

TEST(OptimizeMuReference, SameAnswersOnFreshSection4Zones) {
  ExpectSameAnswers("section4", 1301, false);
}

TEST(OptimizeMuReference, SameAnswersOnFreshPostMergeZones) {
  ExpectSameAnswers("post_merge", 1302, true);
}

TEST(OptimizeMuNear, RefusesAnEmptyBracket) {
  const PlatoonState s = SampleBox({}, 1303, 0);
  const MuSearchResult r = OptimizeMuNear({}, {}, {}, {}, s, 0.5, 0.0);
  EXPECT_EQ(r.status, MuStatus::kInvalidInput);
  EXPECT_NE(r.message.find("half_width"), std::string::npos);
  EXPECT_EQ(r.evaluations, 0);
}

TEST(OptimizeMuNear, FindsTheOptimumFromANearbyGuess) {
  const ControllerParams p;
  const AccelBounds b;
  const OptimizerOptions o;
  constexpr double kCostRelative = 1e-3;
  int checked = 0;
  for (std::uint64_t i = 0; i < 60 && checked < 15; ++i) {
    const PlatoonState s = net::SampleMerge({}, 1304, i);
    // A decoupled zone is decided in closed form after one run: no search to compare with.
    if (DecoupledOverHorizon(p, 20.0, o.mu_min, s)) continue;
    const MuSearchResult global = OptimizeMu(p, {}, b, o, s);
    if (global.status != MuStatus::kOptimal) continue;
    ++checked;
    const double guess = std::min(o.mu_max, global.best.mu + 0.04);
    const MuSearchResult near = OptimizeMuNear(p, {}, b, o, s, guess, 0.1);
    ASSERT_EQ(near.status, MuStatus::kOptimal) << "zone " << i;
    EXPECT_GE(near.best.mu, o.mu_min);
    EXPECT_LE(near.best.mu, o.mu_max);
    EXPECT_LE(near.best.cost, global.best.cost * (1.0 + kCostRelative)) << "zone " << i;
    EXPECT_LT(near.evaluations, global.evaluations);
  }
  EXPECT_GE(checked, 10);
}

}  // namespace
}  // namespace mergemu::model
