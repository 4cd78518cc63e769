// The certified learned gain (coordinator::CertifiedGainPolicy over the shipped network) on fresh
// zones of both distributions of config/distributions.json: never worse than the fixed baseline
// mu_0 = 0.5, and outside the acceleration bounds only where a search three times finer than the
// optimiser's finds no mu in [mu_min, mu_max] meeting them. MERGEMU_CERTIFIED_ZONES zones per
// distribution: a few hundred in the unit build, 10,000 in the one labelled `reference`.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/config/net_json.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/net/distribution.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/runtime/network_policy.hpp"

namespace mergemu::runtime {
namespace {

// The oracle of "some mu meets the bounds": the full search on a grid this many times finer.
constexpr int kOracleGridFactor = 3;

struct Tally {
  std::map<std::string, int> by_source;
  std::vector<double> micros;
  int infeasible{0};
};

void Report(const std::string& name, Tally& t) {
  std::sort(t.micros.begin(), t.micros.end());
  std::cout << name << ": " << t.micros.size() << " zones,";
  for (const auto& [source, count] : t.by_source) std::cout << ' ' << source << ' ' << count;
  std::cout << ", least violation " << t.infeasible << "; per decision median "
            << t.micros[t.micros.size() / 2] << " us, worst " << t.micros.back()
            << " us (a measurement, not checked)\n";
}

class CertifiedDistribution : public ::testing::Test {
 protected:
  void SetUp() override {
    const config::NetworkSet set =
        config::LoadNetworkSet(std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json");
    config::CheckTrainedFor(set, model_.controller, model_.horizon, model_.bounds,
                            model_.options);
    network_ = std::make_unique<net::MuEnsemble>(set.Ensemble());
    policy_ = std::make_unique<coordinator::CertifiedGainPolicy>(
        std::make_unique<NetworkGainPolicy>(*network_), model_);
  }

  // Checks every zone of `name` drawn from `seed`, tallying them for the report (void: the
  // assertions return on a failure).
  void Check(const std::string& name, std::uint64_t seed, Tally& t) {
    const net::ZoneDistribution d = config::LoadDistribution(
        std::string(MERGEMU_SOURCE_DIR) + "/config/distributions.json", name);
    model::OptimizerOptions fine = model_.options;
    fine.grid_points = kOracleGridFactor * model_.options.grid_points;
    for (std::uint64_t i = 0; i < MERGEMU_CERTIFIED_ZONES; ++i) {
      const model::PlatoonState zone = net::Sample(d, seed, i);
      const auto start = std::chrono::steady_clock::now();
      const coordinator::CertifiedGain c = policy_->Certify(zone);
      t.micros.push_back(
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
              .count());
      ASSERT_NE(c.status, coordinator::CertificateStatus::kInvalidInput) << name << ' ' << i;
      ++t.by_source[coordinator::ToString(c.source)];
      const model::CostEvaluation& base = c.at_baseline;
      if (base.feasible) {
        ASSERT_TRUE(c.at_mu.feasible) << name << ' ' << i;
        ASSERT_LE(c.at_mu.cost, base.cost) << name << ' ' << i;
      } else if (!c.at_mu.feasible) {
        ASSERT_LE(c.at_mu.violation_mps2, base.violation_mps2) << name << ' ' << i;
      }
      if (c.at_mu.feasible) continue;
      ++t.infeasible;
      const model::MuSearchResult oracle =
          model::OptimizeMu(model_.controller, model_.horizon, model_.bounds, fine, zone);
      ASSERT_EQ(oracle.status, model::MuStatus::kInfeasible)
          << name << ' ' << i << ": mu = " << oracle.best.mu << " meets the bounds";
    }
  }

  coordinator::CertificateModel model_;
  std::unique_ptr<net::MuEnsemble> network_;
  std::unique_ptr<coordinator::CertifiedGainPolicy> policy_;
};

TEST_F(CertifiedDistribution, Section4NeverWorseThanTheBaselineAndFeasibleWhereAnyMuIs) {
  Tally t;
  Check("section4", 201, t);
  if (HasFatalFailure()) return;
  Report("section4 seed 201", t);
  // The seed's box holds zones of every kind: the set exercises each path.
  EXPECT_GT(t.by_source["network"], 0);
  EXPECT_GT(t.by_source["optimiser"], 0);
  EXPECT_GT(t.infeasible, 0);
}

TEST_F(CertifiedDistribution, PostMergeNeverWorseThanTheBaselineAndFeasibleWhereAnyMuIs) {
  Tally t;
  Check("post_merge", 202, t);
  if (HasFatalFailure()) return;
  Report("post_merge seed 202", t);
  EXPECT_GT(t.by_source["network"], 0);
}

}  // namespace
}  // namespace mergemu::runtime
