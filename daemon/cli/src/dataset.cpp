#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <thread>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/common/parallel.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/net/distribution.hpp"
#include "progress.hpp"

namespace mergemu::cli {
namespace {

constexpr const char* kDefaultDistributions = "config/distributions.json";

const std::vector<FlagSpec> kFlags = {
    {"samples", "N", "initial conditions to draw and solve (required)"},
    {"first", "I", "index of the first sample (default 0): the file holds samples I .. I+N-1"},
    {"seed", "S", "seed of the draws (required); sample i uses StreamFor(S, i)"},
    {"distribution", "NAME", "named distribution (required), e.g. section4 or post_merge"},
    {"out", "FILE", "output file (required): .csv, or .jsonl / .ndjson for JSON Lines"},
    {"distributions", "FILE",
     std::string("distributions file (default ") + kDefaultDistributions + ")"},
    {"jobs", "N", "threads (default: all cores); the output does not depend on it"},
    {"config", "FILE", "JSON config overriding the defaults (controller, horizon, bounds, mu)"},
};

constexpr const char* kHelp =
    "usage: mergemu dataset --samples N --seed S --distribution NAME --out FILE\n"
    "                       [--first I] [--distributions FILE] [--jobs N] [--config FILE]\n\n"
    "Draws N initial conditions from a named distribution, solves seed eq. (8) for each with\n"
    "the optimiser and writes them with the optimal gain: positions (relative to the leader),\n"
    "speeds, mu_star, cost_star, feasible, status, violation, max_accel, min_accel, cost_0_5\n"
    "(J at mu = 0.5) and feasible_0_5. Infeasible samples (no mu meets the acceleration\n"
    "bounds) are kept, with feasible = 0 and the mu of least violation (see net/README.md).\n"
    "The first line records the recipe (seed, distribution, config). The file is the same\n"
    "whatever --jobs; timings go to standard error. Sample i is the same whatever the split:\n"
    "--first 0 --samples 30000 and --first 30000 --samples 20000 hold the samples of\n"
    "--samples 50000, so a long run can be made (or restarted) in ranges.\n\nflags:\n";

std::string Required(const Args& args, const std::string& flag) {
  const auto v = args.Get(flag);
  if (!v) throw UsageError("--" + flag + " is required");
  return *v;
}

}  // namespace

int RunDataset(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  if (!args.Has("samples")) throw UsageError("--samples is required");
  if (!args.Has("seed")) throw UsageError("--seed is required");
  const auto samples = static_cast<std::size_t>(*args.GetLong("samples", 1, 100'000'000));
  const auto seed = static_cast<std::uint64_t>(*args.GetLong("seed", 0, 1L << 62));
  const auto first = static_cast<std::uint64_t>(args.GetLong("first", 0, 1L << 62).value_or(0));
  const std::string name = Required(args, "distribution");
  const std::string out_file = Required(args, "out");
  const config::DataFormat format = config::DataFormatFor(out_file, "--out");
  const std::string distributions = args.Get("distributions").value_or(kDefaultDistributions);
  const net::ZoneDistribution distribution = config::LoadDistribution(distributions, name);
  const auto jobs = static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));

  config::DataSet data;
  data.recipe = {{"command", "mergemu dataset"},
                 {"samples", samples},
                 {"seed", seed},
                 {"first", first},
                 {"distribution_name", name},
                 {"distribution", config::ToJson(distribution)},
                 {"controller", config::ToJson(cfg.controller)},
                 {"horizon", config::ToJson(cfg.horizon)},
                 {"acceleration_bounds", config::ToJson(cfg.acceleration_bounds)},
                 {"optimizer", config::ToJson(cfg.optimizer)}};
  data.records.resize(samples);
  // Opened before the long run, so an unwritable path fails at once.
  config::AtomicFile out(out_file);

  Progress progress(io.err, "dataset " + name, samples, StderrIsTerminal());
  const auto start = std::chrono::steady_clock::now();
  common::ParallelFor(
      samples, jobs,
      [&](std::size_t i) {
        config::DataRecord& d = data.records[i];
        d.index = first + i;
        d.state = net::Sample(distribution, seed, first + i);
        const model::MuSearchResult r = model::OptimizeMu(
            cfg.controller, cfg.horizon, cfg.acceleration_bounds, cfg.optimizer, d.state);
        const model::CostEvaluation baseline = model::EvaluateCost(
            cfg.controller, cfg.horizon, cfg.acceleration_bounds, d.state, model::kBaselineMu);
        d.mu_star = r.best.mu;
        d.cost_star = r.best.cost;
        d.feasible = r.status == model::MuStatus::kOptimal;
        d.status = model::ToString(r.status);
        d.violation_mps2 = r.best.violation_mps2;
        d.max_accel_mps2 = r.best.max_accel_mps2;
        d.min_accel_mps2 = r.best.min_accel_mps2;
        d.cost_0_5 = baseline.cost;
        d.feasible_0_5 = baseline.feasible;
      },
      [&](std::size_t done) { progress.Update(done); });
  progress.Finish();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::size_t infeasible = 0, invalid = 0;
  for (const config::DataRecord& d : data.records) {
    if (!d.feasible) ++infeasible;
    if (d.status == model::ToString(model::MuStatus::kInvalidInput)) ++invalid;
  }
  config::WriteDataSet(out.stream(), format, data);
  out.Commit();
  io.err << "mergemu dataset: " << samples << " samples of " << name << " (seed " << seed << ") in "
         << std::fixed << std::setprecision(1) << wall_s << " s on " << jobs << " threads ("
         << std::setprecision(1) << 1000.0 * wall_s * jobs / samples
         << " ms per sample per thread); " << infeasible << " infeasible";
  if (invalid > 0) io.err << ", " << invalid << " invalid";
  io.err << "; wrote " << out_file << "\n";
  return kExitOk;
}

}  // namespace mergemu::cli
