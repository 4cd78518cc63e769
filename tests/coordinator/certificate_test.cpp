#include "mergemu/coordinator/certificate.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/model/start_gains.hpp"

namespace mergemu::coordinator {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

CertificateModel DefaultModel() { return CertificateModel{}; }

model::PlatoonState Section4Zone(std::uint64_t index) {
  return model::SampleBox(model::BoxDistribution{}, 31, index);
}

model::CostEvaluation Evaluate(const CertificateModel& m, const model::PlatoonState& zone,
                               double mu) {
  return model::EvaluateCost(m.controller, m.horizon, m.bounds, zone, mu);
}

model::GainInterval StartGains(const CertificateModel& m, const model::PlatoonState& zone) {
  return model::StartFeasibleGains(m.controller, m.bounds, m.options.mu_min, m.options.mu_max,
                                   zone);
}

// The search's order: feasible first, then J; the violation among infeasible evaluations.
bool Worse(const model::CostEvaluation& a, const model::CostEvaluation& b) {
  if (a.feasible != b.feasible) return b.feasible;
  if (a.feasible) return a.cost > b.cost;
  return a.violation_mps2 > b.violation_mps2;
}

TEST(CertificateParams, NamesTheFieldTheValueAndWhatWasExpected) {
  CertificateParams p;
  p.refine_half_width = -0.1;
  ASSERT_TRUE(p.Validate());
  EXPECT_EQ(p.Validate()->Message(), "refine_half_width = -0.1: expected a finite value > 0");
  p = CertificateParams{};
  p.refine_iterations = 101;
  EXPECT_EQ(p.Validate()->field, "refine_iterations");
  p = CertificateParams{};
  p.refine_bits = 3;
  EXPECT_EQ(p.Validate()->field, "refine_bits");
  p = CertificateParams{};
  p.baseline_mu = kNaN;
  EXPECT_EQ(p.Validate()->field, "baseline_mu");
  p = CertificateParams{};
  p.doubt_spread = -0.1;
  EXPECT_EQ(p.Validate()->Message(), "doubt_spread = -0.1: expected a finite value >= 0");
  EXPECT_FALSE(CertificateParams{}.Validate());
}

TEST(CertifyGain, RejectsAnEmptyZoneAndABaselineOutsideTheGainRange) {
  const CertifiedGain empty = CertifyGain(DefaultModel(), model::PlatoonState{}, 0.5);
  EXPECT_EQ(empty.status, CertificateStatus::kInvalidInput);
  EXPECT_EQ(empty.source, GainSource::kNone);
  EXPECT_FALSE(empty.message.empty());
  CertificateModel m = DefaultModel();
  m.certificate.baseline_mu = 2.5;
  const CertifiedGain outside = CertifyGain(m, Section4Zone(0), 0.5);
  EXPECT_EQ(outside.status, CertificateStatus::kInvalidInput);
  EXPECT_EQ(outside.message, "baseline_mu = 2.5: expected a gain in [mu_min, mu_max] = [0.05, 2]");
  EXPECT_EQ(outside.evaluations, 0);
}

TEST(CertifyGain, ZoneOutsideTheStateSpaceIsInvalidInput) {
  model::PlatoonState zone = Section4Zone(0);
  zone.speed_mps(2) = 40.0;  // Above v_max = 35 m/s.
  const CertifiedGain c = CertifyGain(DefaultModel(), zone, 0.5);
  EXPECT_EQ(c.status, CertificateStatus::kInvalidInput);
  EXPECT_NE(c.message.find("speed"), std::string::npos) << c.message;
}

// The baseline proposed: one evaluation, kept as the network's answer.
TEST(CertifyGain, TheBaselineItselfIsKeptAfterOneEvaluation) {
  const CertificateModel m = DefaultModel();
  for (std::uint64_t i = 0; i < 40; ++i) {
    const model::PlatoonState zone = Section4Zone(i);
    const model::CostEvaluation base = Evaluate(m, zone, 0.5);
    if (!base.feasible) continue;
    const CertifiedGain c = CertifyGain(m, zone, 0.5);
    EXPECT_EQ(c.source, GainSource::kNetwork);
    EXPECT_EQ(c.evaluations, 1);
    EXPECT_EQ(c.mu, 0.5);
    EXPECT_EQ(c.at_mu.cost, base.cost);
    return;
  }
  FAIL() << "no zone where mu = 0.5 meets the bounds among the first 40";
}

// A proposal no better than the optimiser's answer needs only its two evaluations.
TEST(CertifyGain, AFeasibleCheaperProposalIsKeptAfterTwoEvaluations) {
  const CertificateModel m = DefaultModel();
  for (std::uint64_t i = 0; i < 40; ++i) {
    const model::PlatoonState zone = Section4Zone(i);
    const model::MuSearchResult best =
        model::OptimizeMu(m.controller, m.horizon, m.bounds, m.options, zone);
    const model::CostEvaluation base = Evaluate(m, zone, 0.5);
    if (!best.best.feasible || !base.feasible || best.best.cost > base.cost) continue;
    const CertifiedGain c = CertifyGain(m, zone, best.best.mu);
    EXPECT_EQ(c.status, CertificateStatus::kCertified);
    EXPECT_EQ(c.source, GainSource::kNetwork);
    EXPECT_EQ(c.evaluations, 2);
    EXPECT_EQ(c.mu, best.best.mu);
    EXPECT_EQ(c.at_baseline.cost, base.cost);
    return;
  }
  FAIL() << "no zone with a feasible optimum among the first 40";
}

// Proposals that are not gains start the search from the baseline (NaN) or are clamped.
TEST(CertifyGain, AProposalThatIsNotAGainIsNeverKept) {
  const CertificateModel m = DefaultModel();
  const model::PlatoonState zone = Section4Zone(3);
  for (const double proposal : {kNaN, 5.0, -1.0, std::numeric_limits<double>::infinity()}) {
    const CertifiedGain c = CertifyGain(m, zone, proposal);
    ASSERT_NE(c.status, CertificateStatus::kInvalidInput) << c.message;
    EXPECT_NE(c.source, GainSource::kNetwork) << proposal;
    EXPECT_GE(c.mu, m.options.mu_min);
    EXPECT_LE(c.mu, m.options.mu_max);
    EXPECT_FALSE(Worse(c.at_mu, c.at_baseline)) << proposal;
  }
}

// The properties the certificate exists for, on seeded section4 zones and proposals across the
// gain range: never worse than the baseline, outside the bounds only where the full search finds
// no mu meeting them, the figures those of an independent evaluation at the answer. Every kind of
// decision must occur, so that none of the checks is vacuous.
TEST(CertifyGain, NeverWorseThanTheBaselineAndFeasibleWhereAnyMuIs) {
  const CertificateModel m = DefaultModel();
  std::map<GainSource, int> sources;
  model::SplitMix64 draws(77);
  for (std::uint64_t i = 0; i < 60; ++i) {
    const model::PlatoonState zone = Section4Zone(100 + i);
    const model::CostEvaluation base = Evaluate(m, zone, 0.5);
    const bool any_feasible =
        model::OptimizeMu(m.controller, m.horizon, m.bounds, m.options, zone).best.feasible;
    for (const double proposal : {m.options.mu_min, m.options.mu_max, draws.Uniform(0.05, 2.0)}) {
      const CertifiedGain c = CertifyGain(m, zone, proposal);
      ASSERT_NE(c.status, CertificateStatus::kInvalidInput) << c.message;
      ++sources[c.source];
      EXPECT_FALSE(Worse(c.at_mu, base)) << "zone " << i << " proposal " << proposal;
      if (base.feasible) {
        EXPECT_TRUE(c.at_mu.feasible);
        EXPECT_LE(c.at_mu.cost, base.cost);
      }
      EXPECT_EQ(c.at_mu.feasible, any_feasible) << "zone " << i << " proposal " << proposal;
      EXPECT_EQ(c.status == CertificateStatus::kCertified, c.at_mu.feasible);
      if (c.source == GainSource::kNetwork) {
        EXPECT_EQ(c.mu, StartGains(m, zone).Project(proposal));
      }
      if (c.source == GainSource::kBaseline) {
        EXPECT_EQ(c.mu, 0.5);
      }
      const model::CostEvaluation again = Evaluate(m, zone, c.mu);
      EXPECT_EQ(again.cost, c.at_mu.cost);
      EXPECT_EQ(again.feasible, c.at_mu.feasible);
      EXPECT_EQ(c.at_baseline.cost, base.cost);
    }
  }
  for (const GainSource s : {GainSource::kNetwork, GainSource::kRefined, GainSource::kOptimiser}) {
    EXPECT_GT(sources[s], 0) << ToString(s);
  }
}

// A proposal above the gains that meet the bounds at t = 0 would break them at once; it is
// evaluated at the interval's edge instead, and kept there when that edge certifies.
TEST(CertifyGain, AProposalOutsideTheGainsAdmittedAtTheStartIsMovedIntoThem) {
  const CertificateModel m = DefaultModel();
  for (std::uint64_t i = 0; i < 200; ++i) {
    const model::PlatoonState zone = Section4Zone(i);
    const model::GainInterval g = StartGains(m, zone);
    if (g.Empty() || g.hi_mu >= m.options.mu_max) continue;
    const model::CostEvaluation base = Evaluate(m, zone, 0.5);
    const model::CostEvaluation edge = Evaluate(m, zone, g.hi_mu);
    if (!edge.feasible || (base.feasible && edge.cost > base.cost)) continue;
    EXPECT_FALSE(Evaluate(m, zone, m.options.mu_max).feasible);
    const CertifiedGain c = CertifyGain(m, zone, m.options.mu_max);
    EXPECT_EQ(c.source, GainSource::kNetwork);
    EXPECT_EQ(c.proposed_mu, m.options.mu_max);
    EXPECT_EQ(c.mu, g.hi_mu);
    EXPECT_EQ(c.evaluations, 2);
    EXPECT_FALSE(c.start_infeasible);
    return;
  }
  FAIL() << "no zone among the first 200 whose start-admitted gains end below mu_max at a "
            "certifiable edge";
}

// Where no gain meets the bounds at t = 0 the local search could certify nothing: the two
// first evaluations are followed by the full search alone, whose answer is the decision.
TEST(CertifyGain, WhereNoGainMeetsTheBoundsAtTheStartOnlyTheFullSearchRuns) {
  const CertificateModel m = DefaultModel();
  int seen = 0;
  for (std::uint64_t i = 0; i < 60 && seen < 3; ++i) {
    const model::PlatoonState zone = Section4Zone(i);
    if (!StartGains(m, zone).Empty()) continue;
    ++seen;
    const model::MuSearchResult full =
        model::OptimizeMu(m.controller, m.horizon, m.bounds, m.options, zone);
    ASSERT_EQ(full.status, model::MuStatus::kInfeasible);
    const CertifiedGain c = CertifyGain(m, zone, 1.0);
    EXPECT_TRUE(c.start_infeasible);
    EXPECT_EQ(c.status, CertificateStatus::kLeastViolation);
    EXPECT_EQ(c.evaluations, 2 + full.evaluations);
    EXPECT_FALSE(Worse(c.at_mu, c.at_baseline));
    if (c.source == GainSource::kOptimiser) {
      EXPECT_EQ(c.mu, full.best.mu);
    }
  }
  EXPECT_EQ(seen, 3) << "fewer than 3 zones without a start-admitted gain among the first 60";
}

// A decoupled zone's optimum is mu_min in closed form: it is taken whatever the proposal, after
// the baseline's evaluation and its own.
TEST(CertifyGain, InADecoupledZoneTakesMuMinWhateverTheProposal) {
  const CertificateModel m = DefaultModel();
  model::PlatoonState zone;
  zone.position_m.resize(3);
  zone.position_m << 0.0, -60.0, -130.0;
  zone.speed_mps.resize(3);
  zone.speed_mps << 33.0, 31.0, 27.0;
  for (const double proposal : {kNaN, 0.05, 0.7, 2.0}) {
    const CertifiedGain c = CertifyGain(m, zone, proposal);
    EXPECT_EQ(c.source, GainSource::kClosedForm) << proposal;
    EXPECT_EQ(c.status, CertificateStatus::kCertified);
    EXPECT_EQ(c.mu, m.options.mu_min);
    EXPECT_EQ(c.evaluations, 2);
    EXPECT_LE(c.at_mu.cost, c.at_baseline.cost);
  }
  // Followers 4 m/s faster than their leaders close more than 40 m of those gaps: no longer
  // decoupled, not decided so.
  zone.speed_mps << 27.0, 31.0, 33.0;
  EXPECT_NE(CertifyGain(m, zone, 0.7).source, GainSource::kClosedForm);
}

// A zone coupled at mu_min whose decoupled range starts inside the gain range: a proposal above
// its best decoupled gain is evaluated at that gain instead (model::ClosedFormGain), which never
// costs more, and kept as the network's decision after two evaluations when it certifies.
TEST(CertifyGain, AProposalAboveTheBestDecoupledGainIsMovedDownToIt) {
  const CertificateModel m = DefaultModel();
  model::PlatoonState zone;
  zone.position_m.resize(3);
  zone.position_m << 0.0, -32.0, -100.0;  // The first follower, 2 m/s faster, 32 m behind.
  zone.speed_mps.resize(3);
  zone.speed_mps << 28.0, 30.0, 29.0;
  const double mu_c = model::SmallestDecoupledGain(m.controller, m.horizon.horizon_s,
                                                   m.options.mu_min, m.options.mu_max, zone);
  ASSERT_GT(mu_c, m.options.mu_min);
  ASSERT_LT(mu_c, 1.0);
  const model::GainInterval g = StartGains(m, zone);
  const double best = std::max(mu_c, g.lo_mu);
  ASSERT_LE(best, g.hi_mu);
  const CertifiedGain c = CertifyGain(m, zone, 1.0);
  EXPECT_EQ(c.source, GainSource::kNetwork);
  EXPECT_EQ(c.proposed_mu, 1.0);
  EXPECT_EQ(c.mu, best);
  EXPECT_EQ(c.evaluations, 2);
  EXPECT_LE(c.at_mu.cost, Evaluate(m, zone, 1.0).cost);
  // Below the decoupled range the proposal is evaluated as it is.
  const double below = 0.5 * (m.options.mu_min + mu_c);
  EXPECT_EQ(CertifyGain(m, zone, below).at_mu.mu, g.Project(below));
}

// A proposal in doubt runs the bracketed search whatever it gives, so on every zone its answer
// ranks at least as high as the same proposal's without doubt, for at most the search's runs.
TEST(CertifyGain, AProposalInDoubtIsRefinedAndNeverRanksBelowTheSameProposalWithout) {
  const CertificateModel m = DefaultModel();
  int refined = 0;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const model::PlatoonState zone = Section4Zone(i);
    const double proposal = 0.3;  // A plausible gain, rarely the optimum.
    const CertifiedGain sure = CertifyGain(m, zone, proposal, m.certificate.doubt_spread);
    const CertifiedGain doubted = CertifyGain(m, zone, proposal, 2 * m.certificate.doubt_spread);
    EXPECT_FALSE(sure.in_doubt);  // Doubt is a spread above doubt_spread, not at it.
    if (sure.source == GainSource::kClosedForm) continue;
    EXPECT_TRUE(doubted.in_doubt);
    EXPECT_EQ(doubted.spread, 2 * m.certificate.doubt_spread);
    EXPECT_FALSE(Worse(doubted.at_mu, sure.at_mu)) << "zone " << i;
    if (sure.source == GainSource::kNetwork && doubted.source == GainSource::kRefined) {
      ++refined;
      EXPECT_LE(doubted.at_mu.cost, sure.at_mu.cost);
      EXPECT_GT(doubted.evaluations, sure.evaluations);
    }
    // Where the proposal itself fails, both end in the same later steps.
    if (sure.source != GainSource::kNetwork) {
      EXPECT_EQ(doubted.mu, sure.mu) << "zone " << i;
    }
  }
  EXPECT_GT(refined, 0);  // The doubt changed some decision.
}

