// runs.csv, a batch's row per (seed, policy): its status, exit code and every numeric metric of
// its summary, written by the report and read back (the tests) through this one mapping. The
// file:
//   line 1   "# mergemu runs.csv format_version 1" (pandas' comment='#' skips it)
//   line 2   seed,policy,status,exit_code, then the metrics' names (RunsTable::metrics)
//   then     a row per run, seed-major; a metric's cell is empty where the run has none.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace mergemu::config {

inline constexpr int kRunsFormatVersion = 1;

struct RunsRow {
  std::uint64_t seed{0};
  std::string policy;  // The policy's label (fixed:0.5, learned, ...).
  std::string status;  // ok, ok_resumed, incomplete, failed, not_run, missing (docs/batch.md).
  int exit_code{0};
  std::map<std::string, nlohmann::json> metrics;  // Numbers, by name; absent: no value.
};

struct RunsTable {
  std::vector<std::string> metrics;  // The metric columns, in order.
  std::vector<RunsRow> rows;
};

// "# mergemu runs.csv format_version 1".
[[nodiscard]] std::string RunsVersionLine();
// The file's text. Integers are written as integers, other numbers with 12 significant digits.
[[nodiscard]] std::string RunsCsvText(const RunsTable& table);
// The table of `file` (a regular file within kRunDocumentLimitBytes). Throws ConfigError naming
// the file and line when the first line is not this version's, the second does not start with
// seed,policy,status,exit_code, or a row does not parse ("FILE:N exit_code = x: expected an
// integer").
[[nodiscard]] RunsTable ReadRunsCsv(const std::string& file);

}  // namespace mergemu::config
