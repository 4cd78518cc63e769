// `mergemu report DIR... --out DIR`: the outputs of one or more batch directories (the shards of
// one batch, or batches of disjoint seeds) merged into one runs.csv, comparison.json, plots and
// report, by the code path `mergemu batch` ends with.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <set>

#include "args.hpp"
#include "commands.hpp"
#include "mergemu/batch/plan.hpp"
#include "mergemu/batch/report.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/git_revision.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<FlagSpec> kFlags = {
    {"out", "DIR", "where the merged outputs go (required; may be one of the DIRs)"},
    {"plot-seed", "S", "the seed whose runs the trajectory plots show (default: the batch's)"},
    {"resamples", "N", "bootstrap resamples (default: the first DIR's)"},
    {"bootstrap-seed", "S", "seed of the bootstrap resampling (default: the first DIR's)"},
};

constexpr const char* kHelp =
    "usage: mergemu report DIR... --out DIR [--plot-seed S] [--resamples N] [--bootstrap-seed "
    "S]\n\n"
    "Merges the outputs of `mergemu batch` directories (the shards --shard i/N of one batch, or\n"
    "batches of other seeds of the same config and policies, also at other --main-flow levels,\n"
    "which plots/demand.png then draws against each other): reads each DIR's comparison.json\n"
    "(its metadata) and runs/*/summary.json, and writes into --out runs.csv, comparison.json,\n"
    "plots/ and report.md + report.html exactly as the batch does. Refuses DIRs that disagree on\n"
    "the policies, config hash, weights hash or duration, and a (seed, policy) that two DIRs hold\n"
    "with different results (a complete copy is taken over an incomplete one). Pairs of the\n"
    "seeds x policies that no DIR holds are listed as missing and make the report partial.\n"
    "Exit codes: 0 every run complete, 1 some run failed or missing, 2 bad flags or DIRs that\n"
    "cannot be merged.\n\nflags:\n";

constexpr std::size_t kMaxDirs = 100000;

json ReadComparison(const fs::path& dir) {
  const fs::path file = dir / "comparison.json";
  std::error_code error;
  if (!fs::exists(file, error)) {
    throw UsageError(file.string() + ": cannot read: not a mergemu batch directory");
  }
  const std::string text =
      config::ReadBoundedFile("comparison file", file.string(), config::kRunDocumentLimitBytes);
  try {
    json j = json::parse(text);
    if (!j.is_object() || !j.contains("meta") || !j["meta"].is_object() ||
        !j["meta"].contains("policies") || !j["meta"].contains("seeds"))
      throw UsageError(file.string() + ": expected an object with meta.policies and meta.seeds");
    return j;
  } catch (const json::exception& e) {
    throw UsageError(file.string() + ": not JSON: " + config::LibraryMessage(e.what()));
  }
}

json MetaOf(const json& comparison, const char* key) {
  const json& meta = comparison["meta"];
  return meta.contains(key) ? meta[key] : json();
}

// Refuses two directories whose runs are not of the same experiment.
void CheckSameBatch(const json& first, const fs::path& first_dir, const json& other,
                    const fs::path& other_dir) {
  for (const char* key : {"policies", "config_hash", "weights_hash", "duration_s"}) {
    const json a = MetaOf(first, key);
    const json b = MetaOf(other, key);
    // A shard whose runs all failed knows no weights hash; that does not disagree.
    if (std::string(key) == "weights_hash" && (a.is_null() || b.is_null())) continue;
    if (a != b)
      throw UsageError("the directories disagree on " + std::string(key) + ": " + a.dump() +
                       " in " + first_dir.string() + ", " + b.dump() + " in " + other_dir.string());
  }
}

std::string Join(const std::set<std::string>& values) {
  std::string text;
  for (const std::string& v : values) text += (text.empty() ? "" : ", ") + v;
  return text;
}

// What the directories hold together: every copy of every run of each one's shard, with the
// metadata the merged comparison.json reports.
struct Collected {
  std::vector<BatchRun> copies;
  std::vector<batch::RunResult> results;  // copies[i]'s outcome, for Deduplicate.
  std::vector<std::string> sources;       // copies[i]'s directory.
  std::set<std::uint64_t> all_seeds;
  std::vector<std::string> partial_shards;
  std::set<std::string> revisions, sumo_versions;
  json shards = json::array();
  double wall_s = 0.0;
  double runs_wall_s = 0.0;
};