TEST(CertifiedGainPolicy, PassesTheProposersSpreadOnAsDoubt) {
  // A proposer whose decision carries a spread: the certificate sees it.
  class Spreading final : public GainPolicy {
   public:
    GainDecision Assign(const model::PlatoonState& zone) const override {
      GainDecision d = FixedGainPolicy(0.3).Assign(zone);
      d.spread = 0.5;
      return d;
    }
    const char* Name() const override { return "spreading"; }
  };
  const CertifiedGainPolicy policy(std::make_unique<Spreading>(), DefaultModel());
  const CertifiedGain c = policy.Certify(Section4Zone(3));
  EXPECT_EQ(c.spread, 0.5);
  EXPECT_TRUE(c.in_doubt);
  EXPECT_EQ(policy.Assign(Section4Zone(3)).spread, 0.5);
}

TEST(CertifiedGainPolicy, AssignsTheCertifiedGainToEveryZoneVehicle) {
  const CertificateModel m = DefaultModel();
  const CertifiedGainPolicy policy(std::make_unique<FixedGainPolicy>(2.0), m);
  const model::PlatoonState zone = Section4Zone(5);
  const CertifiedGain c = policy.Certify(zone);
  EXPECT_EQ(c.proposed_mu, 2.0);
  const GainDecision d = policy.Assign(zone);
  ASSERT_EQ(d.mu.size(), zone.position_m.size());
  for (Eigen::Index k = 0; k < d.mu.size(); ++k) EXPECT_EQ(d.mu(k), c.mu);
  EXPECT_EQ(d.source, c.source);
  EXPECT_EQ(d.status == GainStatus::kAssigned, c.status == CertificateStatus::kCertified);
  EXPECT_GT(d.compute_time_s, 0.0);
  EXPECT_STREQ(policy.Name(), "learned");
}

