// JSON mappings of a batch comparison's statistics (mergemu::batch), written to
// comparison.json. Non-finite values (an empty sample's mean, a one-run sample's sd) are null.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/batch/statistics.hpp"

namespace mergemu::config {

[[nodiscard]] nlohmann::json ToJson(const batch::SampleStats& s);
[[nodiscard]] nlohmann::json ToJson(const batch::PairedDifference& d);
[[nodiscard]] nlohmann::json ToJson(const batch::BootstrapParams& p);
// {"baseline": ..., "policies": [...], "metrics": {name: {"per_policy": {policy: stats},
// "vs_baseline": {policy: difference}}}}.
[[nodiscard]] nlohmann::json ToJson(const batch::Comparison& c);

// Format versions (1 was the unversioned format of earlier builds): comparison.json carries
// both; runs.csv stays plain CSV for any reader.
inline constexpr int kComparisonFormatVersion = 2;
inline constexpr int kRunsCsvFormatVersion = 2;

// runs.csv: one row per run, `seed,policy,status,exit_code`, then every metric any run has
// (sorted by name), empty where a run has none (it did not complete, or the value is null).
inline constexpr const char* kRunsCsvKeyColumns = "seed,policy,status,exit_code";
struct RunsCsvRow {
  std::uint64_t seed{0};
  std::string policy;  // Its label.
  std::string status;
  int exit_code{0};
  std::map<std::string, double> metrics;
};
[[nodiscard]] std::string RunsCsv(const std::vector<RunsCsvRow>& rows);
// ConfigError naming FILE:LINE for a header or a cell that is not runs.csv's.
[[nodiscard]] std::vector<RunsCsvRow> ReadRunsCsv(const std::string& file);

}  // namespace mergemu::config