batch::Shard ShardOf(const json& comparison, const fs::path& dir, json* shard_text) {
  *shard_text = MetaOf(comparison, "shard").is_string() ? MetaOf(comparison, "shard") : json("1/1");
  std::string message;
  const auto parsed = batch::ParseShard(shard_text->get<std::string>(), &message);
  if (!parsed) throw UsageError(dir.string() + "/comparison.json: meta.shard: " + message);
  return *parsed;
}

// The failures a comparison.json lists, by (seed, policy label).
std::map<std::pair<std::uint64_t, std::string>, json> FailuresOf(const json& c) {
  std::map<std::pair<std::uint64_t, std::string>, json> failures;
  if (c.contains("failures") && c["failures"].is_array())
    for (const json& f : c["failures"])
      if (f.is_object() && f.contains("seed") && f.contains("policy"))
        failures[{f["seed"].get<std::uint64_t>(), f["policy"].get<std::string>()}] = f;
  return failures;
}

// One run of a directory as its files say: complete from its summary.json, else as the
// directory's failures list it, else incomplete or not run.
BatchRun ReadRun(const fs::path& dir, const batch::RunKey& key,
                 const std::vector<batch::PolicySpec>& policies,
                 const std::map<std::pair<std::uint64_t, std::string>, json>& failures) {
  BatchRun run;
  run.seed = key.seed;
  run.policy = key.policy;
  run.dir = dir / "runs" / RunDirName(policies[key.policy], key.seed);
  run.summary = config::ReadRunSummary((run.dir / "summary.json").string());
  if (IsComplete(run.summary)) {
    run.status = "ok";
    return run;
  }
  run.summary.reset();
  const auto f = failures.find({key.seed, policies[key.policy].label});
  if (f != failures.end()) {
    run.status = f->second.value("status", "failed");
    run.exit_code = f->second.value("exit_code", 0);
    run.reason = f->second.value("stderr_tail", "");
  } else {
    run.status = fs::exists(run.dir) ? "incomplete" : "not_run";
    run.reason = Tail(run.dir / "stderr.log");
  }
  return run;
}

void CollectDir(const fs::path& dir, const json& c, const std::vector<batch::PolicySpec>& policies,
                Collected& out) {
  std::vector<std::uint64_t> seeds;
  for (const json& s : MetaOf(c, "seeds")) seeds.push_back(s.get<std::uint64_t>());
  out.all_seeds.insert(seeds.begin(), seeds.end());
  json shard_text;
  const batch::Shard shard = ShardOf(c, dir, &shard_text);
  if (c.value("partial", false)) out.partial_shards.push_back(dir.string());
  for (const char* key : {"mergemu_git_revision", "sumo_version"}) {
    const json v = MetaOf(c, key);
    if (v.is_string())
      (std::string(key) == "sumo_version" ? out.sumo_versions : out.revisions)
          .insert(v.get<std::string>());
  }
  const json w = MetaOf(c, "wall_s");
  const json rw = MetaOf(c, "runs_wall_s");
  if (w.is_number()) out.wall_s += w.get<double>();
  if (rw.is_number()) out.runs_wall_s += rw.get<double>();
  out.shards.push_back({{"dir", fs::absolute(dir).lexically_normal().string()},
                        {"shard", shard_text},
                        {"wall_s", w}});
  const auto failures = FailuresOf(c);
  for (const batch::RunKey& key : batch::ShardSlice(seeds, policies.size(), shard)) {
    BatchRun run = ReadRun(dir, key, policies, failures);
    batch::RunResult r;
    r.seed = run.seed;
    r.policy = policies[run.policy].label;
    r.complete = run.summary.has_value();
    if (run.summary)
      for (const auto& [name, value] : (*run.summary)["metrics"].items())
        if (value.is_number()) r.metrics[name] = value.get<double>();
    out.results.push_back(std::move(r));
    out.sources.push_back(dir.string());
    out.copies.push_back(std::move(run));
  }
}

