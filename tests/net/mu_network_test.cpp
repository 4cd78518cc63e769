#include "mergemu/net/mu_network.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <stdexcept>

#include <gtest/gtest.h>

#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/net/training.hpp"

// Counts heap allocations of this test binary, to show that inference does none.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace mergemu::net {
namespace {

constexpr double kTolerance = 1e-12;

MuNetworkWeights RandomWeights(std::uint64_t seed, const Architecture& a = {}) {
  MuNetworkWeights w = ShapedWeights(a);
  InitialiseWeights(w, seed);
  model::SplitMix64 rng(seed + 17);
  for (int i = 0; i < kInputs; ++i) {
    w.normalisation.input_mean(i) = rng.Uniform(-5.0, 5.0);
    w.normalisation.input_scale(i) = rng.Uniform(0.5, 4.0);
  }
  for (auto* stack : {&w.speed_branch, &w.position_branch, &w.merge}) {
    for (DenseLayer& l : *stack) {
      for (Eigen::Index i = 0; i < l.bias.size(); ++i) l.bias(i) = rng.Uniform(-0.3, 0.3);
    }
  }
  return w;
}

// The forward pass written out with loops, independent of the Eigen expressions under test.
double ReferenceOutput(const MuNetworkWeights& w, const InputVector& u) {
  auto layer = [](const DenseLayer& l, const std::vector<double>& in, bool relu) {
    std::vector<double> out(static_cast<std::size_t>(l.weight.rows()));
    for (Eigen::Index r = 0; r < l.weight.rows(); ++r) {
      double s = l.bias(r);
      for (Eigen::Index c = 0; c < l.weight.cols(); ++c) s += l.weight(r, c) * in[c];
      out[r] = relu ? std::max(0.0, s) : s;
    }
    return out;
  };
  std::vector<double> speeds, positions;
  for (int i = 0; i < kZoneVehicles; ++i) {
    speeds.push_back((u(i) - w.normalisation.input_mean(i)) / w.normalisation.input_scale(i));
    const int j = kZoneVehicles + i;
    positions.push_back((u(j) - w.normalisation.input_mean(j)) / w.normalisation.input_scale(j));
  }
  for (const DenseLayer& l : w.speed_branch) speeds = layer(l, speeds, true);
  for (const DenseLayer& l : w.position_branch) positions = layer(l, positions, true);
  std::vector<double> merged = speeds;
  merged.insert(merged.end(), positions.begin(), positions.end());
  for (std::size_t l = 0; l < w.merge.size(); ++l) {
    merged = layer(w.merge[l], merged, l + 1 < w.merge.size());
  }
  return merged[0];
}

model::PlatoonState Platoon(int n, std::uint64_t seed) {
  model::BoxDistribution box;
  box.vehicles = n;
  return model::SampleBox(box, seed, 0);
}

TEST(Architecture, RejectsWrongLayerCountsAndWidths) {
  std::string message;
  Architecture a;
  a.branch_widths = {16};
  ASSERT_TRUE(a.Validate().has_value());
  message = a.Validate()->Message();
  EXPECT_NE(message.find("branch_widths"), std::string::npos);
  a = Architecture{};
  a.merge_widths = {};
  ASSERT_TRUE(a.Validate().has_value());
  message = a.Validate()->Message();
  EXPECT_NE(message.find("merge_widths"), std::string::npos);
  a = Architecture{};
  a.merge_widths = {kMaxWidth + 1};
  ASSERT_TRUE(a.Validate().has_value());
  message = a.Validate()->Message();
  EXPECT_NE(message.find("merge_widths[0]"), std::string::npos);
}

TEST(MuNetworkWeights, NamesTheLayerWithAWrongShape) {
  MuNetworkWeights w = RandomWeights(1);
  w.merge[1].weight.resize(16, 31);
  std::string message;
  ASSERT_TRUE(w.Validate().has_value());
  message = w.Validate()->Message();
  EXPECT_NE(message.find("merge[1].weight = 16x31: expected 16x32"), std::string::npos) << message;
  EXPECT_THROW(MuNetwork{w}, std::invalid_argument);
}

TEST(MuNetworkWeights, RejectsNonFiniteValuesAndBadNormalisation) {
  MuNetworkWeights w = RandomWeights(2);
  w.speed_branch[0].weight(0, 0) = std::nan("");
  std::string message;
  ASSERT_TRUE(w.Validate().has_value());
  message = w.Validate()->Message();
  EXPECT_NE(message.find("speed_branch[0].weight"), std::string::npos);
  w = RandomWeights(2);
  w.normalisation.input_scale(3) = 0.0;
  ASSERT_TRUE(w.Validate().has_value());
  message = w.Validate()->Message();
  EXPECT_NE(message.find("input_scale[3]"), std::string::npos);
  w = RandomWeights(2);
  w.normalisation.mu_max = w.normalisation.mu_min;
  ASSERT_TRUE(w.Validate().has_value());
  message = w.Validate()->Message();
  EXPECT_NE(message.find("mu_max"), std::string::npos);
}

TEST(MuNetwork, MatchesAnIndependentForwardPass) {
  const MuNetworkWeights w = RandomWeights(3);
  const MuNetwork net(w);
  model::SplitMix64 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    InputVector u;
    for (int i = 0; i < kInputs; ++i) u(i) = rng.Uniform(-50.0, 50.0);
    EXPECT_NEAR(net.PredictNormalised(u), ReferenceOutput(w, u), kTolerance);
  }
}

