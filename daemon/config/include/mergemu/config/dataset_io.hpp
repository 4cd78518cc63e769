// The mu network's data-set files (CSV or JSON Lines), written by `mergemu dataset` and read by
// `mergemu train` / `mergemu evaluate-net`.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/model/closed_loop.hpp"

namespace mergemu::config {

// One labelled sample: the initial condition (positions relative to the leader) and what the
// optimiser found for it, plus the baseline mu = 0.5.
struct DataRecord {
  std::uint64_t index{0};  // Sample index of the seed: model::StreamFor(seed, index).
  model::PlatoonState state;
  double mu_star{0.0};
  double cost_star{0.0};
  bool feasible{false};
  std::string status;          // model::ToString(MuStatus).
  double violation_mps2{0.0};  // +inf when the run left the state space (null in JSON).
  double max_accel_mps2{0.0};
  double min_accel_mps2{0.0};
  double cost_0_5{0.0};
  bool feasible_0_5{false};
};

struct DataSet {
  nlohmann::json recipe = nlohmann::json::object();  // Command, seed, distribution, config.
  std::vector<DataRecord> records;
};

enum class DataFormat { kCsv, kJsonLines };
// .csv -> CSV; .jsonl / .ndjson -> JSON Lines; otherwise ConfigError on `flag`.
[[nodiscard]] DataFormat DataFormatFor(const std::string& file, const std::string& flag);

// CSV: "# " + recipe JSON, a header line, then one row per record with 17 significant digits.
// JSON Lines: {"recipe": ...}, then one object per record.
void WriteDataSet(std::ostream& out, DataFormat format, const DataSet& data);
// Errors name the file, the line and the column or key.
[[nodiscard]] DataSet ReadDataSet(const std::string& file);

}  // namespace mergemu::config
