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
    "batches of other seeds of the same config and policies): reads each DIR's comparison.json\n"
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
  std::ifstream in(file);
  if (!in) throw UsageError(file.string() + ": cannot read: not a mergemu batch directory");
  try {
    json j = json::parse(in);
    if (!j.is_object() || !j.contains("meta") || !j["meta"].is_object() ||
        !j["meta"].contains("policies") || !j["meta"].contains("seeds"))
      throw UsageError(file.string() + ": expected an object with meta.policies and meta.seeds");
    return j;
  } catch (const json::exception& e) {
    throw UsageError(file.string() + ": not JSON: " + e.what());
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

  std::vector<fs::path> dirs;
  std::vector<json> comparisons;
  for (const std::string& d : dirs_text) {
    dirs.emplace_back(d);
    comparisons.push_back(ReadComparison(dirs.back()));
    if (!fs::is_directory(dirs.back() / "runs"))
      throw UsageError((dirs.back() / "runs").string() +
                       ": missing: not a batch directory (a report's --out holds no runs)");
    CheckSameBatch(comparisons.front(), dirs.front(), comparisons.back(), dirs.back());
  }
  std::vector<std::string> labels;
  for (const json& p : MetaOf(comparisons.front(), "policies"))
    labels.push_back(p.get<std::string>());
  std::string joined;
  for (const std::string& l : labels) joined += (joined.empty() ? "" : ",") + l;
  std::string message;
  const auto policies = batch::ParsePolicies(joined, &message);
  if (!policies) throw UsageError(dirs.front().string() + "/comparison.json: " + message);

  // Every run each directory's shard holds, with its outcome.
  std::vector<BatchRun> copies;
  std::vector<batch::RunResult> results;
  std::vector<std::string> sources;
  std::set<std::uint64_t> all_seeds;
  std::vector<std::string> partial_shards;
  std::set<std::string> revisions, sumo_versions;
  json shards = json::array();
  double wall_s = 0.0;
  double runs_wall_s = 0.0;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    const json& c = comparisons[k];
    std::vector<std::uint64_t> seeds;
    for (const json& s : MetaOf(c, "seeds")) seeds.push_back(s.get<std::uint64_t>());
    all_seeds.insert(seeds.begin(), seeds.end());
    batch::Shard shard;
    const json shard_text = MetaOf(c, "shard").is_string() ? MetaOf(c, "shard") : json("1/1");
    if (shard_text.is_string()) {
      const auto parsed = batch::ParseShard(shard_text.get<std::string>(), &message);
      if (!parsed) throw UsageError(dirs[k].string() + "/comparison.json: meta.shard: " + message);
      shard = *parsed;
    }
    if (c.value("partial", false)) partial_shards.push_back(dirs[k].string());
    for (const char* key : {"mergemu_git_revision", "sumo_version"}) {
      const json v = MetaOf(c, key);
      if (v.is_string())
        (std::string(key) == "sumo_version" ? sumo_versions : revisions)
            .insert(v.get<std::string>());
    }
    const json w = MetaOf(c, "wall_s");
    const json rw = MetaOf(c, "runs_wall_s");
    if (w.is_number()) wall_s += w.get<double>();
    if (rw.is_number()) runs_wall_s += rw.get<double>();
    shards.push_back({{"dir", fs::absolute(dirs[k]).lexically_normal().string()},
                      {"shard", shard_text},
                      {"wall_s", w}});
    std::map<std::pair<std::uint64_t, std::string>, json> failures;
    if (c.contains("failures") && c["failures"].is_array())
      for (const json& f : c["failures"])
        if (f.is_object() && f.contains("seed") && f.contains("policy"))
          failures[{f["seed"].get<std::uint64_t>(), f["policy"].get<std::string>()}] = f;
    for (const batch::RunKey& key : batch::ShardSlice(seeds, policies->size(), shard)) {
      BatchRun run;
      run.seed = key.seed;
      run.policy = key.policy;
      run.dir = dirs[k] / "runs" / RunDirName((*policies)[key.policy], key.seed);
      run.summary = ReadSummary(run.dir / "summary.json");
      if (IsComplete(run.summary)) {
        run.status = "ok";
      } else {
        run.summary.reset();
        const auto f = failures.find({key.seed, labels[key.policy]});
        if (f != failures.end()) {
          run.status = f->second.value("status", "failed");
          run.exit_code = f->second.value("exit_code", 0);
          run.reason = f->second.value("stderr_tail", "");
        } else {
          run.status = fs::exists(run.dir) ? "incomplete" : "not_run";
          run.reason = Tail(run.dir / "stderr.log");
        }
      }
      batch::RunResult r;
      r.seed = run.seed;
      r.policy = labels[run.policy];
      r.complete = run.summary.has_value();
      if (run.summary)
        for (const auto& [name, value] : (*run.summary)["metrics"].items())
          if (value.is_number()) r.metrics[name] = value.get<double>();
      results.push_back(std::move(r));
      sources.push_back(dirs[k].string());
      copies.push_back(std::move(run));
    }
  }
  const auto chosen = batch::Deduplicate(results, sources, labels, &message);
  if (!chosen) throw UsageError(message);

  BatchOutputs outputs;
  outputs.policies = *policies;
  outputs.seeds.assign(all_seeds.begin(), all_seeds.end());
  std::map<std::pair<std::uint64_t, std::size_t>, BatchRun> by_key;
  for (std::size_t k : *chosen) by_key[{copies[k].seed, copies[k].policy}] = copies[k];
  std::size_t missing = 0;
  for (std::uint64_t seed : outputs.seeds) {
    for (std::size_t p = 0; p < policies->size(); ++p) {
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
  std::vector<std::string> partial;
  if (missing > 0)
    partial.push_back(std::to_string(missing) + " of " + std::to_string(outputs.runs.size()) +
                      " runs are in none of the directories (a shard not given or not run?)");
  for (const std::string& d : partial_shards) partial.push_back(d + " was stopped before its end");
  for (std::size_t i = 0; i < partial.size(); ++i)
    outputs.partial_reason += (i ? "; " : "") + partial[i];

  const json& first = comparisons.front();
  outputs.bootstrap.resamples =
      first.contains("bootstrap")
          ? first["bootstrap"].value("resamples", outputs.bootstrap.resamples)
          : outputs.bootstrap.resamples;
  outputs.bootstrap.seed = first.contains("bootstrap")
                               ? first["bootstrap"].value("seed", outputs.bootstrap.seed)
                               : outputs.bootstrap.seed;
  outputs.bootstrap.confidence =
      first.contains("bootstrap") ? first["bootstrap"].value("confidence", 0.95) : 0.95;
  if (const auto r = args.GetLong("resamples", 1, 10000000))
    outputs.bootstrap.resamples = static_cast<std::size_t>(*r);
  if (const auto s = args.GetLong("bootstrap-seed", 0, 9223372036854775807L))
    outputs.bootstrap.seed = static_cast<std::uint64_t>(*s);
  if (const auto error = outputs.bootstrap.Validate())
    throw UsageError(dirs.front().string() +
                     "/comparison.json: " + error->Under("bootstrap").Message());

  outputs.plot_seed = outputs.seeds.front();
  const json recorded_plot_seed = MetaOf(first, "plot_seed");
  if (recorded_plot_seed.is_number_unsigned() &&
      all_seeds.count(recorded_plot_seed.get<std::uint64_t>()))
    outputs.plot_seed = recorded_plot_seed.get<std::uint64_t>();
  if (const auto s = args.GetLong("plot-seed", 0, 9223372036854775807L)) {
    outputs.plot_seed = static_cast<std::uint64_t>(*s);
    if (!all_seeds.count(outputs.plot_seed))
      throw UsageError("--plot-seed = " + std::to_string(outputs.plot_seed) +
                       ": expected one of the batch's seeds");
  }

  outputs.meta = {{"mergemu_git_revision", revisions.empty() ? json() : json(Join(revisions))},
                  {"sumo_version", sumo_versions.empty() ? json() : json(Join(sumo_versions))},
                  {"config", MetaOf(first, "config")},
                  {"config_hash", MetaOf(first, "config_hash")},
                  {"weights", MetaOf(first, "weights")},
                  {"weights_hash", MetaOf(first, "weights_hash")},
                  {"seeds", outputs.seeds},
                  {"policies", labels},
                  {"shards", shards},
                  {"duration_s", MetaOf(first, "duration_s")},
                  {"plot_seed", outputs.plot_seed},
                  {"wall_s", wall_s},
                  {"runs_wall_s", runs_wall_s},
                  {"merged_by", std::string("mergemu report ") + kGitRevision}};
  for (std::size_t k = 1; k < comparisons.size(); ++k) {
    const json w = MetaOf(comparisons[k], "weights_hash");
    if (outputs.meta["weights_hash"].is_null() && !w.is_null()) {
      outputs.meta["weights_hash"] = w;
      outputs.meta["weights"] = MetaOf(comparisons[k], "weights");
    }
  }

  const fs::path out_dir = *out;
  const OutputsWritten written = WriteBatchOutputs(outputs, out_dir, io.err);
  io.out << "mergemu report: " << dirs.size() << " director" << (dirs.size() == 1 ? "y" : "ies")
         << ", " << written.complete << " of " << outputs.runs.size() << " runs complete; "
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
