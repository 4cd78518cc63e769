// Time per decision of the certified learned gain (coordinator::CertifiedGainPolicy over the
// shipped network, the daemon's code): each iteration certifies the next fresh zone of the
// distribution, one zone each, so a run covers the zones once. Counters: the median, 99th
// percentile and worst wall time per decision (us), the count of each decision kind and of the
// zones where no gain meets the bounds at t = 0 (`start_infeasible`). The
// zones are those of the test `CertifiedDistribution` labelled reference (seeds 201 and 202):
//
//   ./build/tests/bench/bench_certificate
//
// Figures are a measurement of the machine under its load, never a pass/fail check.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mergemu/config/net_json.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/net/distribution.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/runtime/network_policy.hpp"

namespace mergemu::runtime {
namespace {

constexpr int kZones = 10000;

const net::MuEnsemble& Shipped() {
  static const net::MuEnsemble network =
      config::LoadNetworkSet(std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json")
          .Ensemble();
  return network;
}

// Arg 0: section4 (seed 201); 1: post_merge (seed 202).
void BM_CertifiedDecision(benchmark::State& state) {
  const bool post_merge = state.range(0) == 1;
  const net::ZoneDistribution d =
      config::LoadDistribution(std::string(MERGEMU_SOURCE_DIR) + "/config/distributions.json",
                               post_merge ? "post_merge" : "section4");
  const std::uint64_t seed = post_merge ? 202 : 201;
  const coordinator::CertifiedGainPolicy policy(std::make_unique<NetworkGainPolicy>(Shipped()),
                                                coordinator::CertificateModel{});
  std::vector<double> micros;
  micros.reserve(kZones);
  std::map<std::string, int> kinds;
  std::uint64_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const model::PlatoonState zone = net::Sample(d, seed, i++ % kZones);
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    const coordinator::CertifiedGain c = policy.Certify(zone);
    micros.push_back(
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count());
    benchmark::DoNotOptimize(c.mu);
    ++kinds[coordinator::ToString(c.source)];
    if (c.start_infeasible) ++kinds["start_infeasible"];
  }
  std::sort(micros.begin(), micros.end());
  const auto at = [&](double q) {
    return micros[std::min(micros.size() - 1, static_cast<std::size_t>(q * micros.size()))];
  };
  state.counters["median_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = micros.back();
  for (const auto& [kind, count] : kinds) {
    state.counters[kind] = static_cast<double>(count);
  }
}
BENCHMARK(BM_CertifiedDecision)->Arg(0)->Arg(1)->Iterations(kZones)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mergemu::runtime

BENCHMARK_MAIN();
