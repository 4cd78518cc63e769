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
  const net::MuNetwork network(net::ShapedWeights(net::Architecture{}));
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(model::PlatoonState{});
  EXPECT_EQ(d.status, coordinator::GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
}

TEST(NetworkGainPolicy, OutputThatIsNotANumberLeavesTheZonesGainsAndSaysWhy) {
  const net::MuNetwork network(OverflowingWeights());
  ASSERT_TRUE(std::isnan(network.PredictMu(Zone())));  // The weights do what they are for.
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(Zone());
  EXPECT_EQ(d.status, coordinator::GainStatus::kInvalidInput);
  EXPECT_EQ(d.mu.size(), 0);
  EXPECT_NE(d.message.find("not a number"), std::string::npos) << d.message;
}

TEST(NetworkGainPolicy, AssignsThePredictionToEveryZoneVehicle) {
  const net::MuNetwork network(net::ShapedWeights(net::Architecture{}));
  const NetworkGainPolicy policy(network);
  const coordinator::GainDecision d = policy.Assign(Zone());
  ASSERT_EQ(d.status, coordinator::GainStatus::kAssigned);
  ASSERT_EQ(d.mu.size(), 3);
  const double mu = network.PredictMu(Zone());
  for (Eigen::Index i = 0; i < d.mu.size(); ++i) EXPECT_EQ(d.mu(i), mu);
  EXPECT_GE(mu, network.weights().normalisation.mu_min);
  EXPECT_LE(mu, network.weights().normalisation.mu_max);
}

}  // namespace
}  // namespace mergemu::runtime
