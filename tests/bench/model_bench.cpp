// Timing of the model's hot paths (n = 7, defaults): one J evaluation and one full optimisation,
// on initial conditions from the seed's Section 4 box and the post-merge distribution, with the
// reference integrator (rk4_fixed) and the default one (dopri5) side by side in one run.
#include <benchmark/benchmark.h>

#include "mergemu/model/controller.hpp"
#include "mergemu/model/force_terms.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/net/distribution.hpp"

namespace mergemu::model {
namespace {

HorizonOptions With(IntegratorKind kind) {
  HorizonOptions h;
  h.integrator = kind;
  return h;
}

PlatoonState Zone(int distribution, std::uint64_t i) {
  return distribution == 0 ? SampleBox({}, 1, i) : net::SampleMerge({}, 2, i);
}

// Arguments: integrator (0 rk4_fixed, 1 dopri5), distribution (0 section4, 1 post_merge).
void BM_EvaluateCost(benchmark::State& state) {
  const HorizonOptions h = With(static_cast<IntegratorKind>(state.range(0)));
  std::vector<PlatoonState> zones;
  for (std::uint64_t i = 0; i < 64; ++i) zones.push_back(Zone(static_cast<int>(state.range(1)), i));
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(EvaluateCost({}, h, {}, zones[i++ % zones.size()], 0.5));
  }
}
BENCHMARK(BM_EvaluateCost)
    ->ArgNames({"dopri5", "post_merge"})
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

void BM_PlatoonAccelerations(benchmark::State& state) {
  const PlatoonState s = SampleBox({}, 1, 0);
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(7, 0.5);
  Eigen::VectorXd a(7);
  for (auto _ : state) {
    PlatoonAccelerations({}, s.position_m, s.speed_mps, mu, a);
    benchmark::DoNotOptimize(a.data());
  }
}
BENCHMARK(BM_PlatoonAccelerations)->Unit(benchmark::kNanosecond);

// The integrators' force terms: the same values, constants folded, no branches.
void BM_ForceTerms(benchmark::State& state) {
  const PlatoonState s = SampleBox({}, 1, 0);
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(7, 0.5);
  const ForceTerms terms{ControllerParams{}};
  Eigen::VectorXd a(7);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        terms.Accelerations(7, s.position_m.data(), s.speed_mps.data(), mu.data(), a.data()));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ForceTerms)->Unit(benchmark::kNanosecond);

// With rk4_fixed the search as it was (Brent to 24 bits), the reference the defaults are held to.
void BM_OptimizeMu(benchmark::State& state) {
  const auto kind = static_cast<IntegratorKind>(state.range(0));
  const HorizonOptions h = With(kind);
  OptimizerOptions o;
  if (kind == IntegratorKind::kRk4Fixed) o.brent_bits = 24;
  std::vector<PlatoonState> zones;
  for (std::uint64_t i = 0; i < 64; ++i) zones.push_back(Zone(static_cast<int>(state.range(1)), i));
  std::size_t i = 0;
  long evaluations = 0;
  for (auto _ : state) {
    const MuSearchResult r = OptimizeMu({}, h, {}, o, zones[i++ % zones.size()]);
    evaluations += r.evaluations;
    benchmark::DoNotOptimize(r.best.mu);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_OptimizeMu)
    ->ArgNames({"dopri5", "post_merge"})
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

// Where no mu meets the bounds: crowded zones of close, slow followers (s in (8, 14) m, v in
// (5, 25) m/s) whose printed law breaks the bounds at every gain but whose cut loop stays in
// Omega at some gain. Argument: infeasible_rule (0 least_violation, 1 cut_loop).
void BM_OptimizeMuInfeasible(benchmark::State& state) {
  OptimizerOptions o;
  OptimizerOptions cut = o;
  cut.infeasible_rule = InfeasibleRule::kCutLoop;
  std::vector<PlatoonState> zones;
  for (std::uint64_t i = 0; zones.size() < 16 && i < 400; ++i) {
    const PlatoonState s = SampleBox({7, 8.0, 14.0, 5.0, 25.0}, 3, i);
    if (OptimizeMu({}, {}, {}, cut, s).cut_loop) zones.push_back(s);
  }
  if (state.range(0) == 1) o = cut;
  std::size_t i = 0;
  long evaluations = 0;
  for (auto _ : state) {
    const MuSearchResult r = OptimizeMu({}, {}, {}, o, zones[i++ % zones.size()]);
    evaluations += r.evaluations;
    benchmark::DoNotOptimize(r.best.mu);
  }
  state.counters["evaluations"] =
      benchmark::Counter(static_cast<double>(evaluations), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_OptimizeMuInfeasible)->ArgName("cut_loop")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mergemu::model

BENCHMARK_MAIN();
