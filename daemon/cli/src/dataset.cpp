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
#include "mergemu/config/zones_io.hpp"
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
    {"from", "FILE[,FILE...]",
     "label recorded zones (mergemu run --record-zones) instead of drawing: every zone of the "
     "files, in order"},
};

constexpr const char* kHelp =
    "usage: mergemu dataset --samples N --seed S --distribution NAME --out FILE\n"
    "                       [--first I] [--distributions FILE] [--jobs N] [--config FILE]\n"
    "       mergemu dataset --from FILE[,FILE...] --out FILE [--jobs N] [--config FILE]\n\n"
    "Draws N initial conditions from a named distribution, solves seed eq. (8) for each with\n"
    "the optimiser and writes them with the optimal gain: positions (relative to the leader),\n"
    "speeds, mu_star, cost_star, feasible, status, violation, max_accel, min_accel, cost_0_5\n"
    "(J at mu = 0.5) and feasible_0_5. Infeasible samples (no mu meets the acceleration\n"
    "bounds) are kept, with feasible = 0 and the mu of least violation (see net/README.md).\n"
    "The first line records the recipe (seed, distribution, config). The file is the same\n"
    "whatever --jobs; timings go to standard error. Sample i is the same whatever the split:\n"
    "--first 0 --samples 30000 and --first 30000 --samples 20000 hold the samples of\n"
    "--samples 50000, so a long run can be made (or restarted) in ranges.\n"
    "With --from, the states are the zones recorded by mergemu run --record-zones (on-policy\n"
    "data), each moved so that its leader is at 0, labelled the same way; a file recorded for\n"
    "other controller parameters, a malformed line or a zone outside the state space stops\n"
    "with exit 2 naming the file, line and key.\n\nflags:\n";

std::string Required(const Args& args, const std::string& flag) {
  const auto v = args.Get(flag);
  if (!v) throw UsageError("--" + flag + " is required");
  return *v;
}

// Solves seed eq. (8) for d.state and fills d's labels, plus J at the baseline mu = 0.5.
void Label(const config::Config& cfg, config::DataRecord& d) {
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
}

unsigned JobsOf(const Args& args) {
  return static_cast<unsigned>(
      args.GetLong("jobs", 1, 1024).value_or(std::max(1u, std::thread::hardware_concurrency())));
}

// Labels data.records in parallel with a progress bar; returns the wall time in s.
double LabelAll(const config::Config& cfg, config::DataSet& data, unsigned jobs,
                const std::string& what, std::ostream& err) {
  Progress progress(err, what, data.records.size(), StderrIsTerminal());
  const auto start = std::chrono::steady_clock::now();
  common::ParallelFor(
      data.records.size(), jobs, [&](std::size_t i) { Label(cfg, data.records[i]); },
      [&](std::size_t done) { progress.Update(done); });
  progress.Finish();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void PrintDone(std::ostream& err, const config::DataSet& data, const std::string& what,
               double wall_s, unsigned jobs, const std::string& out_file) {
  std::size_t infeasible = 0, invalid = 0;
  for (const config::DataRecord& d : data.records) {
    if (!d.feasible) ++infeasible;
    if (d.status == model::ToString(model::MuStatus::kInvalidInput)) ++invalid;
  }
  const std::size_t samples = std::max<std::size_t>(1, data.records.size());
  err << "mergemu dataset: " << data.records.size() << " samples of " << what << " in "
      << std::fixed << std::setprecision(1) << wall_s << " s on " << jobs << " threads ("
      << std::setprecision(1) << 1000.0 * wall_s * jobs / static_cast<double>(samples)
      << " ms per sample per thread); " << infeasible << " infeasible";
  if (invalid > 0) err << ", " << invalid << " invalid";
  err << "; wrote " << out_file << "\n";
}

std::vector<std::string> SplitFiles(const std::string& list) {
  std::vector<std::string> files;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    if (comma == start)
      throw UsageError("--from = " + list + ": expected file names separated by commas");
    files.push_back(list.substr(start, comma - start));
    start = comma + 1;
  }
  return files;
}

// mergemu dataset --from: the recorded zones of every file, in order, moved so that the leader
// is at 0 (the data sets' convention; J depends on spacings only), labelled as drawn ones are.
int RunDatasetFrom(const Args& args, const config::Config& cfg, Io io) {
  for (const char* flag : {"samples", "seed", "distribution", "first", "distributions"}) {
    if (args.Has(flag)) {
      throw UsageError(std::string("--") + flag + " = " + *args.Get(flag) +
                       ": expected no draw with --from (its states are the recorded zones)");
    }
  }
  const std::string out_file = Required(args, "out");
  const config::DataFormat format = config::DataFormatFor(out_file, "--out");
  config::DataSet data;
  nlohmann::json sources = nlohmann::json::array();
  for (const std::string& file : SplitFiles(*args.Get("from"))) {
    const config::ZonesFile zones = config::ReadZones(file, cfg.controller);
    sources.push_back({{"file", file},
                       {"zones", zones.zones.size()},
                       {"scenario", zones.header.scenario},
                       {"seed", zones.header.seed},
                       {"policy", zones.header.policy},
                       {"complete", zones.header.complete}});
    for (const config::RecordedZone& z : zones.zones) {
      config::DataRecord& d = data.records.emplace_back();
      d.index = data.records.size() - 1;
      d.state = z.state;
      d.state.position_m.array() -= z.state.position_m(0);
    }
  }
  if (data.records.empty()) {
    throw UsageError("--from = " + *args.Get("from") + ": expected at least one recorded zone");
  }
  if (format == config::DataFormat::kCsv) {
    for (const config::DataRecord& d : data.records) {
      if (d.state.position_m.size() != data.records[0].state.position_m.size()) {
        throw UsageError("--out = " + out_file +
                         ": expected a .jsonl file (the recorded zones "
                         "differ in size; a CSV data set holds one)");
      }
    }
  }
  data.recipe = {{"command", "mergemu dataset --from"},
                 {"sources", sources},
                 {"controller", config::ToJson(cfg.controller)},
                 {"horizon", config::ToJson(cfg.horizon)},
                 {"acceleration_bounds", config::ToJson(cfg.acceleration_bounds)},
                 {"optimizer", config::ToJson(cfg.optimizer)}};
  config::AtomicFile out(out_file);
  const unsigned jobs = JobsOf(args);
  const double wall_s = LabelAll(cfg, data, jobs, "dataset --from", io.err);
  config::WriteDataSet(out.stream(), format, data);
  out.Commit();
  PrintDone(io.err, data, "recorded zones", wall_s, jobs, out_file);
  return kExitOk;
}

}  // namespace

int RunDataset(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const config::Config cfg = ConfigFromArgs(args);
  if (args.Has("from")) return RunDatasetFrom(args, cfg, io);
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
  const unsigned jobs = JobsOf(args);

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
  for (std::size_t i = 0; i < samples; ++i) {
    data.records[i].index = first + i;
    data.records[i].state = net::Sample(distribution, seed, first + i);
  }
  // Opened before the long run, so an unwritable path fails at once.
  config::AtomicFile out(out_file);
  const double wall_s = LabelAll(cfg, data, jobs, "dataset " + name, io.err);
  config::WriteDataSet(out.stream(), format, data);
  out.Commit();
  PrintDone(io.err, data, name + " (seed " + std::to_string(seed) + ")", wall_s, jobs, out_file);
  return kExitOk;
}

}  // namespace mergemu::cli