TEST(MuNetwork, DenormalisesAndClampsIntoTheGainRange) {
  MuNetworkWeights w = RandomWeights(4);
  const model::PlatoonState zone = Platoon(7, 4);
  const MuNetwork net(w);
  const double y = net.PredictNormalised(ZoneInput(zone, w.zone_rule));
  const double range = w.normalisation.mu_max - w.normalisation.mu_min;
  const double expected = std::clamp(w.normalisation.mu_min + y * range, w.normalisation.mu_min,
                                     w.normalisation.mu_max);
  EXPECT_NEAR(net.PredictMu(zone), expected, kTolerance);

  w.merge.back().bias(0) += 1e3;  // Output far above 1.
  EXPECT_EQ(MuNetwork(w).PredictMu(zone), w.normalisation.mu_max);
  w.merge.back().bias(0) -= 2e3;  // Far below 0.
  EXPECT_EQ(MuNetwork(w).PredictMu(zone), w.normalisation.mu_min);
}

TEST(MuNetwork, SeesOnlyPositionsRelativeToTheLeader) {
  const MuNetwork net(RandomWeights(6));
  model::PlatoonState zone = Platoon(7, 6);
  const double before = net.PredictMu(zone);
  zone.position_m.array() += 1234.5;
  EXPECT_NEAR(net.PredictMu(zone), before, 1e-9);
}

