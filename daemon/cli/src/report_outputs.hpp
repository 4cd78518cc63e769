// What `mergemu batch` and `mergemu report` share: the list of a batch's runs and its metadata,
// and the one code path that turns them into DIR/runs.csv, DIR/comparison.json, DIR/plots/ and
// DIR/report.md + DIR/report.html. The statistics themselves are mergemu::batch's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/batch/plan.hpp"
#include "mergemu/batch/statistics.hpp"

namespace mergemu::cli {

// One (seed, policy) of a batch as its outputs see it.
struct BatchRun {
  std::uint64_t seed{0};
  std::size_t policy{0};  // Index into BatchOutputs::policies.
  // ok, ok_resumed (complete before this invocation), incomplete (exit 0 without a complete
  // summary), failed, not_run (the batch was interrupted first), missing (no shard has it).
  std::string status;
  int exit_code{0};
  std::string reason;                     // Why it is not complete: its stderr's last lines.
  std::optional<nlohmann::json> summary;  // Its summary.json, complete runs only.
  std::filesystem::path dir;              // Its run directory: merges.jsonl, trajectories.csv.
};

struct BatchOutputs {
  std::vector<batch::PolicySpec> policies;  // policies[0] is the baseline.
  std::vector<std::uint64_t> seeds;
  std::vector<BatchRun> runs;  // Seed-major, policies in order.
  // comparison.json's "meta": revision, SUMO version, config and weights paths and hashes,
  // seeds, policies, shards, duration, wall times. Written as given.
  nlohmann::json meta = nlohmann::json::object();
  batch::BootstrapParams bootstrap;
  std::uint64_t plot_seed{0};
  std::string partial_reason;  // Non-empty when the batch is partial: why.
};

struct OutputsWritten {
  std::size_t complete{0};
  std::size_t not_complete{0};
  bool plots_drawn{false};
};

// Writes the files above, each atomically; a missing gnuplot is said on `err` in one line and
// leaves the plots' data and scripts written and the report marking them absent.
[[nodiscard]] OutputsWritten WriteBatchOutputs(const BatchOutputs& batch,
                                               const std::filesystem::path& out_dir,
                                               std::ostream& err);

// Complete: "complete": true and a "metrics" object.
[[nodiscard]] bool IsComplete(const std::optional<nlohmann::json>& summary);
// The last few non-empty lines of a file (a failed run's stderr.log), at most a few hundred
// characters.
[[nodiscard]] std::string Tail(const std::filesystem::path& file);
// <policy dir name>-<seed>, the run's directory under DIR/runs/.
[[nodiscard]] std::string RunDirName(const batch::PolicySpec& policy, std::uint64_t seed);

}  // namespace mergemu::cli
