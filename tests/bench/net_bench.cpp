// Timing of the mu network against the optimiser it replaces (n = 7, defaults): one prediction
// with the shipped weights (net/weights/mu_net.json, all its members), one of its first member
// alone, and one optimisation of the same inputs, drawn from the seed's Section 4 box and the
// post-merge distribution.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "mergemu/config/net_json.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/net/distribution.hpp"
#include "mergemu/net/mu_ensemble.hpp"

namespace mergemu::net {
namespace {

constexpr int kStates = 64;

const MuEnsemble& Shipped() {
  static const MuEnsemble network =
      config::LoadNetworkSet(std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json")
          .Ensemble();
  return network;
}

std::vector<model::PlatoonState> States() {
  std::vector<model::PlatoonState> states;
  for (int i = 0; i < kStates; ++i) {
    const ZoneDistribution d = i % 2 == 0 ? ZoneDistribution{model::BoxDistribution{}}
                                          : ZoneDistribution{MergeDistribution{}};
    states.push_back(Sample(d, 7, static_cast<std::uint64_t>(i)));
  }
  return states;
}

void BM_PredictMu(benchmark::State& state) {
  const MuEnsemble& network = Shipped();
  const std::vector<model::PlatoonState> states = States();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(network.Predict(states[i++ % states.size()]));
  }
  state.counters["members"] = static_cast<double>(network.size());
}
BENCHMARK(BM_PredictMu)->Unit(benchmark::kMicrosecond);

void BM_PredictMuFirstMember(benchmark::State& state) {
  const MuNetwork& network = Shipped().member(0);
  const std::vector<model::PlatoonState> states = States();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(network.PredictMu(states[i++ % states.size()]));
  }
}
BENCHMARK(BM_PredictMuFirstMember)->Unit(benchmark::kMicrosecond);

void BM_OptimizeMuSameInputs(benchmark::State& state) {
  const std::vector<model::PlatoonState> states = States();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(OptimizeMu({}, {}, {}, {}, states[i++ % states.size()]).best.mu);
  }
}
BENCHMARK(BM_OptimizeMuSameInputs)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mergemu::net

BENCHMARK_MAIN();