TEST(MuNetwork, PredictsWithoutAllocating) {
  Architecture logs;  // The shipped encodings take the same allocation-free path.
  logs.position_input = PositionInput::kLogSpacing;
  logs.gain_target = GainTarget::kLog;
  logs.branch_widths = {64, 64};  // The shipped network's widths.
  logs.merge_widths = {64, 32};
  const MuNetwork seed(RandomWeights(7)), shipped(RandomWeights(8, logs));
  const model::PlatoonState zones[] = {Platoon(7, 7), Platoon(4, 8), Platoon(11, 9)};
  double sink = 0.0;
  const long before = g_allocations.load();
  for (const model::PlatoonState& z : zones) sink += seed.PredictMu(z) + shipped.PredictMu(z);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(MuEnsemble, PredictsWithoutAllocating) {
  Architecture logs;
  logs.position_input = PositionInput::kLogSpacing;
  logs.gain_target = GainTarget::kLog;
  const MuEnsemble ensemble({RandomWeights(9, logs), RandomWeights(10, logs)});
  const model::PlatoonState zones[] = {Platoon(7, 7), Platoon(4, 8), Platoon(11, 9)};
  double sink = 0.0;
  const long before = g_allocations.load();
  for (const model::PlatoonState& z : zones) {
    const EnsemblePrediction p = ensemble.Predict(z);
    sink += p.mu + p.spread;
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(Architecture, RejectsANegativeOrNonFiniteSpacingOffset) {
  Architecture a;
  a.spacing_offset_m = -1.0;
  ASSERT_TRUE(a.Validate().has_value());
  EXPECT_EQ(a.Validate()->field, "spacing_offset_m");
  a.spacing_offset_m = std::nan("");
  EXPECT_TRUE(a.Validate().has_value());
}

// relative is the seed's input unchanged; log_spacing is ln(s_i - L) per follower, floored.
TEST(EncodeInput, LogSpacingIsTheLogOfEachGapAboveTheOffset) {
  InputVector raw;
  raw << 30, 31, 29, 28, 30, 33, 27,  // Speeds, unchanged by either encoding.
      0, -20, -30, -35.0005, -60, -120, -180;
  Architecture a;
  EXPECT_EQ(EncodeInput(raw, a), raw);
  a.position_input = PositionInput::kLogSpacing;
  a.spacing_offset_m = 5.0;
  const InputVector u = EncodeInput(raw, a);
  EXPECT_EQ(u.head<kZoneVehicles>(), raw.head<kZoneVehicles>());
  EXPECT_EQ(u(kZoneVehicles), 0.0);
  EXPECT_NEAR(u(kZoneVehicles + 1), std::log(15.0), kTolerance);
  EXPECT_NEAR(u(kZoneVehicles + 2), std::log(5.0), kTolerance);
  EXPECT_NEAR(u(kZoneVehicles + 3), std::log(kMinLogGapM), kTolerance);  // 5.0005 - 5 < floor.
  EXPECT_NEAR(u(kZoneVehicles + 6), std::log(55.0), kTolerance);
}

// Both scales map [mu_min, mu_max] onto [0, 1] and decode what they encode; log is uniform in
// ln mu (its midpoint is the geometric mean).
TEST(EncodeGain, BothScalesMapTheRangeOntoTheUnitIntervalAndInvert) {
  const Normalisation n;  // [0.05, 2].
  for (GainTarget t : {GainTarget::kLinear, GainTarget::kLog}) {
    EXPECT_NEAR(EncodeGain(n.mu_min, n, t), 0.0, kTolerance);
    EXPECT_NEAR(EncodeGain(n.mu_max, n, t), 1.0, kTolerance);
    for (double mu : {0.05, 0.1, 0.5, 1.3, 2.0}) {
      EXPECT_NEAR(DecodeGain(EncodeGain(mu, n, t), n, t), mu, kTolerance);
    }
  }
  EXPECT_NEAR(DecodeGain(0.5, n, GainTarget::kLog), std::sqrt(0.05 * 2.0), kTolerance);
  EXPECT_NEAR(DecodeGain(0.5, n, GainTarget::kLinear), 1.025, kTolerance);
}

// PredictMu is the output decoded on the weights' own scale and clamped into the range.
TEST(MuNetwork, DecodesOnItsGainScale) {
  Architecture a;
  a.position_input = PositionInput::kLogSpacing;
  a.gain_target = GainTarget::kLog;
  MuNetworkWeights w = RandomWeights(11, a);
  const MuNetwork net(w);
  const model::PlatoonState zone = Platoon(7, 4);
  const double y = net.PredictNormalised(EncodeInput(ZoneInput(zone, w.zone_rule), a));
  EXPECT_NEAR(net.PredictMu(zone),
              std::clamp(DecodeGain(y, w.normalisation, GainTarget::kLog), 0.05, 2.0), kTolerance);
}

TEST(ZoneRule, PadsSmallZonesBehindWithNeutralVehicles) {
  const ZoneRule rule;
  const model::PlatoonState zone = Platoon(4, 10);
  const model::PlatoonState seen = ZoneState(zone, rule);
  ASSERT_EQ(seen.position_m.size(), kZoneVehicles);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(seen.speed_mps(i), zone.speed_mps(i), kTolerance);
    EXPECT_NEAR(seen.position_m(i), zone.position_m(i) - zone.position_m(0), kTolerance);
  }
  for (int i = 4; i < kZoneVehicles; ++i) {
    EXPECT_EQ(seen.speed_mps(i), rule.padding_speed_mps);
    EXPECT_NEAR(seen.position_m(i - 1) - seen.position_m(i), rule.padding_spacing_m, kTolerance);
  }
}

TEST(ZoneRule, PaddingLeavesTheCostOfEveryGainUnchanged) {
  // The padded followers start at v* beyond lambda: F = 0 for them, so J(mu) is that of the
  // real zone and so is its minimiser.
  constexpr double kRelative = 1e-9;
  const model::ControllerParams p;
  const model::HorizonOptions h;
  const model::AccelBounds b;
  ZoneRule rule;
  rule.padding_speed_mps = p.desired_speed_mps;
  for (int n : {1, 3, 5}) {
    const model::PlatoonState zone = Platoon(n, 20 + static_cast<std::uint64_t>(n));
    const model::PlatoonState padded = ZoneState(zone, rule);
    for (double mu : {0.05, 0.5, 2.0}) {
      const model::CostEvaluation real = model::EvaluateCost(p, h, b, zone, mu);
      const model::CostEvaluation seen = model::EvaluateCost(p, h, b, padded, mu);
      ASSERT_TRUE(real.completed && seen.completed);
      EXPECT_NEAR(seen.cost, real.cost, kRelative * std::max(1.0, real.cost)) << n << " " << mu;
      // The padded vehicles add F = 0, inside the bounds: feasibility is unchanged too.
      EXPECT_NEAR(seen.max_accel_mps2, std::max(real.max_accel_mps2, 0.0), 1e-9);
      EXPECT_NEAR(seen.min_accel_mps2, std::min(real.min_accel_mps2, 0.0), 1e-9);
      EXPECT_EQ(seen.feasible, real.feasible);
    }
  }
}

TEST(ZoneRule, LargeZonesUseTheSevenAroundTheTightestPair) {
  const ZoneRule rule;
  model::PlatoonState zone = Platoon(10, 30);
  // Make the pair (7, 8) the tightest: vehicle 8 sits 6 m behind vehicle 7.
  const double shift = (zone.position_m(7) - 6.0) - zone.position_m(8);
  zone.position_m.tail(2).array() += shift;
  const InputVector u = ZoneInput(zone, rule);
  const int start = 8 - kZoneVehicles / 2;  // Centred: 5..11 overruns the 10 vehicles, so 3..9.
  const int expected_start = std::min(start, 10 - kZoneVehicles);
  for (int i = 0; i < kZoneVehicles; ++i) {
    EXPECT_EQ(u(i), zone.speed_mps(expected_start + i));
    EXPECT_NEAR(u(kZoneVehicles + i),
                zone.position_m(expected_start + i) - zone.position_m(expected_start), kTolerance);
  }
  // An explicit focus on the leader takes the first seven.
  const InputVector first = ZoneInput(zone, rule, 0);
  for (int i = 0; i < kZoneVehicles; ++i) EXPECT_EQ(first(i), zone.speed_mps(i));
}

}  // namespace
}  // namespace mergemu::net