// Seeds x policies from the chosen copies; a pair no directory holds is a missing run. Returns
// the number missing.
std::size_t MergeRuns(const Collected& c, const std::vector<std::size_t>& chosen,
                      BatchOutputs& outputs) {
  std::map<std::pair<std::uint64_t, std::size_t>, BatchRun> by_key;
  for (std::size_t k : chosen) by_key[{c.copies[k].seed, c.copies[k].policy}] = c.copies[k];
  std::size_t missing = 0;
  for (std::uint64_t seed : outputs.seeds) {
    for (std::size_t p = 0; p < outputs.policies.size(); ++p) {
      const auto it = by_key.find({seed, p});
      if (it != by_key.end()) {
        outputs.runs.push_back(it->second);
        continue;
      }
      BatchRun run;
      run.seed = seed;
      run.policy = p;
      run.status = "missing";
      run.reason = "in none of the directories given";
      outputs.runs.push_back(std::move(run));
      ++missing;
    }
  }
  return missing;
}

std::string PartialReason(std::size_t missing, std::size_t total,
                          const std::vector<std::string>& partial_shards) {
  std::vector<std::string> partial;
  if (missing > 0)
    partial.push_back(std::to_string(missing) + " of " + std::to_string(total) +
                      " runs are in none of the directories (a shard not given or not run?)");
  for (const std::string& d : partial_shards) partial.push_back(d + " was stopped before its end");
  std::string reason;
  for (std::size_t i = 0; i < partial.size(); ++i) reason += (i ? "; " : "") + partial[i];
  return reason;
}

// The first directory's bootstrap, the flags over it.
batch::BootstrapParams BootstrapOf(const json& first, const Args& args, const fs::path& dir) {
  batch::BootstrapParams b;
  if (first.contains("bootstrap")) {
    b.resamples = first["bootstrap"].value("resamples", b.resamples);
    b.seed = first["bootstrap"].value("seed", b.seed);
    b.confidence = first["bootstrap"].value("confidence", 0.95);
  } else {
    b.confidence = 0.95;
  }
  if (const auto r = args.GetLong("resamples", 1, 10000000))
    b.resamples = static_cast<std::size_t>(*r);
  if (const auto s = args.GetLong("bootstrap-seed", 0, 9223372036854775807L))
    b.seed = static_cast<std::uint64_t>(*s);
  if (const auto error = b.Validate())
    throw UsageError(dir.string() + "/comparison.json: " + error->Under("bootstrap").Message());
  return b;
}

// --plot-seed, else the first directory's when the merged seeds have it, else the first seed.
std::uint64_t PlotSeedOf(const json& first, const Args& args,
                         const std::set<std::uint64_t>& all_seeds) {
  std::uint64_t plot_seed = *all_seeds.begin();
  const json recorded = MetaOf(first, "plot_seed");
  if (recorded.is_number_unsigned() && all_seeds.count(recorded.get<std::uint64_t>()))
    plot_seed = recorded.get<std::uint64_t>();
  if (const auto s = args.GetLong("plot-seed", 0, 9223372036854775807L)) {
    plot_seed = static_cast<std::uint64_t>(*s);
    if (!all_seeds.count(plot_seed))
      throw UsageError("--plot-seed = " + std::to_string(plot_seed) +
                       ": expected one of the batch's seeds");
  }
  return plot_seed;
}

json MergedMeta(const std::vector<json>& comparisons, const Collected& c,
                const BatchOutputs& outputs, const std::vector<std::string>& labels) {
  const json& first = comparisons.front();
  json meta = {{"mergemu_git_revision", c.revisions.empty() ? json() : json(Join(c.revisions))},
               {"sumo_version", c.sumo_versions.empty() ? json() : json(Join(c.sumo_versions))},
               {"config", MetaOf(first, "config")},
               {"config_hash", MetaOf(first, "config_hash")},
               {"weights", MetaOf(first, "weights")},
               {"weights_hash", MetaOf(first, "weights_hash")},
               {"seeds", outputs.seeds},
               {"policies", labels},
               {"shards", c.shards},
               {"duration_s", MetaOf(first, "duration_s")},
               {"plot_seed", outputs.plot_seed},
               {"wall_s", c.wall_s},
               {"runs_wall_s", c.runs_wall_s},
               {"merged_by", std::string("mergemu report ") + kGitRevision}};
  for (std::size_t k = 1; k < comparisons.size(); ++k) {
    const json w = MetaOf(comparisons[k], "weights_hash");
    if (meta["weights_hash"].is_null() && !w.is_null()) {
      meta["weights_hash"] = w;
      meta["weights"] = MetaOf(comparisons[k], "weights");
    }
  }
  return meta;
}

