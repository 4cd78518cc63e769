#include "mergemu/net/mu_ensemble.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "mergemu/model/sampling.hpp"
#include "mergemu/net/distribution.hpp"
#include "mergemu/net/training.hpp"

namespace mergemu::net {
namespace {

// exp(mean(log)) against the members' own products: a few roundings of a double.
constexpr double kRounding = 1e-12;

MuNetworkWeights Trained(std::uint64_t seed) {
  MuNetworkWeights w = ShapedWeights(Architecture{});
  InitialiseWeights(w, seed);
  return w;
}

// All-zero weights but the output bias: the member's y for every zone.
MuNetworkWeights Constant(double y) {
  MuNetworkWeights w = ShapedWeights(Architecture{});
  w.merge.back().bias(0) = y;
  return w;
}

std::string ErrorOf(std::vector<MuNetworkWeights> members) {
  try {
    const MuEnsemble e(std::move(members));
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

model::PlatoonState Zone(std::uint64_t index) {
  return Sample(ZoneDistribution{MergeDistribution{}}, 5, index);
}

TEST(MuEnsemble, RefusesNoMemberAndTooMany) {
  EXPECT_NE(ErrorOf({}).find("members: 0 networks, expected 1 to 4"), std::string::npos);
  const std::vector<MuNetworkWeights> five(kMaxEnsembleMembers + 1, Constant(0.5));
  EXPECT_NE(ErrorOf(five).find("members: 5 networks"), std::string::npos);
}

TEST(MuEnsemble, RefusesAnInvalidMemberByItsIndex) {
  MuNetworkWeights bad = Constant(0.5);
  bad.merge[0].bias(1) = std::numeric_limits<double>::infinity();
  const std::string e = ErrorOf({Constant(0.5), bad});
  EXPECT_EQ(e.rfind("members[1].", 0), 0u) << e;
}

TEST(MuEnsemble, RefusesMembersOverDifferentGainRanges) {
  MuNetworkWeights other = Constant(0.5);
  other.normalisation.mu_max = 1.5;
  EXPECT_NE(ErrorOf({Constant(0.5), other}).find("members[1].normalisation"), std::string::npos);
}

TEST(MuEnsemble, OneMemberIsTheNetworkItselfWithoutSpread) {
  const MuNetworkWeights w = Trained(3);
  const MuNetwork network(w);
  const MuEnsemble ensemble({w});
  for (std::uint64_t i = 0; i < 20; ++i) {
    const EnsemblePrediction p = ensemble.Predict(Zone(i));
    EXPECT_NEAR(p.mu, network.PredictMu(Zone(i)), kRounding * p.mu);
    EXPECT_EQ(p.spread, 0.0);
  }
}

TEST(MuEnsemble, GivesTheGeometricMeanAndTheLogRatioOfTheExtremes) {
  const std::vector<MuNetworkWeights> members = {Trained(4), Trained(5), Trained(6)};
  const MuEnsemble ensemble(members);
  for (std::uint64_t i = 0; i < 20; ++i) {
    const model::PlatoonState zone = Zone(i);
    double product = 1.0, lowest = 1e9, highest = 0.0;
    for (const MuNetworkWeights& w : members) {
      const double mu = MuNetwork(w).PredictMu(zone);
      product *= mu;
      lowest = std::min(lowest, mu);
      highest = std::max(highest, mu);
    }
    const EnsemblePrediction p = ensemble.Predict(zone);
    EXPECT_NEAR(p.mu, std::cbrt(product), kRounding * p.mu);
    EXPECT_NEAR(p.spread, std::log(highest / lowest), kRounding);
    // The mean lies between its members, so within the gain range.
    EXPECT_GE(p.mu, lowest * (1 - kRounding));
    EXPECT_LE(p.mu, highest * (1 + kRounding));
    EXPECT_GE(p.mu, ensemble.mu_min());
    EXPECT_LE(p.mu, ensemble.mu_max());
  }
}

TEST(MuEnsemble, MembersAtTheRangesEndsSpreadByItsWholeLogWidth) {
  const MuEnsemble ensemble({Constant(-1.0), Constant(2.0)});  // Clamped to mu_min, mu_max.
  const EnsemblePrediction p = ensemble.Predict(Zone(0));
  EXPECT_NEAR(p.spread, std::log(ensemble.mu_max() / ensemble.mu_min()), kRounding);
  EXPECT_NEAR(p.mu, std::sqrt(ensemble.mu_min() * ensemble.mu_max()), kRounding);
}

}  // namespace
}  // namespace mergemu::net
