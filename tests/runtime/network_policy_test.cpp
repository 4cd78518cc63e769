#include "mergemu/runtime/network_policy.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace mergemu::runtime {
namespace {

model::PlatoonState Zone() {
  model::PlatoonState zone;
  zone.position_m = Eigen::VectorXd::LinSpaced(3, 0.0, -100.0);
  zone.speed_mps = Eigen::VectorXd::Constant(3, 30.0);
  return zone;
}

// Finite weights that overflow: the first merge layer's bias passes ReLU at 1e308, the second
// multiplies it to +inf, and the output layer takes inf - inf.
net::MuNetworkWeights OverflowingWeights() {
  net::MuNetworkWeights w = net::ShapedWeights(net::Architecture{});
  constexpr double kHuge = 1e308;
  w.merge[0].bias.setConstant(kHuge);
  w.merge[1].weight.setConstant(kHuge);
  w.merge[2].weight.setZero();
  w.merge[2].weight(0, 0) = 1.0;
  w.merge[2].weight(0, 1) = -1.0;
  return w;
}

TEST(NetworkGainPolicy, EmptyZoneIsInvalidInput) {
  const net::MuEnsemble network({net::ShapedWeights(net::Architecture{})});
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(model::PlatoonState{});
  EXPECT_EQ(d.status, coordinator::GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
}

TEST(NetworkGainPolicy, OutputThatIsNotANumberLeavesTheZonesGainsAndSaysWhy) {
  const net::MuEnsemble network({OverflowingWeights()});
  ASSERT_TRUE(std::isnan(network.PredictMu(Zone())));  // The weights do what they are for.
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(Zone());
  EXPECT_EQ(d.status, coordinator::GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
  EXPECT_NE(d.message.find("not a number"), std::string::npos) << d.message;
}

TEST(NetworkGainPolicy, AnEnsembleMemberThatIsNotANumberLeavesTheZonesGains) {
  const net::MuEnsemble ensemble({net::ShapedWeights(net::Architecture{}), OverflowingWeights()});
  const net::EnsemblePrediction p = ensemble.Predict(Zone());
  EXPECT_TRUE(std::isnan(p.mu));  // One member's NaN is the ensemble's, spread included.
  EXPECT_TRUE(std::isnan(p.spread));
  const coordinator::GainDecision d = NetworkGainPolicy(ensemble).Assign(Zone());
  EXPECT_EQ(d.status, coordinator::GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
}

TEST(NetworkGainPolicy, AssignsThePredictionToEveryZoneVehicle) {
  const net::MuEnsemble network({net::ShapedWeights(net::Architecture{})});
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(Zone());
  ASSERT_EQ(d.status, coordinator::GainStatus::kAssigned);
  ASSERT_EQ(d.mu.size(), 3);
  const double mu = network.PredictMu(Zone());
  for (Eigen::Index i = 0; i < d.mu.size(); ++i) EXPECT_EQ(d.mu(i), mu);
  EXPECT_GE(mu, network.mu_min());
  EXPECT_LE(mu, network.mu_max());
  EXPECT_EQ(d.spread, 0.0);  // One network has no spread.
}

TEST(NetworkGainPolicy, AnEnsemblesDecisionCarriesItsSpread) {
  net::MuNetworkWeights low = net::ShapedWeights(net::Architecture{});
  net::MuNetworkWeights high = low;
  low.merge.back().bias(0) = 0.25;  // All-zero weights: the output is the last bias.
  high.merge.back().bias(0) = 0.75;
  const net::MuEnsemble network({low, high});
  const coordinator::GainDecision d = NetworkGainPolicy(network).Assign(Zone());
  ASSERT_EQ(d.status, coordinator::GainStatus::kAssigned);
  const double mu_low = net::MuEnsemble({low}).PredictMu(Zone());
  const double mu_high = net::MuEnsemble({high}).PredictMu(Zone());
  constexpr double kRounding = 1e-12;
  EXPECT_NEAR(d.spread, std::log(mu_high / mu_low), kRounding);
  EXPECT_NEAR(d.mu(0), std::sqrt(mu_low * mu_high), kRounding);
}

}  // namespace
}  // namespace mergemu::runtime