// The policies the first directory's comparison.json names, as specs.
std::vector<batch::PolicySpec> PoliciesOf(const json& comparison, const fs::path& dir) {
  std::string joined;
  for (const json& p : MetaOf(comparison, "policies"))
    joined += (joined.empty() ? "" : ",") + p.get<std::string>();
  std::string message;
  const auto policies = batch::ParsePolicies(joined, &message);
  if (!policies) throw UsageError(dir.string() + "/comparison.json: " + message);
  return *policies;
}

// The batch directories given, each with its comparison.json, checked to be of one batch.
struct Batches {
  std::vector<fs::path> dirs;
  std::vector<json> comparisons;
};

Batches ReadBatches(const std::vector<std::string>& dirs_text) {
  Batches b;
  for (const std::string& d : dirs_text) {
    b.dirs.emplace_back(d);
    b.comparisons.push_back(ReadComparison(b.dirs.back()));
    if (!fs::is_directory(b.dirs.back() / "runs"))
      throw UsageError((b.dirs.back() / "runs").string() +
                       ": missing: not a batch directory (a report's --out holds no runs)");
    CheckSameBatch(b.comparisons.front(), b.dirs.front(), b.comparisons.back(), b.dirs.back());
  }
  return b;
}

// Every directory's runs, each (seed, policy) once (the same results where several hold it),
// with the metadata of the whole.
BatchOutputs MergedOutputs(const Batches& batches, const Args& args) {
  const std::vector<batch::PolicySpec> policies =
      PoliciesOf(batches.comparisons.front(), batches.dirs.front());
  std::vector<std::string> labels;
  for (const batch::PolicySpec& p : policies) labels.push_back(p.label);
  Collected collected;
  for (std::size_t k = 0; k < batches.dirs.size(); ++k)
    CollectDir(batches.dirs[k], batches.comparisons[k], policies, collected);
  std::string message;
  const auto chosen = batch::Deduplicate(collected.results, collected.sources, labels, &message);
  if (!chosen) throw UsageError(message);

  BatchOutputs outputs;
  outputs.policies = policies;
  outputs.seeds.assign(collected.all_seeds.begin(), collected.all_seeds.end());
  const std::size_t missing = MergeRuns(collected, *chosen, outputs);
  outputs.partial_reason = PartialReason(missing, outputs.runs.size(), collected.partial_shards);
  outputs.bootstrap = BootstrapOf(batches.comparisons.front(), args, batches.dirs.front());
  outputs.plot_seed = PlotSeedOf(batches.comparisons.front(), args, collected.all_seeds);
  outputs.meta = MergedMeta(batches.comparisons, collected, outputs, labels);
  return outputs;
}

}  // namespace

int RunReport(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags, kMaxDirs);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const std::vector<std::string>& dirs_text = args.positional();
  if (dirs_text.empty()) throw UsageError("expected at least one batch directory");
  const auto out = args.Get("out");
  if (!out) throw UsageError("--out is required");

  const Batches batches = ReadBatches(dirs_text);
  const BatchOutputs outputs = MergedOutputs(batches, args);
  const fs::path out_dir = *out;
  const OutputsWritten written = WriteBatchOutputs(outputs, out_dir, io.err);
  const std::size_t dirs = batches.dirs.size();
  io.out << "mergemu report: " << dirs << " director" << (dirs == 1 ? "y" : "ies") << ", "
         << written.complete << " of " << outputs.runs.size() << " runs complete; "
         << (out_dir / "report.md").string() << ", " << (out_dir / "comparison.json").string()
         << "\n";
  if (written.not_complete > 0) {
    io.err << "mergemu report: " << written.not_complete << " of " << outputs.runs.size()
           << " runs not complete (listed under \"failures\" in "
           << (out_dir / "comparison.json").string() << ")\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace mergemu::cli
