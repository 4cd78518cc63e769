// Costs of the coordinator's per-merge work: planning one ramp vehicle (free, behind a lateral
// hole, behind a preceding ramp vehicle with the rear-end constraint binding), predicting the
// main road's arrivals, and the two built-in gain policies on a seven-vehicle zone.
#include <benchmark/benchmark.h>

#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/coordinator/planner.hpp"

namespace mergemu::coordinator {
namespace {

MergeRequest Request() {
  MergeRequest r;
  r.position_m = -150.0;
  r.speed_mps = 25.0;
  r.terminal_speed_mps = 28.0;
  return r;
}

void BM_PlanMergeFree(benchmark::State& state) {
  const PlannerParams p;
  const MergeRequest r = Request();
  for (auto _ : state) benchmark::DoNotOptimize(PlanMerge(p, r));
}
BENCHMARK(BM_PlanMergeFree);

void BM_PlanMergeLateralHoles(benchmark::State& state) {
  // Six main-road crossings, one of them covering the free optimum.
  const PlannerParams p;
  MergeRequest r = Request();
  r.main_arrival_times_s = {-3.0, 0.5, 4.0, 10.0, 14.0, 19.0};
  for (auto _ : state) benchmark::DoNotOptimize(PlanMerge(p, r));
}
BENCHMARK(BM_PlanMergeLateralHoles);

void BM_PlanMergeRearEndBinding(benchmark::State& state) {
  // The scene of the planner test where the rear-end gap decides t_f: scan plus bisection.
  PlannerParams p;
  p.min_time_gap_s = 0.5;
  MergeRequest lead;
  lead.position_m = -80.0;
  lead.speed_mps = 15.0;
  lead.terminal_speed_mps = 15.0;
  MergeRequest r;
  r.position_m = -160.0;
  r.speed_mps = 25.0;
  r.terminal_speed_mps = 25.0;
  r.ramp_plans = {PlanMerge(p, lead).trajectory};
  int evaluations = 0;
  for (auto _ : state) {
    const MergePlan plan = PlanMerge(p, r);
    evaluations = plan.evaluations;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["evaluations"] = evaluations;
}
BENCHMARK(BM_PlanMergeRearEndBinding);

model::PlatoonState Road(int n, double spacing_m) {
  model::PlatoonState s;
  s.position_m.resize(n);
  s.speed_mps.resize(n);
  for (int i = 0; i < n; ++i) {
    s.position_m(i) = 100.0 - spacing_m * i;
    s.speed_mps(i) = 27.0 + (i % 3);
  }
  return s;
}

void BM_PredictArrivals(benchmark::State& state) {
  // n vehicles 50 m apart, 60 s ahead on the default 0.1 s grid (stopping once all arrived).
  const int n = static_cast<int>(state.range(0));
  const model::ControllerParams c;
  const CoordinatorParams params;
  const model::PlatoonState road = Road(n, 50.0);
  const Eigen::VectorXd mu = Eigen::VectorXd::Constant(n, 0.5);
  for (auto _ : state) {
    benchmark::DoNotOptimize(PredictArrivals(c, params.prediction, road, mu, 0.0));
  }
}
BENCHMARK(BM_PredictArrivals)->Arg(7)->Arg(20)->Unit(benchmark::kMicrosecond);

void BM_FixedGainPolicy(benchmark::State& state) {
  const FixedGainPolicy policy;
  const model::PlatoonState zone = Road(7, 40.0);
  for (auto _ : state) benchmark::DoNotOptimize(policy.Assign(zone));
}
BENCHMARK(BM_FixedGainPolicy);

void BM_OptimizerGainPolicy(benchmark::State& state) {
  const OptimizerGainPolicy policy({}, {}, {}, {});
  const model::PlatoonState zone = Road(7, 40.0);
  for (auto _ : state) benchmark::DoNotOptimize(policy.Assign(zone));
}
BENCHMARK(BM_OptimizerGainPolicy)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mergemu::coordinator

BENCHMARK_MAIN();