TEST(CertifiedGainPolicy, AnEmptyZoneIsInvalidInputAndANullProposerIsRefused) {
  const CertifiedGainPolicy policy(std::make_unique<FixedGainPolicy>(0.5), DefaultModel());
  const GainDecision d = policy.Assign(model::PlatoonState{});
  EXPECT_EQ(d.status, GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
  EXPECT_EQ(d.source, GainSource::kNone);
  EXPECT_THROW(CertifiedGainPolicy(nullptr, DefaultModel()), std::invalid_argument);
}

TEST(CertifyGain, WithTheCutLoopRuleTakesTheFullSearchsAnswerWhereNoMuMeetsTheBounds) {
  // Close, slow followers: no mu meets the bounds; the cut loop's minimiser is the answer for
  // whatever the network proposed, as the optimal policy would give it.
  CertificateModel m = DefaultModel();
  m.options.infeasible_rule = model::InfeasibleRule::kCutLoop;
  int checked = 0;
  for (std::uint64_t i = 0; i < 12; ++i) {
    const model::PlatoonState zone = model::SampleBox({7, 8.0, 14.0, 5.0, 25.0}, 79, i);
    const model::MuSearchResult full =
        model::OptimizeMu(m.controller, m.horizon, m.bounds, m.options, zone);
    if (!full.cut_loop) continue;
    ++checked;
    for (const double proposed : {0.05, 0.5, 1.7, kNaN}) {
      const CertifiedGain c = CertifyGain(m, zone, proposed);
      EXPECT_EQ(c.status, CertificateStatus::kLeastViolation) << "zone " << i;
      EXPECT_EQ(c.source, GainSource::kOptimiser) << "zone " << i;
      EXPECT_EQ(c.mu, full.best.mu) << "zone " << i << " proposed " << proposed;
      EXPECT_NE(c.message.find("cut"), std::string::npos);
    }
  }
  EXPECT_GE(checked, 3);
}


// The merged vehicle's comfort bound, certified against as the bounds are: where the certified
// gain meets it, the merged vehicle stays within it on the dt grid; where no gain does, the
// plain certificate decides, as Assign would.
TEST(CertifiedGainPolicy, HoldsTheMergedVehicleToItsComfortBoundOrDecidesWithoutIt) {
  constexpr double kComfort_mps2 = 0.6;
  const CertificateModel m = DefaultModel();
  const CertifiedGainPolicy plain(std::make_unique<FixedGainPolicy>(0.5), m);
  const CertifiedGainPolicy held(std::make_unique<FixedGainPolicy>(0.5), m, kComfort_mps2);
  int met = 0;
  int moved = 0;
  for (std::uint64_t i = 0; i < 10; ++i) {
    const model::PlatoonState zone = model::SampleBox({5, 25.0, 45.0, 24.0, 34.0}, 1225, i);
    const int merged = static_cast<int>(i % 5);
    EXPECT_EQ(plain.AssignAfterMerge(zone, merged).comfort, ComfortOutcome::kOff);
    const GainDecision d = held.AssignAfterMerge(zone, merged);
    ASSERT_NE(d.status, GainStatus::kInvalidInput) << d.message;
    if (d.comfort == ComfortOutcome::kRelaxed) {
      EXPECT_EQ(d.mu, plain.Assign(zone).mu) << "zone " << i;
      continue;
    }
    ASSERT_EQ(d.comfort, ComfortOutcome::kMet) << "zone " << i;
    ++met;
    const model::RunResult run =
        model::SimulateClosedLoop(m.controller, m.horizon, zone, d.mu, /*record_trajectory=*/true);
    ASSERT_TRUE(run.Completed());
    EXPECT_LE(run.trajectory.accel_mps2.col(merged).cwiseAbs().maxCoeff(), kComfort_mps2)
        << "zone " << i;
    if (d.mu != plain.Assign(zone).mu) ++moved;
  }
  EXPECT_GT(met, 0);
  EXPECT_GT(moved, 0) << "the comfort bound never changed a decision";
}

}  // namespace
}  // namespace mergemu::coordinator
